"""The table of bad inputs: each one goes through the command line and (where it has one) the Python API.

A ``CliCase`` is an ``ncskit`` command line with the exit status it must end with and the words its one-line
message must contain (the parameter, the option or the file). ``{design}``, ``{cert}``, ``{out}`` and the
names a case's ``setup`` returns are filled in with paths in a fresh directory. A ``DesignEdit`` is one bad
value of the shipped pendulum design file; it becomes a ``certify`` case, an ``export-c`` or ``simulate``
case (some of them) and an API case (``load_design`` must raise a ``ValueError`` naming it). ``heavy``
cases would hang or allocate without bound if the size checks were missing; they run in a subprocess with a
time limit and an address-space limit.
"""
from __future__ import annotations

import json
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import tomli_w

ROOT = Path(__file__).resolve().parents[2]
PENDULUM = ROOT / "examples" / "pendulum.toml"
DUFFING = ROOT / "examples" / "duffing.toml"

DELETE = object()
"""A ``DesignEdit`` value that removes the key."""


@dataclass(frozen=True)
class DesignEdit:
    """One bad value of the pendulum design: ``section.key = value`` (``DELETE`` removes it; a str ``raw``
    replaces the whole file text)."""

    name: str
    path: tuple = ()
    value: object = None
    expect: tuple = ()
    raw: str | None = None
    commands: tuple = ("certify",)

    def text(self) -> str:
        if self.raw is not None:
            return self.raw
        data = tomllib.loads(PENDULUM.read_text())
        table = data
        for key in self.path[:-1]:
            table = table.setdefault(key, {})
        if self.value is DELETE:
            del table[self.path[-1]]
        else:
            table[self.path[-1]] = self.value
        return tomli_w.dumps(data)


def _raw_replace(old: str, new: str) -> str:
    text = PENDULUM.read_text()
    assert old in text, old
    return text.replace(old, new, 1)


NO_PRIOR = tomli_w.dumps({k: ({kk: vv for kk, vv in v.items() if kk != "prior"} if k == "adaptation" else v)
                          for k, v in tomllib.loads(PENDULUM.read_text()).items()})

