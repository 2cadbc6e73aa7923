"""The C export: strict builds, agreement with the Python/CasADi loop, sanitizers, make/CMake, float.

Everything is compiled once per module (fixtures); the expensive piece is the pendulum rollout at m = 50
(controller.c is about 14 000 operations). The Python reference is ``loop_rollout`` driven by a reference
computed with ``math.sin`` (glibc, the same libm the C example calls), so both sides see identical inputs.
"""
from __future__ import annotations

import io
import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ncskit.verification.certificate import ERROR_RADII

from ncskit.design import (
    BENCHMARK_DESIGNS,
    controller_layout,
    controller_step,
    diag_layout,
    initial_controller_state,
    initial_loop_state,
    loop_rollout,
    pendulum_design,
    plant_step,
)
from ncskit.export import (EXPORT_FILES, FLOAT_ACCURACY, export_c, fresh_state_ranges, generated_controller_function,
                           measurement_range)
from ncskit.export import digest as digest_module
from ncskit.export.digest import certificate_digest
from ncskit.verification import Certificate, Check, certify

HERE = Path(__file__).parent
GCC = shutil.which("gcc")
CLANG = shutil.which("clang")
STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"]
SANITIZE = ["-std=c99", "-O0", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all", "-Wall", "-Wextra", "-Werror"]
SOURCES = ("controller.c", "ncs_controller.c", "plant.c", "main.c")

pytestmark = pytest.mark.skipif(GCC is None, reason="gcc not installed: the C export tests need a C compiler")


def made_up_certificate(design_hash, passed=True, radii=None) -> Certificate:
    """A Certificate with made-up numbers (no solver run): what the export reads from one is under test."""
    radii = {"observer": 0.0125, "prediction": 0.03, "tracking": math.inf} if radii is None else radii
    check = Check("gain", passed, 1.0 if passed else 3.0, 2.0, "made up for the export tests", "(none)")
    return Certificate(design_hash=design_hash, passed=passed, checks=[check], radii=radii, alpha=1.0, beta=0.0,
                       P=np.eye(2), xi_hat_slice=(0, 2))


def _run(cmd, cwd=None, timeout=120, **kw):
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, **kw)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stderr[-4000:]}"
    return proc


def _build(cc, flags, directory: Path, tag: str, sources=SOURCES, extra=()) -> dict:
    """Compile ``sources`` of an export into objects ``<stem>.<tag>.o``; link ncs_example.<tag>."""
    objs = {}
    for src in sources:
        obj = directory / f"{Path(src).stem}.{tag}.o"
        _run([cc, *flags, "-I", str(directory), "-c", str(directory / src), "-o", str(obj)])
        objs[src] = obj
    exe = directory / f"ncs_example.{tag}"
    _run([cc, *flags, "-o", str(exe), *[str(objs[s]) for s in SOURCES if s in objs], *extra, "-lm"])
    return {"objects": objs, "exe": exe}


def _csv(text: str) -> np.ndarray:
    return np.genfromtxt(io.StringIO(text), delimiter=",", names=True)


# ---------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def design(pendulum):
    return pendulum


@pytest.fixture(scope="module")
def exported(tmp_path_factory, design):
    """The double export of the pendulum design, with a certificate in the certificate JSON format (one radius inf)."""
    out = tmp_path_factory.mktemp("export_double")
    return export_c(design, out, certificate=made_up_certificate(design.hash), compute_certificate=False)


@pytest.fixture(scope="module")
def gcc_build(exported):
    return _build(GCC, STRICT, exported.directory, "gcc")


@pytest.fixture(scope="module")
def c_run(gcc_build):
    return _csv(_run([str(gcc_build["exe"])]).stdout)


@pytest.fixture(scope="module")
def py_run(pendulum_python_loop):
    return pendulum_python_loop


# ---------------------------------------------------------------------------------------------------------------
def test_export_writes_every_file_and_no_file_needs_python(exported):
    names = sorted(p.name for p in exported.directory.iterdir() if not p.name.startswith("."))
    assert sorted(EXPORT_FILES) == [n for n in names if n in EXPORT_FILES]
    allowed = {"math.h", "stdio.h", "stdlib.h", "string.h", "controller.h", "plant.h", "ncs_controller.h"}
    for name in EXPORT_FILES:
        text = (exported.directory / name).read_text()
        assert "Python.h" not in text and "casadi/" not in text and "#!/usr/bin/env python" not in text
        if name.endswith((".c", ".h")):
            included = set(re.findall(r'#include\s*[<"]([^>"]+)[>"]', text))
            assert included <= allowed, (name, included - allowed)
    for build_file in ("Makefile", "CMakeLists.txt"):  # no rule runs Python (comments may mention it)
        rules = [ln for ln in (exported.directory / build_file).read_text().splitlines() if not ln.startswith("#")]
        assert not any("python" in ln.lower() for ln in rules), build_file


