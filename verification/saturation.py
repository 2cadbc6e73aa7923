"""(T18): on the ultimate set of Theorem 2 the clipping of g_hat and the input saturation are inactive.

The ultimate set: x_p = x_d(phase) + eps - e_p with ||eps|| <= r_track, |Lambda^T eps| <= r_s, ||e_p||_P <= r_pP,
W in the projection set.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .assumptions import set_radius
from .checks import Check, make_check
from .filters import l1_gain
from .optimize import maximize
from .symbolic import control_law, projection_set_constraints, reference_at_phase
from .tracking import closed_loop_matrix, jacobian_box_vertices_H, sliding_gain_vector

__all__ = ["SaturationBound", "clip_interval", "clip_inactive", "saturation_bound", "saturation_ipopt_max",
           "saturation_inactive", "saturation_checks", "tube_sup"]


@dataclass(frozen=True)
class SaturationBound:
    """The bound from norms of |u_raw| on the ultimate set (T18a): (tube + linear + model_error) / g_hat_min.

    Parameters
    ----------
    tube : float
        sup over the reference tube of |f(x_d) - y_d^(n)|.
    linear : float
        max over theta of L1((c_G + theta)^T (sI - A_cl)^-1 b) B + ||c_G + theta||_{P^-1} r_pP.
    model_error : float
        eps_f + (rho* + rho_set) sup ||Phi||.
    g_hat_min : float
        Lower bound of the clipped sign(g) g_hat.
    bound : float
        The bound of |u_raw|.

    Examples
    --------
    >>> b = SaturationBound(tube=1.76, linear=12.6, model_error=0.23, g_hat_min=1.13, bound=(1.76 + 12.6 + 0.23) / 1.13)
    >>> round(b.bound, 2)
    12.91
    """

    tube: float
    linear: float
    model_error: float
    g_hat_min: float
    bound: float


def _part_weight_error(design, asm) -> float:
    """sup |(W* - W)_part^T Phi| over Omega x set for one part (f or g) of W: (rho* + rho_set) sup ||Phi||."""
    return (asm.rho_star + set_radius(design, design.basis.size)) * asm.phi_sup


def clip_interval(design, asm) -> tuple:
    """The range [lo, hi] of sign(g) g_hat on Omega x set, before clipping (T18b).

    ``f_only``: g_hat = g_c. ``f_and_g``: g_hat = g - r_g - (W_g* - W_g)^T Phi, |r_g| <= eps_g,
    ||W_g* - W_g|| <= rho* + rho_set.

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions

    Returns
    -------
    (lo, hi) : tuple of float

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> lo, hi = clip_interval(d, asm)
    >>> bool(d.controller.g_lo < lo < hi)
    True
    """
    sgn = design.plant.g_sign
    ad = design.adaptation
    if ad.learn == "f_only":
        return sgn * ad.g_c, sgn * ad.g_c
    spread = asm.eps_g + _part_weight_error(design, asm)
    lo = (asm.g_min if sgn > 0 else -asm.g_max) - spread
    hi = (asm.g_max if sgn > 0 else -asm.g_min) + spread
    return lo, hi


def clip_inactive(design, asm) -> Check:
    """Check ``clip_inactive`` (T18b): g_lo < sign(g) g_hat < min g_d on Omega x set.

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions

    Returns
    -------
    Check

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> clip_inactive(d, asm).passed
    True
    """
    plant = design.plant
    ctl = design.controller
    X = plant.omega.grid(41)
    gd_min = float(np.min(np.array(plant.g_d_function()(X.T)).ravel()))
    lo, hi = clip_interval(design, asm)
    margin = min(lo - ctl.g_lo, gd_min - hi)
    return make_check(
        "clip_inactive", margin, 0.0, ">",
        f"sign(g) g_hat in [{lo:.4g}, {hi:.4g}] inside the clip interval [{ctl.g_lo:.4g}, {gd_min:.4g}] "
        f"on Omega x set", "(T18b)")


def tube_sup(design, phases: int = 3601) -> float:
    """sup over the reference tube of |f(x_d) - y_d^(n)|: dense phase grid + derivative margin (sampled).

    Parameters
    ----------
    design : ncskit.design.Design
    phases : int
        Points of the phase grid over one period.

    Returns
    -------
    float

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> round(tube_sup(pendulum_design()), 3)  # the pendulum's |f(x_d) - y_d''| along y_d = (pi/30) sin t
    1.755
    """
    n = design.n
    ph = ca.SX.sym("ph")
    r = reference_at_phase(design, ph)
    expr = design.plant.f(ca.vertcat(*r[:n])) - r[n]
    F = ca.Function("tube", [ph], [expr, ca.jacobian(expr, ph)]).map(phases)
    grid = np.linspace(0, 2 * math.pi, phases)
    v, dv = (np.abs(np.array(x)).ravel() for x in F(grid.reshape(1, -1)))
    return float(v.max() + 2.0 * dv.max() * math.pi / (phases - 1))


def saturation_bound(design, asm, tracking, prediction) -> SaturationBound:
    """The bound from norms of |u_raw| on the ultimate set (T18a).

    g_hat u_raw = -f_hat(x_p) + y_d^(n) - c_G^T e_c with e_c = eps - e_p, and -f(x_p) = -f(x_d) - theta^T e_c
    (mean value, theta in the Jacobian box of f), so::

        |g_hat u_raw| <= sup_tube |f(x_d) - y_d^(n)| + max_theta [ L1((c_G+theta)^T (sI-A_cl)^-1 b) B
                         + ||c_G + theta||_{P^-1} r_pP ] + model error

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
    tracking : TrackingBound
    prediction : PredictionBound

    Returns
    -------
    SaturationBound

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, lemma2_prediction, theorem1a_observer, theorem2_tracking
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> prediction = lemma2_prediction(d, asm, theorem1a_observer(d, asm)[1])[1]
    >>> tracking = theorem2_tracking(d, asm, prediction)
    >>> bound = saturation_bound(d, asm, tracking, prediction)
    >>> bool(bound.bound < d.plant_settings.u_max)
    True
    """
    n = design.n
    ctl = design.controller
    c_G = sliding_gain_vector(design)
    A_cl = closed_loop_matrix(ctl.lam, ctl.k)
    bvec = np.zeros(n)
    bvec[-1] = 1.0
    Pinv = np.linalg.inv(prediction.P)
    lin = 0.0
    # the Jacobian box of f alone (the v = 0 part) is inside the box of H: the vertices of H's box serve
    for th in jacobian_box_vertices_H(design, asm):
        cc = c_G + th
        l1 = float(l1_gain(A_cl, bvec, cc.reshape(1, n))[0])
        lin = max(lin, l1 * tracking.bracket + math.sqrt(float(cc @ Pinv @ cc)) * prediction.r_pP)
    tube = tube_sup(design)
    model_error = asm.eps_f + _part_weight_error(design, asm)
    g_hat_min = max(ctl.g_lo, clip_interval(design, asm)[0])
    return SaturationBound(tube=tube, linear=lin, model_error=model_error, g_hat_min=g_hat_min,
                           bound=(tube + lin + model_error) / g_hat_min)


def saturation_ipopt_max(design, tracking, prediction, starts: int = 6, seed: int = 0) -> float:
    """IPOPT maximum of |u_raw| over the ultimate set, from ``starts`` random starts (T18a).

    Parameters
    ----------
    design : ncskit.design.Design
    tracking : TrackingBound
    prediction : PredictionBound
    starts : int
        IPOPT starts.
    seed : int
        Seed of the random starts.

    Returns
    -------
    float
        inf when the ultimate set is unbounded (r_track not finite or >= 1e3).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, lemma2_prediction, theorem1a_observer, theorem2_tracking
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> prediction = lemma2_prediction(d, asm, theorem1a_observer(d, asm)[1])[1]
    >>> tracking = theorem2_tracking(d, asm, prediction)
    >>> bool(saturation_ipopt_max(d, tracking, prediction, starts=2) <= saturation_bound(d, asm, tracking, prediction).bound)
    True
    """
    n, p = design.n, design.regressor_size
    rho = design.adaptation.rho
    W0 = design.prior
    r_track = tracking.r_track
    phi = ca.SX.sym("phi")
    eps = ca.SX.sym("eps", n)
    ep = ca.SX.sym("ep", n)
    W = ca.SX.sym("W", p)
    z = ca.vertcat(phi, eps, ep, W)
    r = reference_at_phase(design, phi)
    x_p = ca.vertcat(*r[:n]) + eps - ep
    u, u_raw, *_ = control_law(design, x_p, r, W)
    cons = [ca.sumsqr(eps) - r_track ** 2, ca.dot(ca.DM(design.controller.Lambda), eps) ** 2 - tracking.r_s ** 2,
            ca.mtimes([ep.T, ca.DM(prediction.P), ep]) - prediction.r_pP ** 2]
    cons += projection_set_constraints(design, W)
    lo = np.concatenate([[0.0], -np.full(n, r_track), -np.full(n, 1e3), W0 - rho])
    hi = np.concatenate([[2 * math.pi], np.full(n, r_track), np.full(n, 1e3), W0 + rho])
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.isfinite(r_track) and r_track < 1e3):
        return math.inf
    rng = np.random.default_rng(seed)
    S = lo + rng.uniform(0, 1, (starts, z.shape[0])) * (hi - lo)
    S[:, 1 + n:1 + 2 * n] = 0.0
    S[:, 1 + 2 * n:] = W0
    best, _ = maximize(z, u_raw**2, lo, hi, S, ca.vertcat(*cons), np.zeros(len(cons)))
    return math.sqrt(max(best, 0.0))


def saturation_inactive(design, asm, tracking, prediction, starts: int = 6, seed: int = 0) -> Check:
    """Check ``saturation_inactive`` (T18a): the bound from norms below u_max, and the IPOPT maximum too.

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
    tracking : TrackingBound
    prediction : PredictionBound
    starts : int
        IPOPT starts.
    seed : int
        Seed of the random starts.

    Returns
    -------
    Check

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, lemma2_prediction, theorem1a_observer, theorem2_tracking
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> prediction = lemma2_prediction(d, asm, theorem1a_observer(d, asm)[1])[1]
    >>> tracking = theorem2_tracking(d, asm, prediction)
    >>> saturation_inactive(d, asm, tracking, prediction, starts=2).passed
    True
    """
    u_max = design.plant.u_max
    bound = saturation_bound(design, asm, tracking, prediction).bound
    u_opt = saturation_ipopt_max(design, tracking, prediction, starts, seed)
    return make_check(
        "saturation_inactive", bound, u_max, "<",
        f"|u_raw| on the ultimate set: norm bound {bound:.4g}, IPOPT maximum {u_opt:.4g}, vs u_max = {u_max:g}",
        "(T18a)", extra_ok=u_opt < u_max, data={"ipopt_max": u_opt})


def saturation_checks(design, asm, tracking, prediction, starts: int = 6, seed: int = 0) -> list:
    """``clip_inactive`` and ``saturation_inactive`` on the ultimate set (T18); both fail without one.

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
    tracking : TrackingBound or None
        Theorem 2 (None when an earlier condition failed).
    prediction : PredictionBound or None
        Lemma 2 (None when an earlier condition failed).
    starts : int
        IPOPT starts of the |u_raw| search.
    seed : int
        Seed of its random starts.

    Returns
    -------
    list of Check

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, lemma2_prediction, theorem1a_observer, theorem2_tracking
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> prediction = lemma2_prediction(d, asm, theorem1a_observer(d, asm)[1])[1]
    >>> tracking = theorem2_tracking(d, asm, prediction)
    >>> [(c.name, c.passed) for c in saturation_checks(d, asm, tracking, prediction, starts=2)]
    [('clip_inactive', True), ('saturation_inactive', True)]
    """
    if tracking is None or prediction is None:
        return [make_check("clip_inactive", math.inf, 0.0, ">", "no ultimate set (earlier condition failed)",
                           "(T18b)", extra_ok=False),
                make_check("saturation_inactive", math.inf, design.plant.u_max, "<",
                           "no ultimate set (earlier condition failed)", "(T18a)", extra_ok=False)]
    return [clip_inactive(design, asm), saturation_inactive(design, asm, tracking, prediction, starts, seed)]