DESIGN_EDITS = [
    DesignEdit("missing timing.h", ("timing", "h"), DELETE, ("timing.h", "missing")),
    DesignEdit("missing plant.u_max", ("plant", "u_max"), DELETE, ("plant.u_max",)),
    DesignEdit("h = 0", ("timing", "h"), 0.0, ("timing.h",)),
    DesignEdit("h < 0", ("timing", "h"), -0.001, ("timing.h",)),
    DesignEdit("h = 1e308", ("timing", "h"), 1e308, ("timing",)),
    DesignEdit("h a string", ("timing", "h"), "fast", ("timing.h",)),
    DesignEdit("h a list", ("timing", "h"), [0.001], ("timing.h",)),
    DesignEdit("T < 0", ("timing", "T"), -0.05, ("timing.T",)),
    DesignEdit("T not a multiple of h", ("timing", "T"), 0.0505, ("timing.T",)),
    DesignEdit("T = nan", ("timing", "T"), float("nan"), ("timing.T",)),
    DesignEdit("rk4_substeps = 0", ("timing", "rk4_substeps"), 0, ("timing.rk4_substeps",)),
    DesignEdit("rk4_substeps = 1.5", ("timing", "rk4_substeps"), 1.5, ("timing.rk4_substeps",)),
    DesignEdit("u_max = 0", ("plant", "u_max"), 0.0, ("plant.u_max",)),
    DesignEdit("u_max = 10**400", raw=_raw_replace("u_max = 15.0", "u_max = 1" + "0" * 400), expect=("plant.u_max",)),
    DesignEdit("u_max = nan", ("plant", "u_max"), float("nan"), ("plant.u_max",)),
    DesignEdit("u_max = inf", ("plant", "u_max"), float("inf"), ("plant.u_max",)),
    DesignEdit("u_max a bool", ("plant", "u_max"), True, ("plant.u_max",)),
    DesignEdit("b_d < 0", ("plant", "b_d"), -0.1, ("plant.b_d",)),
    DesignEdit("omega_lo strings", ("plant", "omega_lo"), ["a", "b"], ("omega",)),
    DesignEdit("omega_lo >= omega_hi", ("plant", "omega_lo"), [0.6, 1.5], ("omega",)),
    DesignEdit("omega_lo too long", ("plant", "omega_lo"), [-0.6, -1.5, -1.0], ("omega",)),
    DesignEdit("omega_lo a number", ("plant", "omega_lo"), 5, ("omega",)),
    DesignEdit("unknown plant", ("plant", "name"), "segway", ("plant.name", "segway")),
    DesignEdit("plant name a number", ("plant", "name"), 5, ("plant.name",)),
    DesignEdit("l = 0", ("plant", "params", "l"), 0.0, ("plant.params.l",)),
    DesignEdit("l < 0", ("plant", "params", "l"), -0.5, ("plant.params.l",)),
    DesignEdit("m < 0", ("plant", "params", "m"), -0.1, ("plant.params.m",)),
    DesignEdit("m_c = 0", ("plant", "params", "m_c"), 0.0, ("plant.params.m_c",)),
    DesignEdit("g_a < 0", ("plant", "params", "g_a"), -9.8, ("plant.params.g_a",)),
    DesignEdit("l a string", ("plant", "params", "l"), "long", ("plant.params.l",)),
    DesignEdit("l = nan", ("plant", "params", "l"), float("nan"), ("plant.params.l",)),
    DesignEdit("unknown plant parameter", ("plant", "params", "mass"), 1.0, ("plant.params", "mass")),
    DesignEdit("params not a table", ("plant", "params"), 5, ("plant.params",)),
    DesignEdit("g0 = 0", ("plant", "params", "g0"), 0.0, ("g0",)),
    DesignEdit("prior a string", ("adaptation", "prior"), "abc", ("adaptation.prior",)),
    DesignEdit("prior too short", ("adaptation", "prior"), [1.0, 2.0], ("adaptation.prior",)),
    DesignEdit("prior with nan", ("adaptation", "prior"), [float("nan")] * 70, ("adaptation.prior",)),
    DesignEdit("gamma < 0", ("adaptation", "gamma"), -1.0, ("adaptation.gamma",)),
    DesignEdit("unknown learn mode", ("adaptation", "learn"), "everything", ("adaptation.learn",)),
    DesignEdit("unknown projection", ("adaptation", "projection"), "cube", ("adaptation.projection",)),
    DesignEdit("rho < 0", ("adaptation", "rho"), -0.005, ("adaptation.rho",)),
    DesignEdit("unstable poles", ("companion", "poles"), [0.1, -0.1], ("companion.poles",)),
    DesignEdit("one pole", ("companion", "poles"), [-0.1], ("companion.poles",)),
    DesignEdit("basis points 0", ("basis", "points"), [0, 5], ("basis.points",)),
    DesignEdit("basis widths < 0", ("basis", "widths"), [-0.5, 1.5], ("basis.widths",)),
    DesignEdit("alpha0 < 0", ("observer", "alpha0"), -200.0, ("observer.alpha0",)),
    DesignEdit("filter root unstable", ("observer", "filter_roots"), [100.0], ("observer",)),
    DesignEdit("unknown predictor", ("predictor", "kind"), "oracle", ("predictor.kind",)),
    DesignEdit("blocks not dividing", ("predictor", "blocks"), 7, ("predictor.blocks",)),
    DesignEdit("k < 0", ("controller", "k"), -10.0, ("controller.k",)),
    DesignEdit("lam < 0", ("controller", "lam"), [-10.0], ("controller.lam",)),
    DesignEdit("g_lo above g_d", ("controller", "g_lo"), 100.0, ("controller.g_lo",)),
    DesignEdit("reference omega nan", ("reference", "omega"), float("nan"), ("reference.omega",)),
    DesignEdit("reference amplitude a string", ("reference", "amplitude"), "big", ("reference.amplitude",)),
    DesignEdit("x0 with nan", ("scenario", "x0"), [float("nan"), 0.0], ("scenario.x0",)),
    DesignEdit("x0 too long", ("scenario", "x0"), [0.0, 0.0, 0.0], ("scenario.x0",)),
    DesignEdit("t_final < 0", ("scenario", "t_final"), -1.0, ("scenario.t_final",)),
    DesignEdit("unknown disturbance", ("scenario", "disturbance"), "storm", ("scenario.disturbance",)),
    DesignEdit("unknown section", ("model2",), {"a": 1}, ("model2",)),
    DesignEdit("unknown key", ("timing", "hh"), 0.001, ("hh",)),
    DesignEdit("section not a table", ("timing",), 5, ("[timing]",)),
    DesignEdit("missing section", ("controller",), DELETE, ("controller",)),
    DesignEdit("unknown format", ("format",), "ncskit-design/9", ("format",)),
    DesignEdit("not TOML", raw="this is = = not toml [", expect=("not valid TOML",)),
    DesignEdit("100000 nested [", raw="[plant]\nu_max = " + "[" * 100000, expect=("TOML",)),
    DesignEdit("empty file", raw="", expect=("missing section",)),
    DesignEdit("alpha0 = 1e308", ("observer", "alpha0"), 1e308, ("observer.alpha0",), commands=("certify",)),
    DesignEdit("x0 1e300", ("scenario", "x0"), [1e300, 0.0], ("scenario.x0", "beyond Omega"),
               commands=("simulate",)),
    DesignEdit("xhat0 far outside", ("scenario", "xhat0"), [0.0, -40.0], ("scenario.xhat0", "x2 = -40"),
               commands=("simulate",)),
    DesignEdit("f nested 500 deep", raw=DUFFING.read_text().replace(
        '"-c*x2 - x1 - eps*x1^3"', '"' + "(" * 500 + "x1" + ")" * 500 + '"'),
               expect=("plant.f", "nested more than 100 levels")),
    DesignEdit("f of 300 000 terms", raw=DUFFING.read_text().replace(
        '"-c*x2 - x1 - eps*x1^3"', '"' + "+".join(["x1"] * 300000) + '"'),
               expect=("plant.f", "characters, longer than")),
    DesignEdit("f divides by zero", raw=DUFFING.read_text().replace('"-c*x2 - x1 - eps*x1^3"', '"x1/0"'),
               expect=("plant.f", "f(x) = inf")),
    # parameter signs a plant declares
    DesignEdit("plant.positive names no parameter", ("plant", "positive"), ["l", "length"],
               ("plant.positive", "'length' is not a parameter")),
    DesignEdit("plant.positive a string", ("plant", "positive"), "l", ("plant.positive", "list of parameter names")),
    DesignEdit("declared positive, given negative", raw=DUFFING.read_text().replace(
        "omega_hi = [1.5, 3.0]\n", 'omega_hi = [1.5, 3.0]\npositive = ["eps"]\n').replace("eps = 0.8", "eps = -0.8"),
               expect=("plant.params.eps", "must be > 0", "declared in [plant]"), commands=("certify", "simulate")),
    # too large to build or hold: refused before any work (also run in a subprocess, ``HEAVY``)
    DesignEdit("rk4_substeps = 1e9", ("timing", "rk4_substeps"), 10**9, ("timing.rk4_substeps", "budget"),
               commands=("certify", "export-c", "simulate")),
    DesignEdit("h = 1e-9", ("timing", "h"), 1e-9, ("(T_sc + T_ca)/h", "budget"), commands=("certify", "export-c", "simulate")),
    DesignEdit("T = 1000", ("timing", "T"), 1000.0, ("(T_sc + T_ca)/h", "budget"), commands=("export-c", "simulate")),
    DesignEdit("basis 1000 x 1000", raw=NO_PRIOR.replace("points = [\n    7,\n    5,\n]",
                                                          "points = [\n    1000,\n    1000,\n]"),
               expect=("basis.points", "budget"), commands=("certify", "export-c", "simulate")),
]