def test_header_constants(exported, design):
    h = (exported.directory / "ncs_controller.h").read_text()
    lay = controller_layout(design)

    def define(name):
        m = re.search(rf"^#define {name}\s+(\S+)", h, re.M)
        assert m, name
        return m.group(1)

    assert define("NCS_DESIGN_HASH") == f'"{design.hash}"'
    assert define("NCS_CERT_DESIGN_HASH") == f'"{design.hash}"'
    assert define("NCS_CERT_PRESENT") == "1" and define("NCS_CERT_PASSED") == "1"
    assert float(define("NCS_CERT_RADIUS_OBSERVER")) == 0.0125
    assert float(define("NCS_CERT_RADIUS_PREDICTION")) == 0.03
    assert define("NCS_CERT_RADIUS_TRACKING") == "HUGE_VAL"
    assert int(define("NCS_STATE_SIZE")) == lay.size
    assert int(define("NCS_M")) == design.timing.m and float(define("NCS_H")) == design.timing.h
    assert define("NCS_PREDICTOR") == '"rollout"'
    assert int(define("NCS_STATE_UBUF_OFFSET")) == lay.slice("ubuf").start
    assert "typedef double ncs_real;" in h
    assert design.to_toml().splitlines()[1].strip() in h  # the design itself is in the trailing comment


@pytest.mark.parametrize("kind", ["rollout", "smith"])
def test_fresh_state_ranges_are_the_computed_entries(design, kind):
    """The wrapper checks only the entries the step computes; the rest of state_next copies input entries."""
    d = design.with_(predictor={"kind": kind})
    lay = controller_layout(d)
    n, m = d.n, d.timing.m
    want = set(range(lay.slice("W").stop)) | {lay.slice("ubuf").start}  # xi_hat, zeta, W and the new u
    if kind == "smith":
        want |= set(range(lay.slice("zbuf").start, lay.slice("zbuf").start + n))  # the new model state z_k
    got = fresh_state_ranges(generated_controller_function(d))
    assert {i for a, b in got for i in range(a, a + b)} == want and m > 0
    assert all(a + b < c for (a, b), (c, _) in zip(got, got[1:]))  # sorted, disjoint, merged


def test_strict_gcc_build(gcc_build):
    assert gcc_build["exe"].is_file()


def test_clang_build(exported):
    if CLANG is None:
        pytest.skip("clang not installed: only gcc was checked (apt-get install clang to check both)")
    _build(CLANG, STRICT, exported.directory, "clang")


def test_c_loop_matches_python_loop(c_run, py_run, design):
    """The 20 s benchmark in C against loop_rollout: |du| <= 1e-12 (1 + |u|) at every step, in double."""
    G, N = py_run["G"], py_run["N"]
    lay = diag_layout(design.n)
    assert c_run.shape == (N,)
    np.testing.assert_array_equal(c_run["ref0"], py_run["R"][0])  # identical inputs on both sides
    u_py = lay.get(G, "u")[:, 0]
    du = np.abs(c_run["u"] - u_py)
    assert np.all(du <= 1e-12 * (1 + np.abs(u_py))), f"max |du| = {du.max():.3g} at step {int(du.argmax())}"
    assert np.all(c_run["status"] == 0)
    for i in range(design.n):
        np.testing.assert_allclose(c_run[f"x{i + 1}"], lay.get(G, "x")[:, i], rtol=0, atol=1e-12)
        np.testing.assert_allclose(c_run[f"x_p{i + 1}"], lay.get(G, "x_p")[:, i], rtol=0, atol=1e-12)
    np.testing.assert_allclose(c_run["u_applied"], lay.get(G, "u_applied")[:, 0], rtol=0, atol=1e-12)
    assert np.max(np.abs(u_py)) > 1.0  # the comparison is not a trivially quiet run


