"""``certify(design)``: every condition of docs/theory.md as a named check, the radii, alpha and beta."""
from __future__ import annotations

import math
import time

import numpy as np

from .adaptive import adaptive_theorem
from .assumptions import Assumptions, assumption_checks, compute_assumptions
from .bounded_real import gain_condition, robust_observer
from .certificate import Certificate
from .checks import make_check
from .containment import containment_checks
from .controller import controller_radius, saturation_checks, tracking_gain
from .counterexample import controller_counterexample, observer_counterexample
from .coverage import covered_by_proof
from .discrete import discrete_checks
from .filters import l1_gain
from .kyp import kyp_check
from .lyapunov import lyapunov_check
from .predictor import prediction_bound

__all__ = ["certify", "filter_gains"]

INF = math.inf


def filter_gains(design) -> dict:
    """L1 gains of N(s)^-1 (N1), of its state (sI-A_N)^-1 B_N (Z1) and of C_N (sI-A_N)^-1 (C1)."""
    g = design.gains
    if design.n == 1:
        return {"N1": 1.0, "Z1": 0.0, "C1": 0.0}
    A, B, C = g.A_N, g.B_N, g.C_N
    r = A.shape[0]
    N1 = float(l1_gain(A, B, C.reshape(1, r))[0])
    Z1 = float(np.linalg.norm(l1_gain(A, B, np.eye(r))))
    # C1: sup-norm gain from an r-vector input to C x, bounded by the 2-norm of the per-input L1 gains
    C1 = float(np.linalg.norm([l1_gain(A, np.eye(r)[:, j], C.reshape(1, r))[0] for j in range(r)]))
    return {"N1": N1, "Z1": Z1, "C1": C1}


def _boxes(design, robust, pred, ctrl) -> dict:
    """Componentwise bounds |e_i|, |e_p,i|, |eps_i| from the ellipsoids and the L1 gains (T17)."""
    n = design.n
    inf = np.full(n, INF)
    out = {"observer": inf, "observer_all_time": inf, "prediction": inf, "tracking": inf}
    if robust is not None:
        d = np.sqrt(np.diag(np.linalg.inv(robust["P"])))
        out["observer"] = np.sqrt(robust["level"]) * d
        out["observer_all_time"] = np.asarray(robust["box_all"])
    if pred is not None:
        out["prediction"] = pred["r_pP"] * np.sqrt(np.diag(np.linalg.inv(pred["P"])))
    if ctrl is not None:
        out["tracking"] = np.asarray(ctrl["track_box"])
    return out