@dataclass(frozen=True)
class CliCase:
    """One command line, its exit status and the words its message must name."""

    name: str
    argv: tuple
    status: int = 2
    expect: tuple = ()
    setup: Callable[[Path], dict] | None = None
    heavy: bool = False
    env: dict = field(default_factory=dict)


def _file(name: str, data: bytes | str):
    def setup(tmp: Path) -> dict:
        p = tmp / name
        p.write_bytes(data if isinstance(data, bytes) else data.encode())
        return {"bad": str(p)}
    return setup


def _fifo(tmp: Path) -> dict:
    os.mkfifo(tmp / "fifo.toml")
    return {"bad": str(tmp / "fifo.toml")}


def _loop(tmp: Path) -> dict:
    os.symlink(tmp / "b.toml", tmp / "a.toml")
    os.symlink(tmp / "a.toml", tmp / "b.toml")
    return {"bad": str(tmp / "a.toml")}


def _dir(tmp: Path) -> dict:
    (tmp / "dir.toml").mkdir()
    return {"bad": str(tmp / "dir.toml")}


def _sparse(tmp: Path) -> dict:
    with open(tmp / "huge.toml", "wb") as fh:
        fh.truncate(17 * 2**20)
    return {"bad": str(tmp / "huge.toml")}


def _unreadable(tmp: Path) -> dict:
    p = tmp / "locked.toml"
    p.write_text(PENDULUM.read_text())
    p.chmod(0)
    return {"bad": str(p)}


