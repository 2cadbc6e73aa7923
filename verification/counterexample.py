"""IPOPT counterexample search (T20): maximise V' + alpha V - beta of each Lyapunov inequality over its region.

A positive maximum is a point where the claimed inequality fails; the check then fails and reports it.
The searches evaluate the true f and g and the code's own model and control law, so they test the
assumption constants (eps_bar, L_h, delta_W) as well as the algebra.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ncskit.design.model import regressor

from .assumptions import weight_parts
from .checks import Check, make_check
from .optimize import maximize
from .symbolic import control_law, projection_set_constraints, reference_at_phase

__all__ = ["observer_counterexample", "controller_counterexample"]


def _model_h(design, x, v, W):
    """h_hat(x, v; W) = g_c v + W^T psi(x, v), the code's NN model of h."""
    return design.adaptation.g_c * v + ca.dot(W, regressor(design, x, v))


def _observer_starts(design, observer, starts, seed, lo, hi):
    """Starts where a violation would live: xi at the points of largest model error |h - h_hat(W0)| on a
    coarse grid (and random points), v = +-U, d = +-b_d, W = W0, and e = xi - xi_hat on the boundary of the
    claimed ultimate ellipsoid e^T P e = level, scaled by 0.5 .. 2."""
    n = design.n
    plant = design.plant
    rng = np.random.default_rng(seed)
    X = plant.omega.grid(41)
    U = plant.u_max
    f0 = np.array(plant.f_function()(X.T)).ravel() - X @ design.gains.A_s[-1, :]
    g = np.array(plant.g_function()(X.T)).ravel()
    Phi = design.basis.phi_numpy(X)
    W0 = design.prior
    W0f, W0g = weight_parts(design, W0)
    errs = []
    for v in (-U, U):
        hh = design.adaptation.g_c * v + Phi @ W0f
        if design.adaptation.learn == "f_and_g":
            hh = hh + v * (Phi @ W0g)
        errs.append(f0 + g * v - hh)
    E = np.stack(errs, axis=1)                      # (N, 2)
    top = np.argsort(np.max(np.abs(E), axis=1))[-max(1, starts // 2):]
    L = np.linalg.cholesky(np.linalg.inv(observer.P))
    S = []
    for k in range(starts):
        j = top[k % len(top)] if k < starts // 2 + starts % 2 else rng.integers(X.shape[0])
        xi = X[j] if k < starts // 2 + starts % 2 else lo[:n] + rng.uniform(0, 1, n) * (hi[:n] - lo[:n])
        iv = int(np.argmax(np.abs(E[j])))
        v = (-U, U)[iv]
        d = plant.b_d * np.sign(E[j, iv]) if E[j, iv] != 0 else plant.b_d
        u = rng.standard_normal(n)
        u /= np.linalg.norm(u)
        e = math.sqrt(observer.level) * rng.uniform(0.5, 2.0) * (L @ u)
        S.append(np.concatenate([xi, xi - e, [v, d], W0]))
    return np.array(S)


def observer_counterexample(design, observer, starts: int = 10, seed: int = 1) -> Check:
    """Check ``counterexample_observer`` (T20): search for V_e' + alpha V_e - beta > 0 with V_e = e^T P e,
    e = xi - xi_hat (T9), over xi, xi_hat in Omega, |v| <= U, |d| <= b_d, W in the projection set.

    Parameters
    ----------
    design : ncskit.design.Design
    observer : ObserverBound or None
        The claimed P, alpha, beta of Theorem 1 (a); the check fails without one.
    starts : int
        IPOPT starts.
    seed : int
        Seed of the random starts.

    Returns
    -------
    Check
        Passes when the largest value found is <= 0; otherwise it reports the point.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, theorem1a_observer
    >>> d = pendulum_design()
    >>> observer = theorem1a_observer(d, compute_assumptions(d))[1]
    >>> observer_counterexample(d, observer, starts=2).passed
    True
    >>> observer_counterexample(d, None).passed  # no claimed bound, nothing to test
    False
    """
    n, p = design.n, design.regressor_size
    plant = design.plant
    g = design.gains
    W0 = design.prior
    ad = design.adaptation
    if observer is None:
        return make_check("counterexample_observer", math.nan, 0.0, "<=",
                          "no robust-observer certificate to test (T8 infeasible)", "(T20)", extra_ok=False)
    P, alpha, beta = observer.P, observer.alpha, observer.beta
    xi = ca.SX.sym("xi", n)
    xh = ca.SX.sym("xh", n)
    v = ca.SX.sym("v")
    d = ca.SX.sym("d")
    W = ca.SX.sym("W", p)
    z = ca.vertcat(xi, xh, v, d, W)
    As_row = ca.DM(g.A_s[-1, :]).T
    h_true = plant.f(xi) - ca.mtimes(As_row, xi) + plant.g(xi) * v
    e = xi - xh
    Pd = ca.DM(P)
    edot = ca.mtimes(ca.DM(g.A_o), e) + ca.DM(g.b) * (h_true - _model_h(design, xh, v, W) + d)
    obj = 2 * ca.mtimes([e.T, Pd, edot]) + alpha * ca.mtimes([e.T, Pd, e]) - beta
    lo = np.concatenate([plant.omega.lo, plant.omega.lo, [-plant.u_max, -plant.b_d], W0 - ad.rho])
    hi = np.concatenate([plant.omega.hi, plant.omega.hi, [plant.u_max, plant.b_d], W0 + ad.rho])
    S = _observer_starts(design, observer, starts, seed, lo, hi)
    cons = projection_set_constraints(design, W)
    best, zb = maximize(z, obj, lo, hi, S, ca.vertcat(*cons) if cons else None, np.zeros(len(cons)) if cons else None)
    point = {} if zb is None else {"xi": zb[:n].tolist(), "xi_hat": zb[n:2 * n].tolist(), "v": float(zb[2 * n]),
                                   "d": float(zb[2 * n + 1])}
    ok = best <= 0
    return make_check(
        "counterexample_observer", best, 0.0, "<=",
        f"IPOPT max of V_e' + alpha V_e - beta over Omega^2 x U x D x set from {starts} starts = {best:.4g}"
        + ("" if ok else f" > 0: counterexample at {point}"), "(T20)", data={"point": point})


def controller_counterexample(design, tracking, prediction, starts: int = 10, seed: int = 2) -> Check:
    """Check ``counterexample_controller`` (T20): search for V_s' + k V_s - B^2/k > 0, V_s = s_chi^2,
    s_chi = Lambda^T (x(t+T) - x_d) (T15), with x(t+T) in Omega, ||e_p||_P <= r_pP, x_p = x(t+T) - e_p in Omega,
    W in the set, |u_raw| <= u_max (the region where Theorem 2 claims the inequality), and the code's clipped
    control law.

    Parameters
    ----------
    design : ncskit.design.Design
    tracking : TrackingBound or None
        Theorem 2 (its bracket bound B); the check fails without one.
    prediction : PredictionBound or None
        Lemma 2 (the e_p ellipsoid); the check fails without one.
    starts : int
        IPOPT starts.
    seed : int
        Seed of the random starts.

    Returns
    -------
    Check
        Passes when the largest value found is <= 0; otherwise it reports the point.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, lemma2_prediction, theorem1a_observer, theorem2_tracking
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> prediction = lemma2_prediction(d, asm, theorem1a_observer(d, asm)[1])[1]
    >>> controller_counterexample(d, theorem2_tracking(d, asm, prediction), prediction, starts=2).passed
    True
    """
    n, p = design.n, design.regressor_size
    plant = design.plant
    ctl = design.controller
    W0 = design.prior
    ad = design.adaptation
    if tracking is None or prediction is None:
        return make_check("counterexample_controller", math.inf, 0.0, "<=", "no controller radius to test",
                          "(T20)", extra_ok=False)
    if not (np.isfinite(tracking.r_s) and np.isfinite(prediction.r_pP)):
        return make_check("counterexample_controller", math.nan, 0.0, "<=", "no finite controller radius to test",
                          "(T20)", extra_ok=False)
    chi = ca.SX.sym("chi", n)
    ep = ca.SX.sym("ep", n)
    phi = ca.SX.sym("phi")
    d = ca.SX.sym("d")
    W = ca.SX.sym("W", p)
    z = ca.vertcat(chi, ep, phi, d, W)
    r = reference_at_phase(design, phi)
    x_p = chi - ep
    u, u_raw, *_ = control_law(design, x_p, r, W)
    Lam = ctl.Lambda
    s = sum(Lam[i] * (chi[i] - r[i]) for i in range(n))
    sdot = sum(ctl.lam[i] * (chi[i + 1] - r[i + 1]) for i in range(n - 1)) + plant.f(chi) + plant.g(chi) * u + d - r[n]
    B = tracking.bracket
    obj = 2 * s * sdot + ctl.k * s**2 - B**2 / ctl.k
    Pp = ca.DM(prediction.P)
    cons = [ca.mtimes([ep.T, Pp, ep]) - prediction.r_pP ** 2]
    cons += [x_p[i] - plant.omega.hi[i] for i in range(n)] + [plant.omega.lo[i] - x_p[i] for i in range(n)]
    cons += projection_set_constraints(design, W)
    cons += [u_raw**2 - plant.u_max**2]  # the inequality is claimed where the saturation is inactive (T15)
    rp = prediction.r_p
    lo = np.concatenate([plant.omega.lo, -np.full(n, rp), [0.0, -plant.b_d], W0 - ad.rho])
    hi = np.concatenate([plant.omega.hi, np.full(n, rp), [2 * math.pi, plant.b_d], W0 + ad.rho])
    rng = np.random.default_rng(seed)
    S = lo + rng.uniform(0, 1, (starts, z.shape[0])) * (hi - lo)
    S[:, n:2 * n] *= 0.1
    S[:, 2 * n + 2:] = W0
    best, zb = maximize(z, obj, lo, hi, S, ca.vertcat(*cons), np.zeros(len(cons)))
    point = {} if zb is None else {"x_future": zb[:n].tolist(), "e_p": zb[n:2 * n].tolist(), "phase": float(zb[2 * n])}
    ok = best <= 0
    return make_check(
        "counterexample_controller", best, 0.0, "<=",
        f"IPOPT max of V_s' + k V_s - B^2/k (B = {B:.4g}) from {starts} starts = {best:.4g}"
        + ("" if ok else f" > 0: counterexample at {point}"), "(T20)", data={"point": point})
