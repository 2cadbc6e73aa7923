"""Theorem 1 (a), robust observer: the bounded-real gain condition (T7) and the radius LMI (T8).

Error equation with the centred Jacobian K (T6)::

    e' = A_K e + b [ (h(xi,v) - h(xi_hat,v) - K^T e) + delta ],   A_K = A_o + b K^T,
    |h(xi,v) - h(xi_hat,v) - K^T e| <= L_h ||e||,   |delta| <= delta_bar   (T4)
"""
from __future__ import annotations

import functools
import math
import threading
from dataclasses import dataclass

import casadi as ca
import cvxpy as cp
import numpy as np
import scipy.linalg

from ncskit.design.startup import estimate_at_start

from .checks import make_check
from .definite import certainly_positive_definite, proven_positive_definite
from .prediction import box_vertices
from .sdp import max_eig, min_eig, solve

__all__ = ["ObserverBound", "theorem1a_observer", "hinf_norm_sdp", "hinf_norm_sweep", "gain_condition",
           "robust_observer"]


@dataclass(frozen=True)
class ObserverBound:
    """Theorem 1 (a): V_e = e^T P e with V_e' <= -alpha V_e + beta, and the radii it gives (T8, T9, T9b).

    Parameters
    ----------
    a, mu, tau : float
        The decay rate a and the multipliers of the (T8) LMI.
    P : ndarray
        The matrix of V_e.
    level : float
        limsup V_e <= level = beta / alpha.
    r_e : float
        Ultimate bound of ||e||, e = x(t-T) - xi_hat(t).
    r_e_all : float
        Bound of ||e|| for all t >= t0 (T9b).
    box_all : ndarray
        All-time componentwise bounds |e_i| (T9b).
    P_all : ndarray or None
        The matrix of the all-time SDP (None when it was not solved).
    y_e, y_e_all : float
        Ultimate and all-time bounds of |c^T e|.
    alpha, beta : float
        2 a and mu delta_bar^2 (T9).
    V0 : float
        Bound of V_e(t0) on the initial error set.

    Examples
    --------
    >>> import numpy as np
    >>> bound = robust_observer(np.array([[-2.0]]), np.array([1.0]), 1.0, 0.1, np.zeros(1), 0.0)
    >>> isinstance(bound, ObserverBound), bool(np.isclose(bound.level, bound.beta / bound.alpha))
    (True, True)
    """

    a: float
    mu: float
    tau: float
    P: np.ndarray
    level: float
    r_e: float
    r_e_all: float
    box_all: np.ndarray
    P_all: np.ndarray | None
    y_e: float
    y_e_all: float
    alpha: float
    beta: float
    V0: float

    @property
    def box(self) -> np.ndarray:
        """Ultimate componentwise bounds |e_i| <= sqrt(level (P^-1)_ii) (T17).

        Returns
        -------
        ndarray
        """
        return np.sqrt(self.level) * np.sqrt(np.diag(np.linalg.inv(self.P)))


def _brl_negated(A, bb, d, Pz, g2):
    """Minus the bounded-real matrix of (T7a) in the coordinates x = D z, D = diag(d), as a CasADi expression:
    positive definite exactly when [[A^T P + P A + I, P b], [b^T P, -g2]] < 0 for P = D^-1 Pz D^-1 (the two
    differ by the congruence diag(D, 1))."""
    n = A.size1()
    D = ca.diag(d)
    Di = ca.diag(1 / d)
    Az = ca.mtimes([Di, A, D])
    bz = ca.mtimes(Di, bb)
    Pb = ca.mtimes(Pz, bz)
    top = ca.mtimes(Az.T, Pz) + ca.mtimes(Pz, Az) + ca.mtimes(D, D)
    return -ca.blockcat([[top, Pb], [Pb.T, -g2 * ca.SX.eye(1)]])


