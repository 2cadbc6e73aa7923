"""Peer benchmark: the ncskit design against the designs a control engineer would write instead.

Every column is run on the same cases: the pendulum at the nominal parameters (those of the design file) with
the delay T = 50 ms each way, the four inner corners m in {0.08, 0.15} x l in {0.4, 0.6}, the two wide variants
(m, l) = (0.05, 0.8) and (0.25, 0.3), and the nominal plant at T = 100 ms and 200 ms each way; all with
d = 0.1 sin 2t, y_d = (pi/30) sin t, h = 1 ms, the design file's initial states, and the figure
max |y - y_d(t - T)| for t >= 10 s of a 20 s run.

Columns:

- ``ncskit``: the design file's controller, whatever it is, simulated by ``ncskit.simulation.networked.simulate``
  on ``design.with_(plant={"params": ...})``. For every non-oracle predictor kind the controller's model is the
  design's prior (``adaptation.prior``), the observer gains and ``g_c``; of the plant the control law reads only
  g_sign, the bound g_d (a parameter that the cases keep) and u_max. So changing m and l changes the simulated
  plant alone. Every case sets its own delay on the design (``with_delay``: the rollout keeps its block length),
  so the design file may be written for any delay, or for unequal delays.
- ``lqr``: discrete LQR + Luenberger observer with a disturbance state + exact linear prediction over 2T + reference
  feed-forward + disturbance cancellation, on the nominal linearisation (``peers_lqr``), with Q tuned on the
  nominal plant with f and g scaled by 1 +- 20 % (worst case over the scalings), at T = 50 ms (``NOMINAL_T``).
  The same gains run at every delay, with the observer and predictor built for the case's delay.
- ``lqr_robust``: the same tuned on 1 +- 30 %.
- ``nmpc``: do-mpc (CasADi + IPOPT) on the nominal nonlinear model, 10 ms period, 30 steps, from the state predicted
  over 2T (``peers_nmpc``); its mean and max solve times are printed. ``-`` where it was not run.

The linear peers and the NMPC run in an independent numpy loop of the networked pendulum (``peers_plant``), which
the bench first checks against ncskit's own true-model loop by replaying ncskit's recorded inputs.

Machine-readable lines::

    PEER_PLANT_CHECK case=<name> state=<max |dx|> u_applied=<..> y_m=<..>
    PEER_TUNING <lqr|lqr_robust> T=<s> spread=<s> q1=<..> q2=<..> r=1 K=<k1>,<k2> worst=<e>
    PEER_NMPC case=<name> make_step_mean_ms=<..> make_step_max_ms=<..> cpu_mean_ms=<..> cpu_max_ms=<..>
        ipopt_mean_ms=<..> ipopt_max_ms=<..> solves=<n> failures=<n>     (wall, CPU of make_step; IPOPT wall)
    PEER case=<name> ncskit=<e> lqr=<e> lqr_robust=<e> nmpc=<e|->
    PEER_RATIO_NOMINAL <ncskit / lqr_robust, nominal at 50 ms>
    PEER_RATIO_FAMILY <max over the inner corners of ncskit / lqr_robust>
    PEER_WIDE_MAX <max ncskit error over the wide variants>

Usage: ``.venv/bin/python bench/peers.py [--design FILE] [--quick] [--nmpc all|nominal|none]``. ``--quick``: three
cases (nominal 50 ms, one inner corner, one wide variant) over 4 s runs (window t >= 2 s), a one-stage 3 x 3
tuning grid and no NMPC unless asked; its figures are for testing the bench, not for comparison.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ncskit.design import load_design  # noqa: E402
from ncskit.simulation.networked import simulate  # noqa: E402

from peers_lqr import run_lqr, smith_model, tune  # noqa: E402
from peers_plant import check_against_ncskit, steady_error  # noqa: E402
from tracking import at_delay  # noqa: E402

DEFAULT_DESIGN = Path(__file__).resolve().parent.parent / "examples" / "pendulum.toml"


NOMINAL_T = 0.05
"""The delay each way of every case but the delay cases, and the delay the linear peers are tuned at [s]."""


@dataclass(frozen=True)
class Case:
    """One test plant: changes of the nominal parameters, the delay each way, and its group.

    Parameters
    ----------
    name : str
    params : dict
        Pendulum parameters that differ from the design file's (``m``, ``l``).
    T : float
        Delay each way [s].
    group : {"nominal", "inner", "wide", "delay"}
    """

    name: str
    params: dict = field(default_factory=dict)
    T: float = NOMINAL_T
    group: str = "nominal"


CASES = (
    Case("nominal_T50"),
    Case("m0.08_l0.4", {"m": 0.08, "l": 0.4}, group="inner"),
    Case("m0.08_l0.6", {"m": 0.08, "l": 0.6}, group="inner"),
    Case("m0.15_l0.4", {"m": 0.15, "l": 0.4}, group="inner"),
    Case("m0.15_l0.6", {"m": 0.15, "l": 0.6}, group="inner"),
    Case("m0.05_l0.8", {"m": 0.05, "l": 0.8}, group="wide"),
    Case("m0.25_l0.3", {"m": 0.25, "l": 0.3}, group="wide"),
    Case("nominal_T100", T=0.1, group="delay"),
    Case("nominal_T200", T=0.2, group="delay"),
)
QUICK_CASES = ("nominal_T50", "m0.15_l0.6", "m0.25_l0.3")
CHECK_CASES = ("nominal_T50", "m0.25_l0.3", "nominal_T200")
"""Where the numpy loop is checked against ncskit's true-model loop (a parameter change, the longest delay)."""
CHECK_TOLERANCE = 1e-12
SPREADS = {"lqr": 0.2, "lqr_robust": 0.3}

