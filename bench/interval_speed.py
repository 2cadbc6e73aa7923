"""Speed and tightness of the rigorous bounds (``ncskit.verification.interval`` / ``box_function`` / ``branch_bound``).

    .venv/bin/python bench/interval_speed.py [--repeats 3] [--out bench/interval_speed.json]

Prints, for the pendulum benchmark (``pendulum_design()``: Omega = [-0.6, 0.6] x [-1.5, 1.5], U = u_max = 15):

1. interval evaluation throughput of the value-and-gradient tape of dh/dx1, h = f + g u, for 1 to 10^4 boxes;
2. the mean-value form against the natural extension: overestimate of the range of f on boxes of half-width r
   (the range from a 101 x 101 sample), so the order (linear / quadratic) can be read off;
3. sup and inf (rtol 1e-6) of f and g over Omega, of each entry of dh/dx and of ||dh/dx||_2, ||dh/dx||_inf over
   Omega x [-U, U]:
   the bound, the reached value, the relative gap, the number of boxes and the time (a six-coordinate case, with
   m, l and a friction coefficient boxed, is in tests/verification/test_branch_bound.py);
4. a hard case: sup |h - h*| of the NN model with the identified prior weights (|W| up to 5e3, strong cancellation
   between the Gaussians) under a fixed box budget, to show what first-order interval bounds cannot do;
5. with python-flint installed: the largest error of numpy's elementary functions, in floats (ulps) from the
   exact value (arb, 200 bits), over the points of tests/verification/test_interval.py, against ``ULPS``.

Times are process CPU time (time descheduled by other programs does not count), minima over ``repeats``.
"""
from __future__ import annotations

import argparse
import json
import time

import casadi as ca
import numpy as np

from ncskit.design import pendulum_design
from ncskit.design.model import regressor
from ncskit.verification.box_function import BoxFunction
from ncskit.verification.branch_bound import inf_bound, sup_bound, sup_norm_bound
from ncskit.verification.interval import ULPS


def _timed(fn, repeats):
    best, out = np.inf, None
    for _ in range(repeats):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return out, best


def _functions(design):
    plant = design.plant
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    h = plant.f(x) + plant.g(x) * u
    fx = ca.Function("f", [x], [plant.f(x)])
    gx = ca.Function("g", [x], [plant.g(x)])
    dh = ca.Function("dh_dx", [x, u], [ca.jacobian(h, x)])
    A_last = np.asarray(design.gains.A_s)[-1, :]
    W0 = np.asarray(design.adaptation.prior, float)
    resid = plant.f(x) - ca.dot(ca.DM(A_last), x) + plant.g(x) * u - (design.adaptation.g_c * u
                                                                       + ca.dot(ca.DM(W0), regressor(design, x, u)))
    nn = ca.Function("nn_residual", [x, u], [resid])
    return fx, gx, dh, nn


def _regions(design):
    """Omega and R = Omega x [-U, U] as (lo, hi) lists."""
    lo, hi, U = list(design.plant.omega.lo), list(design.plant.omega.hi), design.plant.u_max
    return (lo, hi), (lo + [-U], hi + [U])


def throughput(dh, region, repeats):
    bf = BoxFunction(dh, entry=0)
    rows = []
    for n in (1, 100, 1000, 10000):
        lo = np.tile(region[0], (n, 1))
        _, t = _timed(lambda: bf.value_and_gradient(lo, lo + 0.01), repeats)
        rows.append({"boxes": n, "ms": 1e3 * t, "us_per_box": 1e6 * t / n})
        print(f"  {n:6d} boxes: {1e3 * t:8.2f} ms  ({1e6 * t / n:9.2f} us/box)")
    print(f"  tape: {bf._fg.fun.n_instructions()} instructions (value and gradient)")
    return rows


def tightness(fx):
    bf = BoxFunction(fx)
    c = np.array([0.3, 0.7])
    rows = []
    for r in (1e-1, 1e-2, 1e-3, 1e-4):
        lo, hi = c - r, c + r
        axes = [np.linspace(a, b, 101) for a, b in zip(lo, hi)]
        vals = bf.evaluate(np.stack(np.meshgrid(*axes), -1).reshape(-1, 2))
        w = vals.max() - vals.min()
        nat, enc = bf.natural([lo], [hi]), bf.enclose([lo], [hi])
        row = {"r": r, "range": w, "natural_excess": float(nat.hi[0] - nat.lo[0] - w),
               "centred_excess": float(enc.hi[0] - enc.lo[0] - w)}
        rows.append(row)
        print(f"  r = {r:7.0e}: range {w:.3e}, overestimate natural {row['natural_excess']:.3e}, "
              f"mean-value {row['centred_excess']:.3e}")
    return rows