def _proven_brl(A, b, d, Pz, g2):
    """The smallest of g2 raised by relative steps of 1e-6 (up to 60) at which (T7a) is proven for Pz in the
    coordinates x = D z (``_brl_negated``), or None."""
    n = A.shape[0]
    if not proven_positive_definite(Pz):
        return None
    for _ in range(60):
        if certainly_positive_definite(_brl_negated, [A, b.reshape(n, 1), d, Pz, g2]):
            return g2
        g2 = g2 * (1 + 1e-6) + 1e-300
    return None


def _brl_solver(A, b):
    """The SDP of (T7a) as the solver gives it: (g2, P) or None (not yet proven)."""
    n = A.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    g2 = cp.Variable()
    bb = b.reshape(n, 1)
    M = cp.bmat([[A.T @ P + P @ A + np.eye(n), P @ bb], [bb.T @ P, -cp.reshape(g2, (1, 1), order="F")]])
    solve(cp.Problem(cp.Minimize(g2), [M << 0, P >> 1e-9 * np.eye(n)]))
    if P.value is None or g2.value is None:
        return None
    return float(g2.value), 0.5 * (P.value + P.value.T)


def _brl_riccati(A, b, gamma, eta):
    """A (T7a) certificate at level gamma from the Riccati equation A^T P + P A + (1 + eta) I + P b b^T P /
    gamma^2 = 0 (its stabilizing solution exists when gamma > sqrt(1 + eta) ||(sI - A)^-1 b||_inf); by the Schur
    complement, [[A^T P + P A + I, P b], [b^T P, -gamma^2]] then has the margin -eta I. Returns P or None."""
    n = A.shape[0]
    try:
        with np.errstate(all="ignore"):
            P = scipy.linalg.solve_continuous_are(A, b.reshape(n, 1), (1 + eta) * np.eye(n),
                                                  -gamma**2 * np.eye(1))
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(P)):
        return None
    return 0.5 * (P + P.T)


def hinf_norm_sdp(A: np.ndarray, b: np.ndarray, sweep: float | None = None):
    """Bounded-real lemma (T7a): a proven g with [[A^T P + P A + I, P b], [b^T P, -g^2]] < 0 for some P > 0.

    Two sources of P are tried, and each answer is proven in interval arithmetic (P and minus the matrix
    positive definite, ``definite.certainly_positive_definite``); the smallest proven g is returned:

    - the SDP min g2 (cvxpy), g2 raised by relative steps where rounding leaves it unproven;
    - the Riccati equation of ``_brl_riccati`` at g = (1 + s) times the frequency sweep, s = 1e-4 ... 0.1,
      proven in the coordinates in which that P has a unit diagonal. A fast observer makes P ill-conditioned
      (condition 1e8 on a third-order plant), where the SDP solver's answer is 9 % loose and the Riccati one is
      not.

    Parameters
    ----------
    A : (n, n) ndarray
    b : (n,) ndarray
    sweep : float, optional
        ``hinf_norm_sweep(A, b)`` when the caller has it (computed here otherwise).

    Returns
    -------
    (bound, P)
        A proven ``bound >= ||(sI - A)^-1 b||_inf`` and its P; ``(inf, None)`` when A is not Hurwitz or no
        answer is proven.

    Examples
    --------
    >>> import numpy as np
    >>> bound, P = hinf_norm_sdp(np.array([[-2.0]]), np.array([1.0]))
    >>> bool(0.5 <= bound <= 0.5 * 1.001)
    True
    """
    n = A.shape[0]
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return math.inf, None
    best, best_P = math.inf, None
    found = _brl_solver(A, b)
    if found is not None:
        g2 = _proven_brl(A, b, np.ones(n), found[1], found[0])
        if g2 is not None:
            best, best_P = math.nextafter(math.sqrt(g2), math.inf), found[1]
    sweep = hinf_norm_sweep(A, b) if sweep is None else sweep
    for s in (1e-4, 1e-3, 1e-2, 1e-1):
        gamma = sweep * (1 + s)
        if gamma >= best:
            break
        P = _brl_riccati(A, b, gamma, s)
        if P is None or np.any(np.diag(P) <= 0):
            continue
        d = 1.0 / np.sqrt(np.diag(P))
        if _proven_brl(A, b, d, P * np.outer(d, d), gamma**2) is not None:
            best, best_P = math.nextafter(gamma, math.inf), P
            break
    return best, best_P


