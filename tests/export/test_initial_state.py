"""The exported initial state: ncs_init and ncs_init_estimate reproduce initial_controller_state for every kind."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ncskit.design import controller_layout, initial_controller_state, pendulum_design, registered_predictors
from ncskit.export import export_c, initial_state_data
from ncskit.export import initial_state as initial_state_module

HERE = Path(__file__).parent
GCC = shutil.which("gcc")
XHAT0 = (0.0123, -0.456)


def _small(kind):
    """A cheap pendulum design (m = 2) with predictor ``kind``."""
    return pendulum_design().with_(timing={"T": 0.002}, predictor={"kind": kind, "block": 1})


@pytest.mark.parametrize("kind", registered_predictors())
def test_table_reproduces_initial_controller_state(kind):
    d = _small(kind)
    data = initial_state_data(d)
    assert np.array_equal(data.values, initial_controller_state(d))
    assert np.array_equal(data.with_estimate(XHAT0), initial_controller_state(d, np.array(XHAT0)))
    xi = controller_layout(d).slice("xi_hat")
    assert data.estimate_copies[0] == (xi.start, 0, xi.stop - xi.start)  # the estimate itself comes first


def test_smith_buffer_is_one_run():
    """The Smith predictor's (2m+1) stored model states repeat the estimate: one run, not 2m+1."""
    d = _small("smith")
    zbuf = controller_layout(d).slice("zbuf")
    assert initial_state_data(d).estimate_copies[1] == (zbuf.start, 0, zbuf.stop - zbuf.start)


def test_an_initial_state_that_is_not_a_copy_is_refused(monkeypatch):
    d = _small("rollout")

    def scaled(design, xhat0=None, W0=None):
        state = initial_controller_state(design, xhat0, W0)
        state[-1] = 2.0 * (design.xhat0 if xhat0 is None else np.asarray(xhat0))[0]  # not a plain copy
        return state

    import ncskit.design.closed_loop as closed_loop

    monkeypatch.setattr(closed_loop, "initial_controller_state", scaled)
    monkeypatch.setattr(initial_state_module, "initial_controller_state", scaled)
    with pytest.raises(ValueError, match="export-c: .*not a copy of xhat0"):
        initial_state_data(d)


@pytest.mark.skipif(GCC is None, reason="gcc not installed")
@pytest.mark.parametrize("kind", ["rollout", "smith"])
def test_c_init_estimate_equals_python(kind, tmp_path):
    d = _small(kind)
    export_c(d, tmp_path, compute_certificate=False)
    exe = tmp_path / "estimate_driver"
    subprocess.run([GCC, "-std=c99", "-O0", "-Wall", "-Wextra", "-Werror", "-I", str(tmp_path),
                    str(HERE / "estimate_driver.c"), str(tmp_path / "ncs_controller.c"), str(tmp_path / "controller.c"),
                    "-o", str(exe), "-lm"], check=True, capture_output=True)
    out = subprocess.run([str(exe), *map(repr, XHAT0)], check=True, capture_output=True, text=True).stdout
    values = np.array([float(v) for v in out.split()])
    size = controller_layout(d).size
    assert values.size == 2 * size
    assert np.array_equal(values[:size], initial_controller_state(d))
    assert np.array_equal(values[size:], initial_controller_state(d, np.array(XHAT0)))
