"""Tracking benchmark: every method of the simulation layer on the shipped benchmark plants.

For each plant (``ncskit.design.BENCHMARK_DESIGNS``) and each delay T it prints one table row per method:
steady-state max and RMS of e = y - y_d(t - T), the ratio of max|e| to the true-model (oracle) predictor, the
max observer error ||x(t-T) - xi_hat(t)|| and max |u|. Steady state is t >= t_final / 2 of the design's own
scenario (the run the demo shows). The methods are the simulation layer's baselines
(``ncskit.simulation.baselines.baseline_variants()``) plus ``NN (shipped design)``: the design exactly as shipped, which is
the NN method the machine-readable lines refer to.

Empirical delay margin of a method: the largest T at which it stays bounded over a seeded Monte Carlo
(``ncskit.simulation.monte_carlo.monte_carlo``, initial states uniform in the design's initial ball, band-limited
random disturbances with |d| <= b_d). "Bounded" means every run stays finite and is ultimately inside Omega
around the reference tube: for t >= t_mc / 2, ||x(t) - x_d(t - T)|| <= rho, where rho is the radius of the
largest ball around every point of the reference tube that fits in Omega. The margin is found by doubling T
from the design's delay until a failure and then bisecting on a grid of ``--resolution`` seconds (T = m h, the
rollout keeps the design's block length ``predictor.block`` samples, so the grid step is adjusted until 2m is a
multiple of it). Bisection assumes boundedness is monotone in T; the log of every evaluated T is printed.

Machine-readable lines::

    RATIO_TO_TRUE_MODEL <plant> <T> <ratio>     NN (shipped design) max|e| / true model max|e|
    DELAY_MARGIN_RATIO <plant> <ratio>           NN (shipped design) margin / true model margin
    DELAY_MARGIN <plant> <method> <T>            every method's margin (">=" prefix: not found below --t-max)

Usage: ``.venv/bin/python bench/tracking.py [--quick] [--plants pendulum,...] [--json FILE]``.

``--robustness FILE`` instead runs one design file against other pendulum plants and delays (``ROBUSTNESS_CASES``):
the controller is unchanged, only the simulated plant's (m, l) or the delay T each way differ; one line per case,
``ROBUSTNESS <case> <max|y - y_d(t - T)| for t >= 10 s>`` on the design's own scenario.
``--quick`` is the pendulum at T = 50 ms (all methods) with the margins of the NN and the true model only, and
10 s Monte Carlo runs (4 per delay); the full run uses 20 s runs and every method's margin.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from ncskit.design import BENCHMARK_DESIGNS, predictor_kind
from ncskit.simulation.baselines import IDEAL, baseline_design, baseline_labels
from ncskit.simulation.monte_carlo import monte_carlo
from ncskit.simulation.networked import simulate, tracking_metrics
from ncskit.verification.delay_margin import bisect_largest

SHIPPED = "NN (shipped design)"
TRUE = predictor_kind("true_model").label

DELAYS = {"pendulum": (0.02, 0.05, 0.1, 0.2), "van_der_pol": (0.02, 0.05, 0.1), "third_order": (0.02, 0.05, 0.1)}
QUICK_DELAYS = {"pendulum": (0.05,)}


ROBUSTNESS_CASES = (
    ("nominal", None, None), ("m0.08_l0.4", (0.08, 0.4), None), ("m0.08_l0.6", (0.08, 0.6), None),
    ("m0.15_l0.4", (0.15, 0.4), None), ("m0.15_l0.6", (0.15, 0.6), None), ("wide_m0.05_l0.8", (0.05, 0.8), None),
    ("wide_m0.25_l0.3", (0.25, 0.3), None), ("T=0.1", None, 0.1), ("T=0.2", None, 0.2),
)
"""(label, plant (m, l) or None for the design's, one-way delay T or None for the design's)."""


def robustness_case(design, plant_ml, T):
    """``design`` run on the pendulum with mass and length ``plant_ml`` and/or at delay ``T``.

    The pendulum's m and l enter only its dynamics (the controller uses the prior model, g_d, u_max and the
    region), so the controller step is the design's own; ``main`` checks that on a random input.
    """
    d = design if T is None else at_delay(design, T)
    if plant_ml is not None:
        m, l = plant_ml
        d = d.with_(plant={"params": {**d.plant_settings.params, "m": m, "l": l}})
    return d


def _same_controller(a, b) -> bool:
    from ncskit.design import controller_layout, controller_step, initial_controller_state

    rng = np.random.default_rng(0)
    state = initial_controller_state(a) + 0.01 * rng.standard_normal(controller_layout(a).size)
    args = (0.03, a.reference.vector(0.3, a.n), 1.0, state)
    return all(np.array_equal(np.asarray(x), np.asarray(y))
               for x, y in zip(controller_step(a)(*args), controller_step(b)(*args)))


def robustness(path: str) -> dict:
    """Print and return ``ROBUSTNESS`` lines of the design file ``path`` (``ROBUSTNESS_CASES``)."""
    from ncskit.design import load_design

    design = load_design(path)
    print(f"design {path} ({design.hash[:12]}), scenario {design.scenario.t_final:g} s, d = "
          f"{design.scenario.d_amplitude:g} sin({design.scenario.d_omega:g} t), figure max|y - y_d(t - T)|, t >= 10 s",
          flush=True)
    out = {}
    for label, plant_ml, T in ROBUSTNESS_CASES:
        d = robustness_case(design, plant_ml, T)
        if plant_ml is not None and not _same_controller(robustness_case(design, None, T), d):
            raise SystemExit(f"{label}: the plant's m, l changed the controller step")
        start = time.perf_counter()
        m = tracking_metrics(simulate(d), after=10.0)
        out[label] = m["max_tracking"]
        print(f"ROBUSTNESS {label} {m['max_tracking']:.3g}  (max|u| {m['max_u']:.3g}, "
              f"{time.perf_counter() - start:.0f} s)", flush=True)
    return out


def method_labels() -> list[str]:
    return [SHIPPED] + baseline_labels()


def method_design(design, label: str):
    """The design of method ``label`` built from the shipped ``design``."""
    return design if label == SHIPPED else baseline_design(design, label)


def substep_samples(design) -> int:
    """Samples per rollout block, r = predictor.block."""
    return design.predictor.block


def at_delay(design, T: float):
    """``design`` with one-way delay T (a multiple of h), keeping the rollout's block length."""
    h = design.timing.h
    r = substep_samples(design)
    m = int(round(T / h))
    if m == 0:
        return design.with_(timing={"T": 0.0})
    if (2 * m) % r:
        raise ValueError(f"T = {T!r}: 2T/h = {2 * m} is not a multiple of the block length {r}")
    return design.with_(timing={"T": m * h}, predictor={"block": r})