def hinf_norm_sweep(A: np.ndarray, b: np.ndarray, points: int = 4000) -> float:
    """Independent numpy value of sup_w ||(jwI - A)^-1 b||_2 on a log grid (a lower estimate).

    Parameters
    ----------
    A : (n, n) ndarray
    b : (n,) ndarray
    points : int
        Frequencies of the log grid (plus w = 0).

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> hinf_norm_sweep(np.array([[-2.0]]), np.array([1.0]))
    0.5
    """
    n = A.shape[0]
    eig = np.abs(np.linalg.eigvals(A))
    w = np.concatenate([[0.0], np.logspace(np.log10(max(eig.min(), 1e-3)) - 3, np.log10(eig.max()) + 3, points)])
    # one batched solve of (jw I - A) x = b for every frequency
    G = np.linalg.solve(1j * w[:, None, None] * np.eye(n) - A, np.broadcast_to(b.astype(complex), (w.size, n))[..., None])
    return float(np.max(np.linalg.norm(G[..., 0], axis=1)))


def gain_condition(A_o, b, K, L_h):
    """Check ``gain_condition`` (T7): L_h < L_tol = 1 / ||(sI - A_K)^-1 b||_inf, A_K = A_o + b K^T Hurwitz.

    Parameters
    ----------
    A_o : (n, n) ndarray
        The observer matrix.
    b : (n,) ndarray
        Input vector.
    K : (n,) ndarray
        Centre of the Jacobian box (T6).
    L_h : float
        Centred Lipschitz constant (T6).

    Returns
    -------
    (Check, ndarray)
        The check ``gain_condition`` and A_K.

    Examples
    --------
    >>> import numpy as np
    >>> check, A_K = gain_condition(np.array([[-2.0]]), np.array([1.0]), np.array([0.0]), 1.0)
    >>> check.passed, round(check.threshold, 6)  # 1 / ||1/(s+2)||_inf = 2
    (True, 2.0)
    """
    A_K = A_o + np.outer(b, K)
    hurwitz = bool(np.max(np.linalg.eigvals(A_K).real) < 0)
    g_sweep = hinf_norm_sweep(A_K, b) if hurwitz else math.inf
    g_sdp, _ = hinf_norm_sdp(A_K, b, g_sweep) if hurwitz else (math.inf, None)
    consistent = hurwitz and g_sweep <= g_sdp * (1 + 1e-6) and g_sdp <= g_sweep * 1.01
    L_tol = 1.0 / g_sdp if g_sdp > 0 else math.inf
    poles = np.linalg.eigvals(A_o)
    return make_check(
        "gain_condition", L_h, L_tol, "<",
        f"centred Lipschitz constant L_h = {L_h:.4g} vs tolerated 1/||(sI-A_K)^-1 b||_inf = {L_tol:.4g} "
        f"(SDP {g_sdp:.5g}, frequency sweep {g_sweep:.5g}); observer poles {np.round(np.sort(poles.real), 3).tolist()}",
        "(T7)", extra_ok=consistent,
        data={"hinf_sdp": g_sdp, "hinf_sweep": g_sweep, "A_K_hurwitz": hurwitz}), A_K


def _t8_matrix(A_K, bb, L_h, a, P, tau, mu):
    """The 3x3-block matrix of (T8) in the cvxpy variables P, tau, mu (must be <= 0)."""
    n = A_K.shape[0]
    z = np.zeros((1, 1))
    return cp.bmat([
        [A_K.T @ P + P @ A_K + 2 * a * P + tau * L_h**2 * np.eye(n), P @ bb, P @ bb],
        [bb.T @ P, -cp.reshape(tau, (1, 1), order="F"), z],
        [bb.T @ P, z, -cp.reshape(mu, (1, 1), order="F")],
    ])