FILE_CASES = [
    CliCase("design: no such file", ("certify", "{tmp}/nope.toml"), expect=("nope.toml", "no such file")),
    CliCase("design: a directory", ("certify", "{bad}"), expect=("dir.toml", "directory"), setup=_dir),
    CliCase("design: a FIFO", ("certify", "{bad}"), expect=("fifo.toml", "FIFO"), setup=_fifo),
    CliCase("design: /dev/zero", ("certify", "/dev/zero"), expect=("/dev/zero", "not a regular file")),
    CliCase("design: /proc/self/mem", ("certify", "/proc/self/mem"), expect=("/proc/self/mem",)),
    CliCase("design: a symlink loop", ("certify", "{bad}"), expect=("a.toml", "symlink loop"), setup=_loop),
    CliCase("design: invalid UTF-8", ("certify", "{bad}"), expect=("bad.toml", "UTF-8", "line 2"),
            setup=_file("bad.toml", b"[plant]\nname = \"\xff\xfe\"\n")),
    CliCase("design: 17 MB", ("certify", "{bad}"), expect=("huge.toml", "larger"), setup=_sparse),
    CliCase("design: binary junk", ("certify", "{bad}"), expect=("junk.toml",),
            setup=_file("junk.toml", bytes(range(256)) * 4)),
    CliCase("design: chmod 000", ("certify", "{bad}"), expect=("locked.toml",), setup=_unreadable,
            status=-1),  # -1: as root the file is readable (then the certify would run): see test_sweep
    CliCase("export-c: no such file", ("export-c", "{tmp}/nope.toml", "--out", "{out}"), expect=("nope.toml",)),
    CliCase("simulate: no such file", ("simulate", "{tmp}/nope.toml", "--out", "{out}"), expect=("nope.toml",)),
    CliCase("export-fmu: no such file", ("export-fmu", "{tmp}/nope.toml", "--out", "{out}/c.fmu"),
            expect=("nope.toml",)),
    CliCase("demo: no such file", ("demo", "{tmp}/nope.toml", "--out", "{out}"), expect=("nope.toml",)),
]

