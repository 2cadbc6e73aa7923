"""The C wrapper's hardening: fast-math guards, float libm, the float clamps, the measurement range, prefixes,
64-bit counters and cppcheck.

Each test compiles small drivers against real exports of the pendulum design (and van der Pol for the
two-export program) and runs them.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ncskit.design import BENCHMARK_DESIGNS, controller_step, initial_controller_state
from ncskit.export import cppcheck_command, export_c, generated_controller_function, measurement_range
from ncskit.export.generated import MATH_FUNCTIONS, double_math_calls, generated_sources

GCC = shutil.which("gcc")
CLANG = shutil.which("clang")
CPPCHECK = shutil.which("cppcheck")
NM = shutil.which("nm")
STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"]

pytestmark = pytest.mark.skipif(GCC is None, reason="gcc not installed: the C export tests need a C compiler")


def _run(cmd, cwd=None, check=True):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=300)
    if check:
        assert proc.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{proc.stderr[-3000:]}"
    return proc


def _controller_object(directory: Path) -> Path:
    """controller.c of an export compiled as its Makefile does (once per directory)."""
    obj = directory / "controller.driver.o"
    if not obj.exists():
        _run([GCC, *STRICT, "-fno-math-errno", "-ffp-contract=off", "-c", directory / "controller.c", "-o", obj])
    return obj


def _program(directory: Path, source: str, name: str, objects=(), flags=STRICT) -> Path:
    """Compile driver text ``source`` with the export's wrapper and controller into ``directory/name``."""
    (directory / f"{name}.c").write_text(source)
    exe = directory / name
    if not objects:
        objects = [directory / "ncs_controller.c", _controller_object(directory)]
    _run([GCC, *flags, "-I", directory, directory / f"{name}.c", *objects, "-o", exe, "-lm"])
    return exe


@pytest.fixture(scope="module")
def small(pendulum):
    return pendulum.with_(timing={"T": 0.002}, predictor={"blocks": 4})


@pytest.fixture(scope="module", params=["double", "float"])
def exported(request, tmp_path_factory, pendulum):
    out = tmp_path_factory.mktemp(f"findings_{request.param}")
    return export_c(pendulum, out, real=request.param, compute_certificate=False)


# ---------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("flags", [["-O3", "-ffinite-math-only"], ["-ffast-math"], ["-Ofast"]])
def test_fast_math_is_refused(exported, flags):
    """-ffinite-math-only (also in -ffast-math, -Ofast) would make isfinite() 1: ncs_controller.c refuses to build."""
    d = exported.directory
    for cc in [GCC] + ([CLANG] if CLANG else []):
        bad = _run([cc, "-std=c99", *flags, "-I", d, "-c", d / "ncs_controller.c", "-o", d / "x.o"], check=False)
        assert bad.returncode != 0 and "ffinite-math-only" in bad.stderr, (cc, flags, bad.stderr[-500:])
        _run([cc, "-std=c99", "-O3", "-I", d, "-c", d / "ncs_controller.c", "-o", d / "x.o"])
    header = (d / "ncs_controller.h").read_text()
    assert "-ffinite-math-only" in header and "-ffinite-math-only" in (d / "README.md").read_text()


def test_float_export_calls_float_libm(exported):
    """A float export calls expf/sqrtf/fminf/fmaxf only (no double libm); a double export the double ones."""
    d = exported.directory
    text = (d / "controller.c").read_text()
    obj = _controller_object(d)
    if NM is None:
        pytest.skip("nm (binutils) not installed: the text was checked")
    undefined = {line.split()[-1] for line in _run([NM, "-u", obj]).stdout.splitlines() if line.strip()}
    doubles, floats = set(MATH_FUNCTIONS), {name + "f" for name in MATH_FUNCTIONS}
    if exported.real == "float":
        assert double_math_calls(text) == [] and "expf(" in text
        assert not undefined & doubles and "expf" in undefined, undefined
    else:
        assert "exp(" in text and not undefined & floats and "exp" in undefined, undefined