@functools.lru_cache(maxsize=4)
def _t8_program(n: int):
    """The (T8) problem for dimension n with A_K, b, L_h^2 and a as cvxpy Parameters: compiled once per n, so
    the golden-section search over a (and every later design of the same order) only re-solves it."""
    A_K = cp.Parameter((n, n))
    bb = cp.Parameter((n, 1))
    L2 = cp.Parameter(nonneg=True)
    a = cp.Parameter(nonneg=True)
    P = cp.Variable((n, n), symmetric=True)
    tau = cp.Variable(nonneg=True)
    mu = cp.Variable(nonneg=True)
    z = np.zeros((1, 1))
    M = cp.bmat([
        [A_K.T @ P + P @ A_K + 2 * a * P + tau * L2 * np.eye(n), P @ bb, P @ bb],
        [bb.T @ P, -cp.reshape(tau, (1, 1), order="F"), z],
        [bb.T @ P, z, -cp.reshape(mu, (1, 1), order="F")],
    ])
    problem = cp.Problem(cp.Minimize(mu + 1e-9 * cp.trace(P)), [M << 0, P >> np.eye(n)])
    return problem, (A_K, bb, L2, a), (P, tau, mu), threading.Lock()


def _t8_lmi(A_K, b, L_h, a, fallback: bool = True):
    """(T8) for fixed a: min mu s.t. the 3x3-block LMI <= 0, P >= I. Returns the solver's (mu, P, tau), not yet
    proven (``robust_observer`` proves the answer it keeps with ``_recheck_t8``), or (inf, None, None).
    ``fallback``: whether SCS is tried where Clarabel returns no optimum (``sdp.solve``)."""
    n = A_K.shape[0]
    bb = b.reshape(n, 1)
    problem, params, (P, tau, mu), lock = _t8_program(n)
    with lock:  # one solve at a time per program (threads of one process share it)
        for param, value in zip(params, (A_K, bb, L_h**2, a)):
            param.value = value
        for var in (P, tau, mu):  # no answer of an earlier solve may be read as this one's
            var.value = None
        solve(problem, fallback)
        if P.value is None or mu.value is None:
            return math.inf, None, None
        return float(mu.value), 0.5 * (P.value + P.value.T), float(tau.value)


def _t8_negated(A_K, bb, L_h, a, P, tau, mu):
    """Minus the (T8) matrix as a CasADi expression: positive definite exactly when (T8) holds strictly."""
    n = A_K.size1()
    z = ca.SX.zeros(1, 1)
    top = ca.mtimes(A_K.T, P) + ca.mtimes(P, A_K) + 2 * a * P + tau * L_h ** 2 * ca.SX.eye(n)
    Pb = ca.mtimes(P, bb)
    return -ca.blockcat([[top, Pb, Pb], [Pb.T, -tau, z], [Pb.T, z, -mu]])


def _recheck_t8(A_K, bb, L_h, a, Pv, tv, mv):
    """Prove (T8) for the solver's P in interval arithmetic (``definite.certainly_positive_definite`` of minus
    the matrix, and of P); where rounding leaves it unproven, raise mu and tau (the conservative direction: a
    larger radius) up to 80 times.

    Returns (tau, mu) that pass, or None.
    """
    if not proven_positive_definite(Pv):
        return None
    for _ in range(80):
        if max_eig(_t8_value(A_K, bb, L_h, a, Pv, tv, mv)) < 0 and \
                certainly_positive_definite(_t8_negated, [A_K, bb, L_h, a, Pv, tv, mv]):
            return tv, mv
        mv = mv * (1 + 1e-4) + 1e-12
        tv = tv * (1 + 1e-6) + 1e-12
    return None


def _t8_value(A_K, bb, L_h, a, Pv, tv, mv):
    """The (T8) matrix in floating point (a cheap first test before the proof)."""
    n = A_K.shape[0]
    z = np.zeros((1, 1))
    return np.block([
        [A_K.T @ Pv + Pv @ A_K + 2 * a * Pv + tv * L_h**2 * np.eye(n), Pv @ bb, Pv @ bb],
        [bb.T @ Pv, -np.array([[tv]]), z],
        [bb.T @ Pv, z, -np.array([[mv]])],
    ])