def tube_room(design) -> float:
    """Radius of the largest ball around every point of the reference tube that fits inside Omega."""
    n = design.n
    ref = design.reference
    bounds = ref.derivative_amplitudes(n - 1)
    centre = np.zeros(n)
    centre[0] = ref.offset
    lo, hi = np.array(design.plant.omega.lo), np.array(design.plant.omega.hi)
    return float(np.min(np.minimum(hi - (centre + bounds), (centre - bounds) - lo)))


def metrics(design, after: float | None = None) -> dict:
    """Steady-state figures of one run of the design's own scenario (t >= after, default t_final / 2)."""
    tr = simulate(design)
    return tracking_metrics(tr, tr.t[-1] / 2 if after is None else after)


def bounded(design, runs: int, t_final: float, seed: int = 0, threads: int = 2) -> tuple[bool, float]:
    """Seeded Monte Carlo: (every run ultimately inside the tube ball of Omega, worst late tracking norm)."""
    mc = monte_carlo(design, runs, t_final=t_final, seed=seed, threads=threads, batch=runs, progress=False,
                     backend="vm")
    late = mc.t >= t_final / 2
    env = mc.envelopes["tracking"][:, late]
    worst = float(np.nanmax(env)) if np.all(np.isfinite(env)) else float("inf")
    ok = (not bool(np.any(mc.diverged))) and worst <= tube_room(design)
    return ok, worst


def delay_margin(design, runs: int, t_final: float, resolution: float, t_max: float, seed: int = 0,
                 log=None) -> tuple[float, bool]:
    """Largest bounded T on the grid (doubling from the design's T, then bisection).

    Returns (margin, found): ``found`` is False when no failure was met up to ``t_max`` (margin >= t_max).
    """
    h = design.timing.h
    r = substep_samples(design)
    unit = max(1, int(round(resolution / h)))
    while (2 * unit) % r:
        unit += 1
    cache: dict[int, bool] = {}

    def ok(j: int) -> bool:
        if j not in cache:
            T = j * unit * h
            start = time.perf_counter()
            res, worst = bounded(at_delay(design, T), runs, t_final, seed)
            cache[j] = res
            if log is not None:
                log(f"    T = {T:.3f} s: {'bounded' if res else 'NOT bounded'} (late max ||x - x_d|| = {worst:.3g}, "
                    f"{time.perf_counter() - start:.0f} s)")
        return cache[j]

    j_max = max(1, int(math.floor(t_max / (unit * h) + 1e-9)))
    lo = max(1, int(round(design.timing.T / (unit * h))))
    if not ok(lo):
        hi, lo = lo, 0
    else:
        hi = min(2 * lo, j_max)
        while ok(hi):
            if hi >= j_max:
                return hi * unit * h, False
            lo, hi = hi, min(2 * hi, j_max)
    return bisect_largest(ok, lo, hi) * unit * h, True


def fmt_ratio(x: float) -> str:
    return "inf" if not math.isfinite(x) else f"{x:.3f}"