ARGUMENT_CASES = [
    CliCase("--t-final below one sample", ("simulate", "{design}", "--t-final", "0.0001", "--out", "{out}"),
            expect=("t_final", "needs at least")),
    CliCase("--t-final below twice the delay", ("simulate", "{design}", "--t-final", "0.06", "--out", "{out}"),
            expect=("t_final", "2 max(T_sc, T_ca)")),
    CliCase("identify: one row of data", ("identify", "{design}", "--data", "{bad}"), expect=("one.csv", "too short"),
            setup=_file("one.csv", "t,y,u\n0,0,0\n")),
    CliCase("--threads 0", ("simulate", "{design}", "--threads", "0", "--out", "{out}"), expect=("--threads",)),
    CliCase("--processes 0", ("simulate", "{design}", "--processes", "0", "--out", "{out}"),
            expect=("--processes",)),
    CliCase("--mc -1", ("simulate", "{design}", "--mc", "-1", "--out", "{out}"), expect=("--mc",)),
    CliCase("--mc 1e9", ("simulate", "{design}", "--mc", "1000000000", "--out", "{out}"), expect=("--mc", "budget")),
    CliCase("--t-final 1e9", ("simulate", "{design}", "--t-final", "1e9", "--out", "{out}"),
            expect=("t_final", "budget")),
    CliCase("--t-final 600 streamed over a 100M budget", ("simulate", "{design}", "--t-final", "600", "--max-memory",
                                                          "100M", "--out", "{out}"),
            expect=("t_final", "streamed", "--max-memory")),
    CliCase("--t-final 6000 streamed", ("simulate", "{design}", "--t-final", "6000", "--out", "{out}"),
            expect=("t_final", "streamed", "--max-memory")),
    CliCase("--t-final -1", ("simulate", "{design}", "--t-final", "-1", "--out", "{out}"), expect=("--t-final",)),
    CliCase("--t-final nan", ("simulate", "{design}", "--t-final", "nan", "--out", "{out}"), expect=("--t-final",)),
    CliCase("--t-final inf", ("simulate", "{design}", "--t-final", "inf", "--out", "{out}"), expect=("--t-final",)),
    CliCase("--t-final a word", ("simulate", "{design}", "--t-final", "long"), expect=()),
    CliCase("--mc a word", ("simulate", "{design}", "--mc", "many"), expect=()),
    CliCase("unknown scenario", ("simulate", "{design}", "--scenario", "storm"), expect=()),
    CliCase("--starts 0", ("certify", "{design}", "--starts", "0"), expect=("--starts",)),
    CliCase("--starts -3", ("certify", "{design}", "--starts", "-3"), expect=("--starts",)),
    CliCase("--rho not numbers", ("certify", "{design}", "--rho", "a,b"), expect=("--rho",)),
    CliCase("--rho negative", ("certify", "{design}", "--rho", "-0.01"), expect=("--rho",)),
    CliCase("--rho nan", ("certify", "{design}", "--rho", "nan"), expect=("--rho",)),
    CliCase("--max-memory a word", ("certify", "{design}", "--max-memory", "lots"), expect=("--max-memory",)),
    CliCase("--max-memory too small", ("certify", "{design}", "--max-memory", "10"), expect=("--max-memory",)),
    CliCase("--max-time 0", ("certify", "{design}", "--max-time", "0"), expect=("--max-time",)),
    CliCase("--max-memory 1M refuses the simulation", ("simulate", "{design}", "--max-memory", "1M", "--out",
                                                       "{out}"), expect=("budget", "--max-memory")),
    CliCase("--json is a directory", ("certify", "{design}", "--json", "{tmp}"), expect=("--json",)),
    CliCase("--json empty", ("certify", "{design}", "--json", ""), expect=("--json",)),
    CliCase("--json in a missing /proc folder", ("certify", "{design}", "--json", "/proc/none/cert.json"),
            expect=("/proc/none",)),
    CliCase("--seed < 0", ("simulate", "{design}", "--seed", "-1", "--out", "{out}"), expect=("seed",)),
    CliCase("--verify a design file", ("certify", "{design}", "--verify", "{design}"), expect=("pendulum.toml",)),
    CliCase("--certificate /dev/zero", ("simulate", "{design}", "--certificate", "/dev/zero", "--out", "{out}"),
            expect=("/dev/zero",)),
    CliCase("export-fmu into /dev/null", ("export-fmu", "{design}", "--no-certify", "--out", "/dev/null/c.fmu"),
            expect=("/dev/null",)),
    CliCase("--prefix invalid", ("export-c", "{design}", "--prefix", "1bad", "--no-certify", "--out", "{out}"),
            expect=("prefix",)),
    CliCase("export-fmu: not .fmu", ("export-fmu", "{design}", "--out", "{out}/c.zip", "--no-certify"),
            expect=(".fmu",)),
    CliCase("--out is a file", ("simulate", "{design}", "--out", "{design}"), expect=("not a directory",)),
    CliCase("unknown command", ("frobnicate",), expect=()),
    CliCase("no command", (), expect=()),
]