_FAR_STATE = r"""
#include <stdio.h>
#include <stdlib.h>
#include "ncs_controller.h"
/* From an estimate far outside Omega, steps with valid in-range measurements: how many are rejected. */
int main(int argc, char **argv)
{
    ncs_state s;
    ncs_real ref[NCS_N + 1] = {0}, u, x0[NCS_N] = {0};
    int k, bad = 0, i;
    for (i = 1; i < argc && i <= NCS_N; ++i) x0[i - 1] = (ncs_real)strtod(argv[i], NULL);
    if (ncs_init_estimate(&s, x0) != NCS_OK) return 2;
    for (k = 0; k < 2000; ++k) {
        if (ncs_step(&s, 0, ref, &u) < 0) bad++;
    }
    printf("%d %.9g %.9g\n", bad, (double)NCS_STATE_X(&s)[0], (double)u);
    return 0;
}
"""


def test_float_export_keeps_working_far_outside_omega(tmp_path, pendulum):
    """With the float clamps a float export recovers from any finite estimate; with the double clamps it locks up.

    The double graph's clamp (40 widths past the grid) lets r_j^i overflow float (e^101.8 on the pendulum's first
    axis) while B underflows, and every step from such a state is 0 * inf = NaN, rejected forever.
    """
    fixed = export_c(pendulum, tmp_path / "fixed", real="float", compute_certificate=False).directory
    fixed_exe = _program(fixed, _FAR_STATE, "far")
    old = export_c(pendulum, tmp_path / "old", real="float", compute_certificate=False).directory
    texts = generated_sources(generated_controller_function(pendulum, real="double"), "controller", "float", "ncs")
    (old / "controller.c").write_text(texts["controller.c"])
    old_exe = _program(old, _FAR_STATE, "far")
    for x0 in (("1.05", "69.8"), ("0.6", "200"), ("10", "1000"), ("1e30", "-1e30")):
        bad, xi, u = _run([fixed_exe, *x0]).stdout.split()
        assert int(bad) == 0 and abs(float(xi)) < 0.01 and np.isfinite(float(u)), (x0, bad, xi)
    assert int(_run([old_exe, "1.05", "69.8"]).stdout.split()[0]) == 2000  # the test can fail


_RANGE = r"""
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "ncs_controller.h"
/* In-range steps, one sample just outside [NCS_Y_MIN, NCS_Y_MAX] or far outside, then in-range again. */
int main(void)
{
    ncs_state s, before;
    ncs_real ref[NCS_N + 1] = {0}, u, held;
    const double outside[4] = {NCS_Y_MAX * 5.0, NCS_Y_MIN * 5.0, 1e30, -1e30};
    int k, j, st;
    ncs_init(&s);
    for (k = 0; k < 200; ++k) {
        if (ncs_step(&s, (ncs_real)(0.05 * cos(0.01 * k)), ref, &u) != NCS_OK) return 1;
    }
    for (j = 0; j < 4; ++j) {
        before = s;
        held = s.u_last;
        st = ncs_step(&s, (ncs_real)outside[j], ref, &u);
        if (st != NCS_ERR_RANGE || memcmp(&u, &held, sizeof u) != 0) return 2;
        if (memcmp(s.buf, before.buf, sizeof s.buf) != 0 || s.cur != before.cur || s.steps != before.steps) return 3;
        if (s.rejected != before.rejected + 1) return 4;
        if (ncs_step(&s, (ncs_real)0.01, ref, &u) != NCS_OK || !isfinite(u)) return 5; /* the next valid sample */
    }
    /* the ends of the range are accepted (a float y_m is compared in double, exactly) */
    if (ncs_step(&s, (ncs_real)NCS_Y_MAX, ref, &u) != ((double)(ncs_real)NCS_Y_MAX <= NCS_Y_MAX ? NCS_OK : NCS_ERR_RANGE))
        return 6;
    if (ncs_step_dropped(&s, ref, &u) != NCS_DROPPED) return 7;
    printf("range ok %s\n", ncs_status_string(NCS_ERR_RANGE));
    return 0;
}
"""


def test_measurement_outside_the_certified_range_is_rejected(exported, pendulum):
    d = exported.directory
    lo, hi = measurement_range(pendulum)
    h = (d / "ncs_controller.h").read_text()
    assert float(re.search(r"#define NCS_Y_MIN\s+(\S+)", h).group(1)) == lo == pendulum.plant_settings.omega_lo[0]
    assert float(re.search(r"#define NCS_Y_MAX\s+(\S+)", h).group(1)) == hi
    res = _run([_program(d, _RANGE, "range")])
    assert res.stdout.startswith("range ok error: measurement outside the certified range")