def run(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="pendulum at T = 50 ms; margins of NN and true model only")
    p.add_argument("--plants", default=None, help="comma-separated subset of " + ",".join(BENCHMARK_DESIGNS))
    p.add_argument("--runs", type=int, default=None, help="Monte Carlo runs per delay (default 4)")
    p.add_argument("--mc-time", type=float, default=None, help="Monte Carlo horizon in s (default 20, quick 10)")
    p.add_argument("--resolution", type=float, default=None, help="margin grid in s (default 0.01)")
    p.add_argument("--t-max", type=float, default=1.0, help="largest delay searched (s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-margin", action="store_true", help="table only")
    p.add_argument("--margin-methods", default=None,
                   help="comma-separated method labels whose margin is searched (default: all; quick: NN and true model)")
    p.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    p.add_argument("--robustness", default=None, metavar="FILE",
                   help="only run the design file FILE on other plants and delays (ROBUSTNESS_CASES)")
    args = p.parse_args(argv)
    if args.robustness:
        return robustness(args.robustness)
    quick = args.quick
    plants = args.plants.split(",") if args.plants else (["pendulum"] if quick else list(BENCHMARK_DESIGNS))
    runs = args.runs or 4
    t_mc = args.mc_time or (10.0 if quick else 20.0)
    res = args.resolution or 0.01
    if args.margin_methods:
        margin_methods = [lab.strip() for lab in args.margin_methods.split(",")]
        unknown = [lab for lab in margin_methods if lab not in method_labels() or lab == IDEAL]
        if unknown:
            raise SystemExit(f"--margin-methods: unknown {unknown}; known: {method_labels()[:1] + method_labels()[2:]}")
        margin_methods = list(dict.fromkeys([SHIPPED, TRUE] + margin_methods))
    else:
        margin_methods = [SHIPPED, TRUE] if quick else [lab for lab in method_labels() if lab != IDEAL]
    out = {"table": [], "ratios": [], "margins": {}, "margin_ratio": {}, "settings": vars(args)}
    start = time.perf_counter()

    def log(line: str) -> None:
        print(line, flush=True)

    for plant in plants:
        if plant not in BENCHMARK_DESIGNS:
            raise SystemExit(f"unknown plant {plant!r}; known: {list(BENCHMARK_DESIGNS)}")
        design = BENCHMARK_DESIGNS[plant]()
        delays = (QUICK_DELAYS.get(plant, (design.timing.T,)) if quick else DELAYS.get(plant, (design.timing.T,)))
        log(f"\n== {plant} (design {design.hash[:12]}, shipped T = {design.timing.T * 1e3:g} ms, "
            f"predictor {design.predictor.kind!r}, learn {design.adaptation.learn!r})")
        head = (f"{'T [ms]':>7s} {'method':26s} {'max|e|':>10s} {'RMS e':>10s} {'ratio':>8s} {'max obs':>10s} "
                f"{'max|u|':>8s}")
        log("steady state t >= t_final/2 of the design's scenario, e = y - y_d(t-T); ratio = max|e| / true model")
        log(head)
        log("-" * len(head))
        for T in delays:
            dT = at_delay(design, T)
            rows = {label: metrics(method_design(dT, label)) for label in method_labels()}
            ref = rows[TRUE]["max_tracking"]
            for label, m in rows.items():
                ratio = m["max_tracking"] / ref if ref > 0 else float("inf")
                m["ratio"] = ratio
                log(f"{T * 1e3:7.0f} {label:26s} {m['max_tracking']:10.4g} {m['rms_tracking']:10.4g} "
                    f"{fmt_ratio(ratio):>8s} {m['max_observer']:10.4g} {m['max_u']:8.3g}")
                out["table"].append({"plant": plant, "T": T, "method": label, **m})
            out["ratios"].append((plant, T, rows[SHIPPED]["ratio"]))
        for T_ratio in [r for r in out["ratios"] if r[0] == plant]:
            log(f"RATIO_TO_TRUE_MODEL {plant} {T_ratio[1]:g} {fmt_ratio(T_ratio[2])}")
        if args.no_margin:
            continue
        log(f"\nempirical delay margin ({runs} seeded Monte Carlo runs of {t_mc:g} s per delay, grid {res:g} s, "
            f"bounded = ultimately within rho = {tube_room(design):.3g} of the tube):")
        margins = {}
        for label in margin_methods:
            log(f"  {label}:")
            T_m, found = delay_margin(method_design(design, label), runs, t_mc, res, args.t_max, args.seed, log)
            margins[label] = (T_m, found)
            log(f"  {label}: margin {'' if found else '>= '}{T_m:.3f} s")
        out["margins"][plant] = margins
        for label, (T_m, found) in margins.items():
            log(f"DELAY_MARGIN {plant} {label.replace(' ', '_')} {'' if found else '>='}{T_m:.3f}")
        nn, tm = margins[SHIPPED][0], margins[TRUE][0]
        ratio = nn / tm if tm > 0 else float("inf")
        out["margin_ratio"][plant] = ratio
        if not margins[TRUE][1]:
            log(f"  note: the true model's margin is only known to be >= {tm:.3f} s (raise --t-max), so the ratio "
                f"below is an upper bound")
        if not margins[SHIPPED][1]:
            log(f"  note: the NN's margin is only known to be >= {nn:.3f} s, so the ratio below is a lower bound")
        log(f"DELAY_MARGIN_RATIO {plant} {fmt_ratio(ratio)}")
    log(f"\ntotal wall time {time.perf_counter() - start:.0f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=str)
    return out


if __name__ == "__main__":
    run(sys.argv[1:])