def _tamper(edit: Callable[[dict], object]):
    """A setup writing the session's certificate (``{cert}``) edited by ``edit`` as ``bad.json``."""
    def setup(tmp: Path, cert_text: str) -> dict:
        d = json.loads(cert_text)
        result = edit(d)
        p = tmp / "bad.json"
        if isinstance(result, bytes):
            p.write_bytes(result)
        else:
            p.write_text(result if isinstance(result, str) else json.dumps(d))
        return {"bad": str(p)}
    setup.needs_certificate = True
    return setup


def _del(*path):
    def edit(d):
        t = d
        for k in path[:-1]:
            t = t[k]
        del t[path[-1]]
    return edit


def _set(value, *path):
    def edit(d):
        t = d
        for k in path[:-1]:
            t = t[k]
        t[path[-1]] = value
    return edit


def _all_passed_with_failing_value(d):
    d["checks"][5]["value"] = 1e9  # gain_condition: value < threshold now fails
    for c in d["checks"]:
        c["passed"] = True


CERTIFICATE_EDITS = [
    ("no checks", _del("checks"), ("checks",)),
    ("no lyapunov", _del("lyapunov"), ("lyapunov",)),
    ("a check without value", _del("checks", 3, "value"), ("checks[3]", "value")),
    ("checks = 5", _set(5, "checks"), ("checks",)),
    ("checks = []", _set([], "checks"), ("checks",)),
    ("a check is a number", _set(5, "checks", 0), ("checks[0]",)),
    ("passed by hand", _all_passed_with_failing_value, ("gain_condition", "passed")),
    ("verdict flipped", _set(False, "passed"), ("passed",)),
    ("radius 1e-9", _set(1e-9, "radii", "tracking"), ("radii",)),
    ("radius nan", _set("nan", "radii", "tracking"), ("radii.tracking",)),
    ("radius negative", _set(-1.0, "radii", "observer"), ("radii.observer",)),
    ("radius a string", _set("small", "radii", "observer"), ("radii.observer",)),
    ("P 3 x 3", _set([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], "lyapunov", "P"), ("lyapunov.P",)),
    ("P not symmetric", _set([[1.0, 0.5], [0.0, 1.0]], "lyapunov", "P"), ("lyapunov.P",)),
    ("P not positive definite", _set([[1.0, 0.0], [0.0, -1.0]], "lyapunov", "P"), ("lyapunov.P",)),
    ("P edited", _set([[2.0, 0.0], [0.0, 2.0]], "lyapunov", "P"), ("lyapunov",)),
    ("alpha nan", _set("nan", "alpha"), ("alpha",)),
    ("alpha edited", _set(123.0, "alpha"), ("alpha",)),
    ("a constant edited", _set({}, "constants"), ("constants",)),
    ("a threshold edited", _set(1e12, "checks", 5, "threshold"), ("gain_condition",)),
    ("an explanation edited", _set("trust me", "checks", 0, "explanation"), ("covered_by_proof",)),
    ("bad relation", _set("~", "checks", 0, "relation"), ("relation",)),
    ("digest removed", _del("digest"), ("digest",)),
    ("digest edited", _set("0" * 64, "digest", "content"), ("digest",)),
    ("field added", _set(1, "extra"), ("extra",)),
    ("other design", _set("1" * 64, "design_hash"), ("design",)),
    ("unknown format", _set("ncskit-certificate/9", "format"), ("format",)),
    ("not JSON", lambda d: "{not json", ("JSON",)),
    ("nested 100000 deep", lambda d: "[" * 100000, ("JSON",)),
    ("a list", lambda d: "[1, 2]", ("format",)),
    ("invalid UTF-8", lambda d: b'{"format": "\xff"}', ("bad.json", "UTF-8")),
]


