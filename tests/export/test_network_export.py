"""The exported C step of the time-stamped controller: ncs_step_aged against Python on a jittered, lossy run."""
from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from ncskit.design import pendulum_design
from ncskit.export import export_c, exported_networked
from ncskit.simulation import simulate

GCC = shutil.which("gcc")

DRIVER = r"""
#include <stdio.h>
#include "ncs_controller.h"

/* stdin: one line per step, "y_m new age ref_0 .. ref_n"; stdout: status and u (%.17g) */
int main(void)
{
    ncs_state s;
    ncs_real u, ref[NCS_N + 1];
    double y, r[NCS_N + 1];
    int fresh, age, i, status;
    ncs_init(&s);
    for (;;) {
        if (scanf("%lf %d %d", &y, &fresh, &age) != 3) break;
        for (i = 0; i <= NCS_N; ++i) { if (scanf("%lf", &r[i]) != 1) return 2; ref[i] = (ncs_real)r[i]; }
        status = fresh ? ncs_step_aged(&s, (ncs_real)y, age, ref, &u) : ncs_step_dropped(&s, ref, &u);
        printf("%d %.17g\n", status, (double)u);
    }
    return 0;
}
"""


def _build(design, directory):
    export_c(design, directory, compute_certificate=False)
    (directory / "driver.c").write_text(DRIVER)
    exe = directory / "driver"
    subprocess.run([GCC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-fno-math-errno", "-ffp-contract=off",
                    "-I", str(directory), str(directory / "driver.c"), str(directory / "ncs_controller.c"),
                    str(directory / "controller.c"), "-o", str(exe), "-lm"], check=True, capture_output=True)
    return exe


@pytest.mark.skipif(GCC is None, reason="gcc not installed")
def test_the_exported_aged_step_is_the_python_time_stamped_controller(tmp_path):
    design = pendulum_design().with_(timing={"T": 0.01}, predictor={"block": 10},
                                     network={"T_sc_max": 0.015, "sc_loss": 0.2, "ca_loss": 0.1})
    assert exported_networked(design)
    run = simulate(design, t_final=0.8)
    net = run.network
    assert len(set(net.sensor_age[net.sensor_new])) == 6 and net.sensor_loss > 0.2  # lost, late or out of order
    R = design.reference.vector(run.t, design.n)
    lines = [f"{float(y)!r} {int(new)} {int(age)} " + " ".join(repr(float(v)) for v in R[:, k])
             for k, (y, new, age) in enumerate(zip(run.y_m, net.sensor_new, net.sensor_age))]
    out = subprocess.run([str(_build(design, tmp_path / "c"))], input="\n".join(lines) + "\n", check=True,
                         capture_output=True, text=True).stdout.split()
    status = np.array(out[0::2], dtype=int)
    u = np.array(out[1::2], dtype=float)
    assert np.array_equal(status, np.where(net.sensor_new, 0, 1))  # NCS_OK, or NCS_DROPPED
    assert np.array_equal(u, run.u), np.max(np.abs(u - run.u))  # bit for bit


@pytest.mark.skipif(GCC is None, reason="gcc not installed")
def test_an_age_outside_the_bounds_is_refused(tmp_path):
    design = pendulum_design().with_(timing={"T": 0.01}, predictor={"block": 10}, network={"T_sc_max": 0.012})
    R = design.reference.vector(np.zeros(1), design.n)[:, 0]
    ref = " ".join(repr(float(v)) for v in R)
    out = subprocess.run([str(_build(design, tmp_path / "c"))], input=f"0.01 1 13 {ref}\n0.01 1 9 {ref}\n"
                         f"0.01 1 12 {ref}\n", check=True, capture_output=True, text=True).stdout.split()
    assert out[0::2] == ["-7", "-7", "0"]  # NCS_ERR_AGE twice (state untouched), then a step