def _all_time_lmi(A_K, b, L_h, a, delta_bar, e0_vec, r0):
    """All-time bound (T9b): min t s.t. (T8) at this a, P >= I, mu delta_bar^2/(2a) <= t and V_e <= t at the
    vertices of the initial error box e0 +- r0. Then ||e(t)|| <= sqrt(t) for all t >= t0."""
    n = A_K.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    tau = cp.Variable(nonneg=True)
    mu = cp.Variable(nonneg=True)
    t = cp.Variable()
    bb = b.reshape(n, 1)
    M = _t8_matrix(A_K, bb, L_h, a, P, tau, mu)
    verts = box_vertices(e0_vec - r0, e0_vec + r0)
    cons = [M << 0, P >> np.eye(n), mu * delta_bar**2 / (2 * a) <= t]
    cons += [cp.quad_form(v, P) <= t for v in verts]
    solve(cp.Problem(cp.Minimize(t), cons))
    if P.value is None:
        return math.inf, None
    Pv = 0.5 * (P.value + P.value.T)
    found = _recheck_t8(A_K, bb, L_h, a, Pv, float(tau.value), float(mu.value))
    if found is None:
        return math.inf, None
    _, mv = found
    t_ok = max(mv * delta_bar**2 / (2 * a), max(float(v @ Pv @ v) for v in verts))
    return t_ok, Pv


def robust_observer(A_K, b, L_h, delta_bar, e0_vec, r0: float) -> ObserverBound | None:
    """Theorem 1 (a): choose a and P (T8) for the smallest ultimate radius r_e = delta_bar sqrt(mu/(2 a lambda_min P)).

    The initial error set is e(0) in e0_vec + B(r0) (xi(0) = x0 +- r0, xi_hat(0) = xhat0), so
    V_e(0) <= (||P^{1/2} e0_vec|| + sqrt(lambda_max P) r0)^2.

    Parameters
    ----------
    A_K : (n, n) ndarray
        A_o + b K^T (T6').
    b : (n,) ndarray
        Input vector.
    L_h : float
        Centred Lipschitz constant (T6).
    delta_bar : float
        Total model-error bound (T4).
    e0_vec : (n,) ndarray
        x0 - xhat0, the centre of the initial error set.
    r0 : float
        Radius of the initial set of x0 (``scenario.initial_radius``).

    Returns
    -------
    ObserverBound or None
        None when A_K is not Hurwitz or (T8) is infeasible on the whole grid of a.

    Examples
    --------
    >>> import numpy as np
    >>> bound = robust_observer(np.array([[-2.0]]), np.array([1.0]), 1.0, 0.1, np.zeros(1), 0.0)
    >>> bool(0.1 <= bound.r_e < 0.101)  # e' = -2e + w + delta, |w| <= |e|, |delta| <= 0.1: limsup |e| <= 0.1
    True
    >>> robust_observer(np.array([[1.0]]), np.array([1.0]), 1.0, 0.1, np.zeros(1), 0.0) is None
    True
    """
    # golden-section search on log a over (0, a_hi); a_hi below the decay rate of A_K
    a_hi = 0.999 * float(-np.max(np.linalg.eigvals(A_K).real))
    if not np.isfinite(a_hi) or a_hi <= 0:
        return None
    grid = a_hi * np.array([0.02, 0.05, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8])
    bb = b.reshape(-1, 1)

    def radius(mu, P, a):
        lmin = min_eig(P)
        return delta_bar * math.sqrt(mu / (2 * a * lmin)) if lmin > 0 and mu >= 0 else math.inf

    def proven_best(solved):
        """The solved points in order of their (unproven) radius; the first one proven, with its proven mu."""
        for _, a, mu, P, tau in sorted(solved, key=lambda t: t[0]):
            found = _recheck_t8(A_K, bb, L_h, a, P, tau, mu)
            if found is not None:
                tau, mu = found
                return radius(mu, P, a), a, mu, P, tau
        return None

    best = None
    # Clarabel alone first; SCS (slow, and rarely proven near the decay rate) only if no point was proven
    for fallback in (False, True):
        solved = []
        for a in grid:
            mu, P, tau = _t8_lmi(A_K, b, L_h, a, fallback)
            if P is not None:
                solved.append((radius(mu, P, a), a, mu, P, tau))
        best = proven_best(solved)
        if best is not None:
            break
    if best is None:
        return None
    r, a, mu, P, tau = best
    # one refinement between neighbours
    near = []
    for a2 in (a * 0.8, a * 1.2):
        if a2 < a_hi:
            mu2, P2, tau2 = _t8_lmi(A_K, b, L_h, a2, fallback)
            if P2 is not None and radius(mu2, P2, a2) < r:
                near.append((radius(mu2, P2, a2), a2, mu2, P2, tau2))
    refined = proven_best(near)
    if refined is not None and refined[0] < r:
        r, a, mu, P, tau = refined
    level = mu * delta_bar**2 / (2 * a)  # limsup V_e
    t_all, P_all = _all_time_lmi(A_K, b, L_h, a, delta_bar, e0_vec, r0)
    lmin, lmax = min_eig(P), max_eig(P)
    V0 = (math.sqrt(float(e0_vec @ P @ e0_vec)) + math.sqrt(lmax) * r0) ** 2
    c = np.zeros(A_K.shape[0])
    c[0] = 1.0
    cPc = float(c @ np.linalg.solve(P, c))
    r_all = math.sqrt(max(level, V0) / lmin)
    box_all = math.sqrt(max(level, V0)) * np.sqrt(np.diag(np.linalg.inv(P)))
    if P_all is not None and math.sqrt(t_all) < r_all:
        r_all = math.sqrt(t_all / min_eig(P_all))
        box_all = math.sqrt(t_all) * np.sqrt(np.diag(np.linalg.inv(P_all)))
    return ObserverBound(a=a, mu=mu, tau=tau, P=P, level=level, r_e=math.sqrt(level / lmin),
                         r_e_all=r_all, box_all=box_all, P_all=P_all, y_e=math.sqrt(level * cPc),
                         y_e_all=math.sqrt(max(level, V0) * cPc), alpha=2 * a, beta=mu * delta_bar**2, V0=V0)