def certify(design, assumptions: Assumptions | None = None, starts: int = 10) -> Certificate:
    """See ``_certify``; BLAS runs single-threaded inside (on a shared 2-core machine the threaded BLAS is
    two orders of magnitude slower for these small problems)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _certify(design, assumptions, starts)


def _certify(design, assumptions: Assumptions | None = None, starts: int = 10) -> Certificate:
    """Check every condition of Theorems 1-2 (docs/theory.md) for ``design``.

    Parameters
    ----------
    design : ncskit.design.Design
    assumptions : Assumptions, optional
        What the proof takes as given. Default: ``compute_assumptions(design)`` from the true f, g.
    starts : int
        IPOPT starts per counterexample search.

    Returns
    -------
    Certificate
        ``passed`` is True only when every check passes. Radii are inf where a theorem's conditions fail.
    """
    t0 = time.perf_counter()
    asm = compute_assumptions(design) if assumptions is None else assumptions
    g = design.gains
    n = design.n
    checks = [covered_by_proof(design)]
    checks += assumption_checks(design, asm)

    c_lyap, _ = lyapunov_check(g.A_s)
    checks.append(c_lyap)
    c_kyp, _, _ = kyp_check(g.A_o, g.b0, g.c)
    checks.append(c_kyp)

    # Theorem 1 (a)
    c_gain, A_K = gain_condition(g.A_o, g.b, asm.K, asm.L_h)
    checks.append(c_gain)
    e0 = np.asarray(design.x0 - design.xhat0, float)
    robust = robust_observer(A_K, g.b, asm.L_h, asm.delta_bar, e0, design.scenario.initial_radius) \
        if c_gain.passed else None
    checks.append(make_check(
        "robust_observer_lmi", robust["alpha"] if robust else INF, 0.0, ">",
        (f"(T8) feasible: a = {robust['a']:.4g}, mu = {robust['mu']:.4g}, delta_bar = {asm.delta_bar:.4g}, "
         f"r_e = {robust['r_e']:.4g}") if robust else "(T8) not attempted or infeasible (gain condition fails)",
        "(T8)", extra_ok=robust is not None))

    # Theorem 1 (b)
    filt = filter_gains(design)
    ad_checks, ad_radii = adaptive_theorem(design, asm, robust, filt)
    checks += ad_checks

    # Lemma 2
    horizon = 2 * design.timing.T
    pred = None
    if robust is not None:
        pred = prediction_bound(g.A_s, g.b, asm.J_lo, asm.J_hi, horizon, asm.delta_bar, robust["P"], robust["level"])
    checks.append(make_check(
        "prediction_lognorm", pred["nu"] if pred else INF, INF, "<",
        (f"(T13) weighted log norm nu = {pred['nu']:.4g} over the Jacobian box, r_p = {pred['r_p']:.4g} over "
         f"2T = {horizon:g} s") if pred else "(T13) not available (observer bound missing) or infeasible",
        "(T13)", extra_ok=pred is not None))

    # Theorem 2
    # Lambda Hurwitz and k > 0 (T15) hold for every design that can be built (settings validation)
    ctl = design.controller
    ctrl = controller_radius(design, asm, pred) if pred else None

    box = _boxes(design, robust, pred, ctrl)
    radii = {
        "observer": robust["r_e"] if robust else INF,
        "observer_all_time": robust["r_e_all"] if robust else INF,
        "output": min(robust["y_e"], ad_radii["adaptive_output"]) if robust else INF,
        "prediction": pred["r_p"] if pred else INF,
        "sliding": ctrl["r_s"] if ctrl else INF,
        "tracking": ctrl["r_track"] if ctrl else INF,
        "adaptive_output": ad_radii["adaptive_output"],
        "adaptive_weights": ad_radii["adaptive_weights"],
    }
    if ctrl and pred:
        checks += saturation_checks(design, asm, ctrl, pred)
    else:
        checks.append(make_check("clip_inactive", INF, 0.0, ">", "no ultimate set (earlier condition failed)",
                                 "(T18b)", extra_ok=False))
        checks.append(make_check("saturation_inactive", INF, design.plant.u_max, "<",
                                 "no ultimate set (earlier condition failed)", "(T18a)", extra_ok=False))
    checks += containment_checks(design, radii, box)
    checks += discrete_checks(design, asm, filt)
    checks.append(observer_counterexample(design, robust, starts=starts))
    if ctrl and pred:
        checks.append(controller_counterexample(design, asm, ctrl, pred, starts=starts))
    else:
        checks.append(make_check("counterexample_controller", INF, 0.0, "<=", "no controller radius to test",
                                 "(T20)", extra_ok=False))
    # every radius finite is part of the verdict through the checks above
    from ncskit.design.closed_loop import controller_layout

    sl = controller_layout(design).slice("xi_hat")
    passed = all(c.passed for c in checks)
    constants = {
        "assumptions": {k: v for k, v in asm.to_dict().items() if k != "W_star"},
        "delta_bar": asm.delta_bar,
        "filter": filt,
        "robust": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in (robust or {}).items()},
        "prediction": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in (pred or {}).items()},
        "controller": ctrl or {},
        "tracking_gain": tracking_gain(ctl.lam, ctl.k).tolist(),
        "adaptive": ad_radii,
    }
    return Certificate(
        design_hash=design.hash, passed=passed, checks=checks, radii=radii,
        alpha=robust["alpha"] if robust else 0.0, beta=robust["beta"] if robust else INF,
        P=robust["P"] if robust else np.full((n, n), np.nan), xi_hat_slice=(sl.start, sl.stop),
        constants=constants, wall_time=time.perf_counter() - t0)