def test_dropped_measurements_predict_open_loop(gcc_build, design, loop_inputs):
    """Every 7th measurement dropped: the C loop equals a Python loop calling controller_step with valid = 0."""
    steps, period = 1500, 7
    c = _csv(_run([str(gcc_build["exe"]), str(steps), str(period)]).stdout)
    ctrl, plant = controller_step(design), plant_step(design)
    R, D = loop_inputs(design, steps)
    m = design.timing.m
    x = design.x0.copy()
    state = initial_controller_state(design)
    yline, uline = [x[0]] * m, [0.0] * m
    for k in range(steps):
        valid = 0.0 if k % period == period - 1 else 1.0
        y_m = yline[-1] if m else x[0]
        u, state_next, _ = ctrl(y_m if valid else 0.0, R[:, k], valid, state)
        u = float(u)
        assert abs(c["u"][k] - u) <= 1e-12 * (1 + abs(u)), k
        assert c["status"][k] == (0 if valid else 1)
        state = np.array(state_next).ravel()
        u_applied = uline[-1] if m else u
        y_now = x[0]
        x = np.array(plant(x, u_applied, D[0, k])).ravel()
        yline, uline = [y_now] + yline[:-1], [u] + uline[:-1]


def test_no_heap_no_global_mutable_state(gcc_build):
    """nm: no data/bss symbols (only const rodata) and no allocator in the controller objects."""
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) not installed")
    for src in ("controller.c", "ncs_controller.c"):
        out = _run([nm, str(gcc_build["objects"][src])]).stdout
        assert out.strip()
        mutable = [line for line in out.splitlines() if len(line.split()) >= 2 and line.split()[-2] in "BbDdCGgSs"]
        assert not mutable, f"{src} has mutable static data: {mutable}"
        undefined = {line.split()[-1] for line in out.splitlines() if line.split()[-2:-1] == ["U"]}
        assert not undefined & {"malloc", "calloc", "realloc", "free"}, (src, undefined)


def test_sanitizers_loop_and_fuzz(exported):
    """ASan + UBSan: the benchmark loop (with dropped samples) and the fuzz driver run without a report."""
    d = exported.directory
    san = _build(GCC, SANITIZE, d, "san", sources=SOURCES)
    env = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0", "UBSAN_OPTIONS": "print_stacktrace=1",
           "PATH": "/usr/bin:/bin"}
    loop = _run([str(san["exe"]), "20000", "13"], env=env)
    assert "runtime error" not in loop.stderr and "Sanitizer" not in loop.stderr, loop.stderr[-2000:]
    assert len(loop.stdout.splitlines()) == 20001
    fuzz_obj = d / "fuzz_driver.san.o"
    _run([GCC, *SANITIZE, "-I", str(d), "-c", str(HERE / "fuzz_driver.c"), "-o", str(fuzz_obj)])
    fuzz = d / "fuzz_driver.san"
    _run([GCC, *SANITIZE, "-o", str(fuzz), str(fuzz_obj), str(san["objects"]["ncs_controller.c"]),
          str(san["objects"]["controller.c"]), "-lm"])
    for seed in ("1", "2"):
        res = _run([str(fuzz), "20000", seed], env=env)
        assert "runtime error" not in res.stderr and "Sanitizer" not in res.stderr, res.stderr[-2000:]
        assert res.stdout.startswith("fuzz ok")
        counts = dict(re.findall(r"(\w+) (\d+)", res.stdout.split(";", 1)[1]))
        assert all(int(counts[k]) > 100 for k in ("ok", "dropped", "err_measurement", "err_range", "err_reference")), \
            res.stdout


@pytest.fixture(scope="module")
def exported_float(tmp_path_factory, design):
    return export_c(design, tmp_path_factory.mktemp("export_float"), real="float", compute_certificate=False)


def test_sanitizers_fuzz_float(exported_float):
    """The fuzz driver on the single-precision export, under ASan + UBSan."""
    d = exported_float.directory
    objs = []
    for src in (HERE / "fuzz_driver.c", d / "ncs_controller.c", d / "controller.c"):
        objs.append(str(d / f"{src.stem}.san.o"))
        _run([GCC, *SANITIZE, "-I", str(d), "-c", str(src), "-o", objs[-1]])
    _run([GCC, *SANITIZE, "-o", str(d / "fuzz_float"), *objs, "-lm"])
    res = _run([str(d / "fuzz_float"), "20000", "3"], env={"PATH": "/usr/bin:/bin"})
    assert "runtime error" not in res.stderr and "Sanitizer" not in res.stderr, res.stderr[-2000:]
    assert res.stdout.startswith("fuzz ok")