REFERENCE = {"amplitude": math.pi / 30, "omega": 1.0, "offset": 0.0}
DISTURBANCE = {"disturbance": "sine", "d_amplitude": 0.1, "d_omega": 2.0}


def bench_design(design, t_final: float):
    """``design`` with the bench's reference, disturbance and horizon (its initial states kept).

    Parameters
    ----------
    design : Design
    t_final : float

    Returns
    -------
    Design
    """
    return design.with_(reference=REFERENCE, scenario={**DISTURBANCE, "t_final": t_final})


def with_delay(design, T: float):
    """``design`` with the delay T each way, whatever delay it was written for, the rollout's block length kept.

    A design written with unequal delays gets T both ways. A predictor that counts its rollout blocks over the
    horizon (``predictor.blocks``) gets the count that keeps the samples per block (``tracking.at_delay``); one
    that states the block length itself keeps it as it is.

    Parameters
    ----------
    design : Design
    T : float
        Delay each way [s], a positive multiple of ``timing.h``.

    Returns
    -------
    Design
    """
    h = design.timing.h
    m = int(round(T / h))
    if m < 1 or abs(m * h - T) > 1e-12:
        raise ValueError(f"T = {T!r}: must be a positive multiple of timing.h = {h!r}")
    if equal_delay(design) == m * h:
        return design
    if hasattr(design.predictor, "blocks"):
        return at_delay(design, m * h)
    return design.with_(timing={"T": m * h})


def equal_delay(design) -> float | None:
    """The design's delay each way [s], or None when its two delays differ.

    Parameters
    ----------
    design : Design

    Returns
    -------
    float or None
    """
    timing = design.timing
    T = getattr(timing, "T", None)
    if getattr(timing, "T_sc", None) is not None and timing.T_sc != getattr(timing, "T_ca", None):
        return None
    return T


def case_design(bench, case: Case):
    """The ncskit design on the case's plant and delay (the controller's own settings unchanged).

    Parameters
    ----------
    bench : Design
        From ``bench_design``.
    case : Case

    Returns
    -------
    Design
    """
    # merged, not replaced: a missing parameter would fall back to the registry default (g_d among them)
    out = bench.with_(plant={"params": {**bench.plant.params, **case.params}}) if case.params else bench
    return with_delay(out, case.T)


def ncskit_error(design, after: float) -> float:
    """max |y - y_d(t - T)| for t >= after of ``simulate(design)``.

    Parameters
    ----------
    design : Design
    after : float

    Returns
    -------
    float
    """
    traj = simulate(design)
    return float(steady_error(traj.t, traj.x[:, 0], traj.x_delayed_ref[:, 0], after))


def fmt(e) -> str:
    """An error as printed in a PEER line: 4 significant digits, ``inf`` for a diverged run, ``-`` for none."""
    if e is None:
        return "-"
    return "inf" if not math.isfinite(e) else f"{e:.4g}"


def ratio(a: float, b: float) -> float:
    """a / b, inf when b is 0 or either is not finite."""
    return a / b if (b > 0 and math.isfinite(a) and math.isfinite(b)) else float("inf")


