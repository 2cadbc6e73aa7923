"""The rigorous plant constants of the shipped designs beside the grid values they replaced.

For each benchmark design (``ncskit.design.BENCHMARK_DESIGNS``) it prints, per constant of
``ncskit.verification.plant_bounds``, the rigorous bound, the value the branch and bound reached (a point where
the function takes it), and the maximum over the dense grid of Omega the certificate samples (200^2 for n = 2),
with the time the bounds took::

    CONSTANT <plant> <name> bound=<b> reached=<r> grid=<g>
    PLANT_BOUNDS_TIME <plant> <seconds>

Usage: ``.venv/bin/python bench/rigorous_constants.py``.
"""
from __future__ import annotations

import sys
import time

import casadi as ca
import numpy as np

from ncskit.design import BENCHMARK_DESIGNS
from ncskit.verification.assumptions import grid_points
from ncskit.verification.branch_bound import inf_bound, sup_bound, sup_norm_bound
from ncskit.verification.plant_bounds import RTOL, plant_bounds


def grid_values(design) -> dict:
    """The same constants as maxima (minima) over the certificate's dense grid."""
    n, plant = design.n, design.plant
    x = ca.SX.sym("x", n)
    row = ca.DM(design.gains.A_s[-1, :]).T
    f = plant.f(x)
    f0 = f - ca.mtimes(row, x)
    g = plant.g(x)
    X = plant.omega.grid(grid_points(design))
    F = ca.Function("p", [x], [f, ca.jacobian(f0, x).T, g, ca.jacobian(g, x).T]).map(X.shape[0])
    fv, df0, gv, dg = (np.array(a) for a in F(X.T))
    U = float(plant.u_max)
    J = np.concatenate([df0 - U * dg, df0 + U * dg], axis=1).T
    b = plant_bounds(design)
    out = {f"J_lo[{i}]": J[:, i].min() for i in range(n)}
    out.update({f"J_hi[{i}]": J[:, i].max() for i in range(n)})
    out.update(L_h=np.linalg.norm(J - b.K, axis=1).max(), L_h_uncentred=np.linalg.norm(J, axis=1).max(),
               f_abs_sup=np.abs(fv).max(), g_min=gv.min(), g_max=gv.max())
    return out


def reached_values(design) -> dict:
    """The values the branch and bound certainly reaches (recomputed, to print them beside the bounds)."""
    n, plant = design.n, design.plant
    x, v = ca.SX.sym("x", n), ca.SX.sym("v")
    row = ca.DM(design.gains.A_s[-1, :]).T
    f0 = plant.f(x) - ca.mtimes(row, x)
    U = float(plant.u_max)
    lo, hi = np.array(plant.omega.lo), np.array(plant.omega.hi)
    zlo, zhi = np.concatenate([lo, [-U]]), np.concatenate([hi, [U]])
    jf = ca.Function("J", [ca.vertcat(x, v)], [ca.jacobian(f0 + plant.g(x) * v, x).T])
    out = {f"J_lo[{i}]": inf_bound(jf, zlo, zhi, entry=i, rtol=RTOL).attained for i in range(n)}
    out.update({f"J_hi[{i}]": sup_bound(jf, zlo, zhi, entry=i, rtol=RTOL).attained for i in range(n)})
    b = plant_bounds(design)
    centred = ca.Function("Jc", [ca.vertcat(x, v)], [jf(ca.vertcat(x, v)) - ca.DM(b.K)])
    out["L_h"] = sup_norm_bound(centred, zlo, zhi, rtol=RTOL).attained
    out["L_h_uncentred"] = sup_norm_bound(jf, zlo, zhi, rtol=RTOL).attained
    gf = ca.Function("g", [x], [plant.g(x)])
    out["f_abs_sup"] = sup_norm_bound(ca.Function("f", [x], [plant.f(x)]), lo, hi, ord=1, rtol=RTOL).attained
    out["g_min"] = inf_bound(gf, lo, hi, rtol=RTOL).attained
    out["g_max"] = sup_bound(gf, lo, hi, rtol=RTOL).attained
    return out


def main() -> int:
    for name, make in BENCHMARK_DESIGNS.items():
        design = make()
        start = time.perf_counter()
        b = plant_bounds(design)
        took = time.perf_counter() - start
        bounds = {f"J_lo[{i}]": b.J_lo[i] for i in range(design.n)}
        bounds.update({f"J_hi[{i}]": b.J_hi[i] for i in range(design.n)})
        bounds.update(L_h=b.L_h, L_h_uncentred=b.L_h_uncentred, f_abs_sup=b.f_abs_sup, g_min=b.g_min, g_max=b.g_max)
        grid, reached = grid_values(design), reached_values(design)
        for key, value in bounds.items():
            print(f"CONSTANT {name} {key} bound={value:.15g} reached={reached[key]:.15g} grid={grid[key]:.15g}")
        print(f"CONSTANT {name} T3f bound={b.T3f:.6g}")
        print(f"CONSTANT {name} T3g bound={b.T3g:.6g}")
        print(f"PLANT_BOUNDS_TIME {name} {took:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