def test_float_accuracy(exported_float, c_run, design):
    """casadi_real = float against the double export over the 20 s benchmark, within the documented bounds."""
    res = exported_float
    out = res.directory
    h = (out / "ncs_controller.h").read_text()
    assert "typedef float ncs_real;" in h and "#define casadi_real float" in (out / "controller.h").read_text()
    exe = _build(GCC, STRICT, out, "gcc")["exe"]
    f = _csv(_run([str(exe)]).stdout)
    assert res.real == "float" and np.all(f["status"] == 0)
    du = np.max(np.abs(f["u"] - c_run["u"]))
    dx = np.max(np.abs(f["x1"] - c_run["x1"]))
    assert du <= FLOAT_ACCURACY["bound_rel_du"] * (1 + np.max(np.abs(c_run["u"]))), du
    assert dx <= FLOAT_ACCURACY["bound_rel_dx1"] * np.max(np.abs(c_run["x1"])), dx
    t = c_run["t"]
    ref = design.reference
    y_d = ref.offset + ref.amplitude * np.sin(ref.omega * (t - design.timing.T))
    late = t >= min(10.0, t[-1] / 2)
    e_double = np.max(np.abs(c_run["x1"] - y_d)[late])
    e_float = np.max(np.abs(f["x1"] - y_d)[late])
    assert abs(e_float - e_double) <= FLOAT_ACCURACY["bound_rel_tracking"] * e_double, (e_float, e_double)
    assert du > 0  # it really is single precision