def certificate_cases() -> list[CliCase]:
    """Every ``CERTIFICATE_EDITS`` entry through ``export-c --certificate`` and ``simulate --certificate``."""
    cases = []
    for name, edit, expect in CERTIFICATE_EDITS:
        setup = _tamper(edit)
        cases.append(CliCase(f"certificate {name}: export-c", ("export-c", "{design}", "--certificate", "{bad}",
                                                                 "--out", "{out}"), 2, expect, setup))
        cases.append(CliCase(f"certificate {name}: simulate", ("simulate", "{design}", "--certificate", "{bad}",
                                                                "--out", "{out}"), 2, expect, setup))
    return cases


HEAVY = [
    CliCase("rk4_substeps = 1e9: export-c (subprocess)", ("export-c", "{bad}", "--no-certify", "--out", "{out}"),
            expect=("timing.rk4_substeps",), heavy=True,
            setup=lambda tmp: _write(tmp, DesignEdit("", ("timing", "rk4_substeps"), 10**9).text())),
    CliCase("rk4_substeps = 1e9: simulate (subprocess)", ("simulate", "{bad}", "--out", "{out}"),
            expect=("timing.rk4_substeps",), heavy=True,
            setup=lambda tmp: _write(tmp, DesignEdit("", ("timing", "rk4_substeps"), 10**9).text())),
    CliCase("--mc 1e9 (subprocess)", ("simulate", "{design}", "--mc", "1000000000", "--out", "{out}"),
            expect=("--mc",), heavy=True),
    CliCase("h = 1e-9: export-c (subprocess)", ("export-c", "{bad}", "--no-certify", "--out", "{out}"),
            expect=("(T_sc + T_ca)/h",), heavy=True, setup=lambda tmp: _write(tmp, DesignEdit("", ("timing", "h"), 1e-9).text())),
    CliCase("T = 1000: export-c (subprocess)", ("export-c", "{bad}", "--no-certify", "--out", "{out}"),
            expect=("(T_sc + T_ca)/h",), heavy=True,
            setup=lambda tmp: _write(tmp, DesignEdit("", ("timing", "T"), 1000.0).text())),
    CliCase("6000 s simulate (subprocess)", ("simulate", "{design}", "--t-final", "6000", "--out", "{out}"),
            expect=("t_final", "streamed"), heavy=True),
    CliCase("--t-final 1e9 (subprocess)", ("simulate", "{design}", "--t-final", "1e9", "--out", "{out}"),
            expect=("t_final",), heavy=True),
    CliCase("basis 1000 x 1000: certify (subprocess)", ("certify", "{bad}"), expect=("basis.points",), heavy=True,
            setup=lambda tmp: _write(tmp, DESIGN_EDITS[-1].text())),
]


def _write(tmp: Path, text: str) -> dict:
    p = tmp / "heavy.toml"
    p.write_text(text)
    return {"bad": str(p)}


def design_cases() -> list[CliCase]:
    """Every ``DESIGN_EDITS`` entry through each of its commands."""
    cases = []
    for edit in DESIGN_EDITS:
        for command in edit.commands:
            extra = {"export-c": ("--no-certify", "--out", "{out}"), "simulate": ("--out", "{out}")}.get(command, ())
            cases.append(CliCase(f"design {edit.name}: {command}", (command, "{bad}", *extra), 2, edit.expect,
                                 lambda tmp, e=edit: _write_named(tmp, e.text())))
    return cases


def _write_named(tmp: Path, text: str) -> dict:
    p = tmp / "bad.toml"
    p.write_text(text)
    return {"bad": str(p)}


def all_cli_cases() -> list[CliCase]:
    """Every command-line case of the sweep."""
    return design_cases() + FILE_CASES + ARGUMENT_CASES + certificate_cases() + HEAVY