def run(argv=None) -> dict:
    """Run the bench; print its lines; return the numbers.

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    dict
    """
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--design", default=str(DEFAULT_DESIGN), help="ncskit design file (default %(default)s)")
    p.add_argument("--quick", action="store_true", help="three cases, 4 s runs, coarse tuning, no NMPC")
    p.add_argument("--nmpc", choices=("all", "nominal", "none"), default=None,
                   help="cases the NMPC runs on: every case, the nominal plant at each delay, or none "
                        "(default: all; with --quick: none)")
    args = p.parse_args(argv)
    try:
        design = load_design(args.design)
    except (ValueError, OSError) as exc:
        raise SystemExit(f"--design {args.design}: {exc}") from None
    if design.plant.name != "pendulum":
        raise SystemExit(f"--design {args.design}: plant.name = {design.plant.name!r}; the peers model the pendulum")
    quick = args.quick
    t_final, after = (4.0, 2.0) if quick else (20.0, 10.0)
    stages = (3,) if quick else (7, 5, 5)
    nmpc_mode = args.nmpc or ("none" if quick else "all")
    cases = [c for c in CASES if c.name in QUICK_CASES] if quick else list(CASES)
    bench = bench_design(design, t_final)
    # the peers' nominal model, timing and initial states: the design at the nominal delay
    nominal = with_delay(bench, NOMINAL_T)
    T0 = NOMINAL_T
    start = time.perf_counter()

    def log(line: str) -> None:
        print(line, flush=True)

    written = equal_delay(design)
    written = f"T = {written * 1e3:g} ms" if written is not None else "unequal delays"
    log(f"design {args.design} (hash {bench.hash[:12]}, predictor {bench.predictor.kind!r}, {written}; every case "
        f"sets its own delay), "
        f"{t_final:g} s runs, error max |y - y_d(t - T)| for t >= {after:g} s" + (" [quick]" if quick else ""))

    # 1. the numpy loop against ncskit's own loop
    for case in cases:
        if case.name not in CHECK_CASES or (quick and case.name != "nominal_T50"):
            continue
        oracle = case_design(bench, case).with_(predictor={"kind": "true_model"})
        diff = check_against_ncskit(oracle, simulate(oracle))
        log(f"PEER_PLANT_CHECK case={case.name} state={diff['state']:.3g} u_applied={diff['u_applied']:.3g} "
            f"y_m={diff['y_m']:.3g}")
        if max(diff.values()) > CHECK_TOLERANCE:
            raise SystemExit(f"the numpy loop differs from ncskit's on {case.name} by {max(diff.values()):.3g} "
                             f"(> {CHECK_TOLERANCE:g}): the peers' figures would not be comparable")

    # 2. tuning, on the nominal plant with f and g scaled only, at the design's delay
    gains = {}
    for label, spread in SPREADS.items():
        log(f"tuning {label}: Q = diag(q1, q2), R = 1, worst case over f, g scaled by 1 +- {spread:g}, T = "
            f"{T0 * 1e3:g} ms")
        tuning = tune(nominal, T0, spread, t_final=t_final, after=after, stages=stages, log=log)
        gains[label] = tuning.K
        log(f"PEER_TUNING {label} T={T0:g} spread={spread:g} q1={tuning.q1:.4g} q2={tuning.q2:.4g} r=1 "
            f"K={tuning.K[0]:.4g},{tuning.K[1]:.4g} worst={tuning.objective:.4g}")

    # 3. the linear peers on the test plants, one batched run per delay
    errors = {c.name: {} for c in cases}
    labels = list(SPREADS)
    for T in sorted({c.T for c in cases}):
        at_T = [c for c in cases if c.T == T]
        sm = smith_model(nominal, T)
        runs, _ = run_lqr(nominal, sm, np.array([gains[lab] for lab in labels]), [c.params for c in at_T], t_final)
        ref = nominal.reference.vector(runs.t - T, 2)[0]
        e = steady_error(runs.t, runs.x[:, 0, :], ref, after).reshape(len(labels), len(at_T))
        for i, lab in enumerate(labels):
            for j, c in enumerate(at_T):
                errors[c.name][lab] = float(e[i, j])

    # 4. the NMPC
    nmpc_cases = {"all": [c.name for c in cases], "nominal": [c.name for c in cases if not c.params],
                  "none": []}[nmpc_mode]
    if nmpc_cases:
        from peers_nmpc import available, run_nmpc

        if not available():
            log("do-mpc is not installed (pip install -e '.[bench]'): the NMPC column is skipped")
            nmpc_cases = []
        for case in cases:
            if case.name in nmpc_cases:
                res = run_nmpc(nominal, case.T, case.params, t_final, after)
                errors[case.name]["nmpc"] = res.error
                log(f"PEER_NMPC case={case.name} make_step_mean_ms={res.make_step_mean * 1e3:.3g} "
                    f"make_step_max_ms={res.make_step_max * 1e3:.3g} cpu_mean_ms={res.make_step_cpu_mean * 1e3:.3g} "
                    f"cpu_max_ms={res.make_step_cpu_max * 1e3:.3g} ipopt_mean_ms={res.ipopt_mean * 1e3:.3g} "
                    f"ipopt_max_ms={res.ipopt_max * 1e3:.3g} solves={res.solves} failures={res.failures}")

    # 5. ncskit, and the lines
    for case in cases:
        errors[case.name]["ncskit"] = ncskit_error(case_design(bench, case), after)
        row = errors[case.name]
        log(f"PEER case={case.name} ncskit={fmt(row['ncskit'])} lqr={fmt(row['lqr'])} "
            f"lqr_robust={fmt(row['lqr_robust'])} nmpc={fmt(row.get('nmpc'))}")
    by_group = {g: [c.name for c in cases if c.group == g] for g in ("inner", "wide")}
    nominal = ratio(errors["nominal_T50"]["ncskit"], errors["nominal_T50"]["lqr_robust"])
    family = max(ratio(errors[n]["ncskit"], errors[n]["lqr_robust"]) for n in by_group["inner"])
    wide = max(errors[n]["ncskit"] for n in by_group["wide"])
    log(f"PEER_RATIO_NOMINAL {fmt(nominal)}")
    log(f"PEER_RATIO_FAMILY {fmt(family)}")
    log(f"PEER_WIDE_MAX {fmt(wide)}")
    log(f"({time.perf_counter() - start:.0f} s)")
    return {"errors": errors, "gains": gains, "ratio_nominal": nominal, "ratio_family": family, "wide_max": wide}


if __name__ == "__main__":
    run()