def bounds(fx, gx, dh, omega, region, repeats):
    cases = [("f on Omega", fx, omega, {}), ("g on Omega", gx, omega, {}),
             ("dh/dx1 on Omega x [-U,U]", dh, region, {"entry": 0}),
             ("dh/dx2 on Omega x [-U,U]", dh, region, {"entry": 1})]
    rows = []
    for name, fun, (lo, hi), kw in cases:
        for sense, fn in (("sup", sup_bound), ("inf", inf_bound)):
            b, t = _timed(lambda: fn(fun, lo, hi, rtol=1e-6, **kw), repeats)
            rows.append(_row(f"{sense} {name}", b, t))
    for ord_, label in ((2, "2"), (np.inf, "inf")):
        b, t = _timed(lambda: sup_norm_bound(dh, *region, ord=ord_, rtol=1e-6), repeats)
        rows.append(_row(f"sup ||dh/dx||_{label} on Omega x [-U,U]", b, t))
    return rows


def _row(name, b, t):
    rel = b.gap / max(abs(b.bound), 1e-300)
    print(f"  {name:38s} bound {b.bound: .10g}  reached {b.attained: .10g}  rel gap {rel:.1e}  "
          f"boxes {b.boxes:6d}  {'converged' if b.converged else 'BUDGET'}  {1e3 * t:7.1f} ms")
    return {"case": name, "bound": b.bound, "reached": b.attained, "rel_gap": rel, "boxes": b.boxes,
            "converged": b.converged, "ms": 1e3 * t}


def hard_case(nn, region):
    b, t = _timed(lambda: sup_bound(nn, *region, rtol=1e-3, max_boxes=20000), 1)
    return _row("sup (h - h*), NN prior, 2e4 boxes", b, t)


def ulp_errors():
    try:
        import flint
    except ImportError:
        print("  python-flint not installed: skipped")
        return None
    flint.ctx.prec = 200
    rng = np.random.default_rng(0)
    base = np.concatenate([rng.uniform(-10, 10, 800), rng.uniform(-1, 1, 300) * 10.0 ** rng.integers(-12, 3, 300),
                           rng.uniform(-1e5, 1e5, 100), np.arange(-60, 61) * (np.pi / 2)])
    cases = {"exp": (np.exp, base * 7), "log": (np.log, np.abs(base) + 1e-300), "sin": (np.sin, base),
             "cos": (np.cos, base), "tan": (np.tan, base), "tanh": (np.tanh, base), "atan": (np.arctan, base),
             "sinh": (np.sinh, base * 7), "cosh": (np.cosh, base * 7), "asin": (np.arcsin, np.tanh(base)),
             "acos": (np.arccos, np.tanh(base)), "asinh": (np.arcsinh, base), "acosh": (np.arccosh, 1 + np.abs(base)),
             "atanh": (np.arctanh, 0.999 * np.tanh(base)), "expm1": (np.expm1, base * 7),
             "log1p": (np.log1p, np.abs(base))}
    worst = {}
    for name, (fn, xs) in cases.items():
        with np.errstate(over="ignore"):
            ys = fn(xs)
        err = 0.0
        for x, y in zip(xs, ys):
            exact = getattr(flint.arb(float(x)), name)()
            mid = float(exact.mid())
            if not np.isfinite(y) or mid == 0 or not exact.is_finite():
                continue
            err = max(err, float(abs(flint.arb(float(y)) - exact).upper()) / np.spacing(abs(mid)))
        worst[name] = err
    print("  " + ", ".join(f"{k} {v:.2f}" for k, v in worst.items()))
    print(f"  largest {max(worst.values()):.2f} ulp ({max(worst, key=worst.get)}); results are widened by ULPS = {ULPS}")
    return worst


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=None, help="write the figures as JSON here")
    args = ap.parse_args(argv)
    design = pendulum_design()
    fx, gx, dh, nn = _functions(design)
    omega, region = _regions(design)
    print("interval evaluation of the value-and-gradient tape of dh/dx1:")
    res = {"throughput": throughput(dh, region, args.repeats)}
    print("overestimate of the range of f on a box of half-width r around (0.3, 0.7):")
    res["tightness"] = tightness(fx)
    print("rigorous bounds, rtol 1e-6:")
    res["bounds"] = bounds(fx, gx, dh, omega, region, args.repeats)
    print("hard case (cancellation between large NN weights), rtol 1e-3:")
    res["hard_case"] = hard_case(nn, region)
    print("numpy elementary functions: largest error in ulps against arb:")
    res["ulp_errors"] = ulp_errors()
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