VARIANTS = {
    "van_der_pol": ("van_der_pol", {}),
    "third_order (n = 3)": ("third_order", {}),
    "smith": ("pendulum", {"predictor": {"kind": "smith"}}),
    "rollout_innovation, f_only, box": ("pendulum", {"predictor": {"kind": "rollout_innovation"},
                                                     "adaptation": {"learn": "f_only", "projection": "box",
                                                                    "rho": 50.0, "prior": []}}),
    "true_model": ("pendulum", {"predictor": {"kind": "true_model"}}),
    "none, m = 0": ("pendulum", {"predictor": {"kind": "none"}, "timing": {"T": 0.0}}),
    "unequal delays 20 / 60 ms": ("pendulum", {"timing": {"T_sc": 0.02, "T_ca": 0.06}}),
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_other_designs_match_python(variant, tmp_path, loop_inputs):
    """Other plants, n = 3, every predictor kind, f_only with box projection, no delay: 2 s of the loop."""
    name, changes = VARIANTS[variant]
    d = BENCHMARK_DESIGNS[name]()
    d = d.with_(**changes) if changes else d
    steps = 2000
    export_c(d, tmp_path, compute_certificate=False)
    exe = _build(GCC, ["-std=c99", "-O0", "-Wall", "-Wextra", "-Werror"], tmp_path, "o0")["exe"]
    c = _csv(_run([str(exe), str(steps)]).stdout)
    R, D = loop_inputs(d, steps)
    _, G = loop_rollout(d, steps)(initial_loop_state(d), R, D)
    u_py = diag_layout(d.n).get(G.T, "u")[:, 0]
    # the C wrapper rejects a measurement outside Omega's x1 range (NCS_ERR_RANGE); the Python loop has no such
    # check, so the two agree up to the first such sample (classic Smith diverges on the pendulum)
    y_lo, y_hi = measurement_range(d)
    outside = np.flatnonzero((c["y_m"] < y_lo) | (c["y_m"] > y_hi))
    end = int(outside[0]) if outside.size else steps
    du = np.abs(c["u"] - u_py)[:end]
    assert np.all(du <= 1e-12 * (1 + np.abs(u_py[:end]))), f"{variant}: max |du| = {du.max():.3g} at {int(du.argmax())}"
    assert np.all(c["status"][:end] == 0) and np.max(np.abs(u_py[:end])) > 0.1 and end > 1000
    assert np.all(c["status"][outside] == -6)  # NCS_ERR_RANGE


def test_eso_example_matches_python(tmp_path, loop_inputs):
    """examples/pendulum_eso.toml (extended-state observer, d-driven learning, start-up hold with settling and
    shaping): the C loop's 20 s equal the Python loop's bit for bit; the first m_sc steps are "dropped" (no
    measurement yet), the controller sends 0 until the settling time is over."""
    from ncskit.design import load_design

    d = load_design(Path(__file__).parents[2] / "examples" / "pendulum_eso.toml")
    steps = int(round(d.scenario.t_final / d.timing.h))
    export_c(d, tmp_path, compute_certificate=False)
    exe = _build(GCC, ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"], tmp_path, "o2")["exe"]
    c = _csv(_run([str(exe), str(steps)]).stdout)
    R, D = loop_inputs(d, steps)
    _, G = loop_rollout(d, steps)(initial_loop_state(d), R, D)
    lay = diag_layout(d.n)
    G = np.asarray(G).T
    u_py = lay.get(G, "u")[:, 0]
    np.testing.assert_array_equal(c["u"], u_py)
    for name in ("x", "x_p", "xi_hat"):
        for i in range(d.n):
            np.testing.assert_array_equal(c[f"{name}{i + 1}"], lay.get(G, name)[:, i])
    m_sc, on = d.timing.m_sc, d.timing.m_sc + d.timing.settle_steps
    assert np.all(c["status"][:m_sc] == 1) and np.all(c["status"][m_sc:] == 0)
    assert np.all(c["u"][:on] == 0.0) and np.max(np.abs(c["u"][on:])) > 0.1


@pytest.fixture(scope="module")
def small_export(tmp_path_factory):
    """A cheap design (m = 2) for the build-system tests."""
    d = pendulum_design().with_(timing={"T": 0.002}, predictor={"block": 1})
    out = tmp_path_factory.mktemp("export_small")
    export_c(d, out, compute_certificate=False)
    return out


def test_plain_make_and_cmake(small_export):
    """Plain `make` (the Makefile's own CFLAGS) builds without a warning; CMake builds the same program."""
    make = shutil.which("make")
    if make is None:
        pytest.skip("make not installed")
    env = {"PATH": "/usr/bin:/bin"}
    built = _run([make], cwd=small_export, env=env)
    assert "warning" not in built.stderr.lower(), built.stderr
    a = _run([str(small_export / "ncs_example"), "300"]).stdout
    assert len(a.splitlines()) == 301
    # GNU mode with FMA enabled: GENERATED_CFLAGS (-ffp-contract=off) keeps the results bit for bit
    _run([make, "-s", "clean"], cwd=small_export, env=env)
    _run([make, "-s", "CFLAGS=-O2 -march=native"], cwd=small_export, env=env)
    assert _run([str(small_export / "ncs_example"), "300"]).stdout == a
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.skip("cmake not installed (make build checked)")
    build = small_export / "build"
    _run([cmake, "-S", str(small_export), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
          "-DCMAKE_C_FLAGS=-Wall -Wextra -Werror"], env=env)
    _run([cmake, "--build", str(build)], env=env)
    assert _run([str(build / "ncs_example"), "300"]).stdout == a


# ---------------------------------------------------------------------------------------------------------------
# certificate handling and output directory (no compiler needed, but cheap)
def test_certificate_of_another_design_is_refused(tmp_path, design):
    with pytest.raises(ValueError, match="another design"):
        export_c(design, tmp_path / "x", certificate=made_up_certificate("0" * 64), compute_certificate=False)
    assert not (tmp_path / "x" / "controller.c").exists()


def test_certificate_json_file(tmp_path, design):
    """--certificate FILE: Certificate.to_json read back through ncskit.verification."""
    good = tmp_path / "cert.json"
    good.write_text(made_up_certificate(design.hash, passed=False).to_json())
    dg = certificate_digest(design, good)
    assert dg.present and not dg.passed and dg.radii["observer"] == 0.0125 and math.isinf(dg.radii["tracking"])
    assert dg.source == "file cert.json"
    bad = tmp_path / "other.json"
    bad.write_text(made_up_certificate("f" * 64).to_json())
    with pytest.raises(ValueError, match="not for this design"):
        certificate_digest(design, bad)
    with pytest.raises(ValueError, match="no such file"):
        certificate_digest(design, tmp_path / "missing.json")
    truncated = tmp_path / "truncated.json"
    data = json.loads(good.read_text())
    del data["lyapunov"]
    truncated.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="missing 'lyapunov'"):
        certificate_digest(design, truncated)
    lacking = made_up_certificate(design.hash, radii={"observer": 0.1, "tracking": 0.2})
    with pytest.raises(ValueError, match="radii lack 'prediction'"):
        certificate_digest(design, lacking)


def test_certificate_computed_when_none_given(design, monkeypatch):
    calls = []

    def fake_certify(d):
        calls.append(d.hash)
        return made_up_certificate(d.hash)

    monkeypatch.setattr(digest_module, "certify", fake_certify)
    dg = certificate_digest(design, None)
    assert calls == [design.hash] and dg.present and dg.passed and "certify" in dg.source
    assert not certificate_digest(design, None, compute=False).present and calls == [design.hash]

    def broken_certify(d):
        raise RuntimeError("solver failed")

    monkeypatch.setattr(digest_module, "certify", broken_certify)
    with pytest.raises(ValueError, match="--no-certify"):
        certificate_digest(design, None)


@pytest.mark.slow
def test_real_certificate(design, tmp_path):
    """The verification layer's certificate goes into the digest, also through its JSON file."""
    cert = certify(design)
    dg = certificate_digest(design, cert)
    assert dg.design_hash == design.hash and dg.passed == bool(cert.passed)
    assert set(ERROR_RADII) <= set(dg.radii)
    path = tmp_path / "cert.json"
    path.write_text(cert.to_json())
    assert certificate_digest(design, path).radii == dg.radii  # --certificate FILE, parsed by verification
    other = design.with_(controller={"k": 11.0})
    with pytest.raises(ValueError):
        certificate_digest(other, path)
    res = export_c(design, tmp_path / "c", certificate=cert)
    h = (tmp_path / "c" / "ncs_controller.h").read_text()
    assert re.search(r"#define NCS_CERT_PRESENT\s+1", h)
    assert re.search(rf"#define NCS_CERT_PASSED\s+{int(bool(cert.passed))}", h) and res.digest.present


def test_refuses_to_overwrite_user_files(tmp_path, design):
    out = tmp_path / "c"
    out.mkdir()
    (out / "Makefile").write_text("# mine\n")
    with pytest.raises(FileExistsError, match="--force"):
        export_c(design, out, compute_certificate=False)
    assert (out / "Makefile").read_text() == "# mine\n"
    assert not (out / "controller.c").exists()
    export_c(design, out, compute_certificate=False, force=True)
    assert "ncskit" in (out / "Makefile").read_text()
    export_c(design, out, compute_certificate=False)  # its own files: no --force needed


def test_cli(tmp_path, design):
    from ncskit.cli import main

    toml = tmp_path / "d.toml"
    toml.write_text(design.with_(timing={"T": 0.002}, predictor={"block": 1}).to_toml())
    assert main(["export-c", str(toml), "--out", str(tmp_path / "o"), "--no-certify", "--float"]) == 0
    assert "typedef float ncs_real;" in (tmp_path / "o" / "ncs_controller.h").read_text()
    cert = tmp_path / "wrong.json"
    cert.write_text(made_up_certificate("a" * 64).to_json())
    assert main(["export-c", str(toml), "--out", str(tmp_path / "p"), "--certificate", str(cert)]) == 2
    assert main(["export-c", str(toml), "--out", str(tmp_path / "p"), "--certificate", str(tmp_path / "nope")]) == 2


def test_unequal_delays_header(tmp_path):
    """T_sc != T_ca: the header gives both delays and no single one-way NCS_M or NCS_T."""
    d = BENCHMARK_DESIGNS["pendulum"]().with_(timing={"T_sc": 0.02, "T_ca": 0.06})
    export_c(d, tmp_path, compute_certificate=False)
    h = (tmp_path / "ncs_controller.h").read_text()
    defines = dict(re.findall(r"^#define (NCS_[A-Z_]+)\s+(\S+)", h, re.M))
    assert (defines["NCS_M_SC"], defines["NCS_M_CA"], defines["NCS_T_SC"], defines["NCS_T_CA"]) == (
        "20", "60", "0.02", "0.06")
    assert "NCS_M" not in defines and "NCS_T" not in defines
    assert "T_sc = 20 ms, T_ca = 60 ms (m_sc = 20, m_ca = 60 samples)" in (tmp_path / "README.md").read_text()