_COUNTERS = r"""
#include <stdio.h>
#include "ncs_controller.h"
typedef char steps_are_64_bit[sizeof(((ncs_state *)0)->steps) == 8 ? 1 : -1];
int main(void)
{
    ncs_state s;
    ncs_real ref[NCS_N + 1] = {0}, u;
    ncs_init(&s);
    s.steps = 0xFFFFFFFFULL; /* 49.7 days at 1 kHz: a 32-bit counter would wrap to 0 here */
    if (ncs_step(&s, 0, ref, &u) != NCS_OK) return 1;
    printf("%llu\n", s.steps);
    return 0;
}
"""


def test_step_counters_are_64_bit(exported):
    assert _run([_program(exported.directory, _COUNTERS, "counters")]).stdout.strip() == str(2**32)


_TWO = r"""
#include <stdio.h>
#include "pa_controller.h"
#include "pb_controller.h"
/* Two controllers of two designs in one program: each steps its own state. */
int main(void)
{
    pa_state a;
    pb_state b;
    pa_real ref_a[PA_N + 1] = {0.01, 0.0, 0.0}, ua;
    pb_real ref_b[PB_N + 1] = {0.02, 0.0, 0.0}, ub;
    int k;
    if (pa_init(&a) != PA_OK || pb_init(&b) != PB_OK) return 1;
    for (k = 0; k < 3; ++k) {
        if (pa_step(&a, 0.04, ref_a, &ua) != PA_OK || pb_step(&b, 0.1, ref_b, &ub) != PB_OK) return 2;
        printf("%.17g %.17g\n", (double)ua, (double)ub);
    }
    return 0;
}
"""


def test_two_prefixed_exports_link_into_one_program(tmp_path, small):
    """--prefix: every external symbol, type and macro differs, so both libraries link; each computes its step."""
    other = BENCHMARK_DESIGNS["van_der_pol"]().with_(timing={"T": 0.002}, predictor={"blocks": 4})
    a = export_c(small, tmp_path / "a", prefix="pa", compute_certificate=False)
    b = export_c(other, tmp_path / "b", prefix="pb", compute_certificate=False)
    assert a.file("ncs_controller.h").name == "pa_controller.h" and "ncs_" not in a.file("ncs_controller.h").read_text()
    objects = []
    for res in (a, b):
        for src in (res.file("ncs_controller.c"), res.directory / "controller.c"):
            obj = tmp_path / f"{res.prefix}_{src.stem}.o"
            _run([GCC, *STRICT, "-c", src, "-o", obj])
            objects.append(obj)
    main = tmp_path / "two.c"
    main.write_text(_TWO)
    exe = tmp_path / "two"
    _run([GCC, *STRICT, "-I", a.directory, "-I", b.directory, main, *objects, "-o", exe, "-lm"])
    rows = [list(map(float, line.split())) for line in _run([exe]).stdout.splitlines()]
    for design, col, y_m, r0 in ((small, 0, 0.04, 0.01), (other, 1, 0.1, 0.02)):
        ctrl, state = controller_step(design), initial_controller_state(design)
        for k in range(3):
            u, state, _ = ctrl(y_m, [r0, 0.0, 0.0], 1.0, state)
            assert abs(rows[k][col] - float(u)) <= 1e-12 * (1 + abs(float(u))), (col, k)
    if NM:  # the same program without prefixes cannot link: duplicate ncs_init, ncs_controller_fmin, ...
        symbols = [set(line.split()[-1] for line in _run([NM, "-g", "--defined-only", o]).stdout.splitlines())
                   for o in objects]
        assert not (symbols[0] | symbols[1]) & (symbols[2] | symbols[3])


@pytest.mark.skipif(CPPCHECK is None, reason="cppcheck not installed (apt-get install cppcheck)")
def test_cppcheck_finds_nothing(tmp_path, small):
    """cppcheck on the wrapper and the example (host and Cortex-M4F files, double, float, a prefix): 0 findings."""
    for name, kw in (("double", {}), ("float", {"real": "float"}), ("prefix", {"prefix": "pa"})):
        res = export_c(small, tmp_path / name, target="cortex-m4f", compute_certificate=False, **kw)
        files = [res.file("ncs_controller.c").name, "main.c", "startup_cortex_m4f.c", "footprint.c"]
        proc = _run(cppcheck_command(res.directory, files), check=False)
        assert proc.returncode == 0 and not proc.stdout.strip() and not proc.stderr.strip(), proc.stdout + proc.stderr