def theorem1a_observer(design, asm) -> tuple:
    """Theorem 1 (a), robust observer: the gain condition (T7), then the radius LMI (T8) and its bounds (T9).

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
        K, L_h (T6) and delta_bar (T4).

    Returns
    -------
    (list of Check, ObserverBound or None)
        The checks ``gain_condition`` and ``robust_observer_lmi``; the bound, None when either fails.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions
    >>> d = pendulum_design()
    >>> checks, bound = theorem1a_observer(d, compute_assumptions(d))
    >>> [(c.name, c.passed) for c in checks], bool(bound.r_e < 0.05)
    ([('gain_condition', True), ('robust_observer_lmi', True)], True)
    """
    g = design.gains
    c_gain, A_K = gain_condition(g.A_o, g.b, asm.K, asm.L_h)
    e0 = np.asarray(design.x0 - estimate_at_start(design, design.x0), float)  # e(t0): e_1 = 0 with a hold start
    bound = robust_observer(A_K, g.b, asm.L_h, asm.delta_bar, e0, design.scenario.initial_radius) \
        if c_gain.passed else None
    c_lmi = make_check(
        "robust_observer_lmi", bound.alpha if bound else math.inf, 0.0, ">",
        (f"(T8) feasible: a = {bound.a:.4g}, mu = {bound.mu:.4g}, delta_bar = {asm.delta_bar:.4g}, "
         f"r_e = {bound.r_e:.4g}") if bound else "(T8) not attempted or infeasible (gain condition fails)",
        "(T8)", extra_ok=bound is not None)
    return [c_gain, c_lmi], bound
