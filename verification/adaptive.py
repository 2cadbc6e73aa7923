"""Theorem 1 (b), adaptive observer: the quadratic-form SDP (T10) and the learning-rate small gain (T11)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from .assumptions import set_radius
from .checks import make_check
from .sdp import max_eig, min_eig, solve

__all__ = ["AdaptiveBound", "theorem1b_adaptive", "adaptive_lmi"]


@dataclass(frozen=True)
class AdaptiveBound:
    """Theorem 1 (b): the ultimate bounds of the adaptive observer (T10-T12); inf where a condition fails.

    Parameters
    ----------
    adaptive_output : float
        Y = limsup |y~| (the radius "adaptive_output").
    adaptive_weights : float
        limsup ||W* - W_hat|| (the radius "adaptive_weights").
    alpha_b : float
        The decay rate alpha = min(sigma gamma, 1.9 decay(A_o)) of V_b.
    nu_b : float
        The (T10) multiplier nu (inf when infeasible).

    Examples
    --------
    >>> bound = AdaptiveBound(adaptive_output=2.5e-4, adaptive_weights=8e-3, alpha_b=20.0, nu_b=2.6e-3)
    >>> bound.alpha_b
    20.0
    """

    adaptive_output: float
    adaptive_weights: float
    alpha_b: float
    nu_b: float


def adaptive_lmi(A_o, b0, c, alpha):
    """(T10): min nu s.t. [[A_o^T P + P A_o + alpha P, P b0], [b0^T P, -nu]] <= 0, P b0 = c, P > 0.

    Parameters
    ----------
    A_o : (n, n) ndarray
        The observer matrix.
    b0 : (n,) ndarray
        The vector of Lemma 1.
    c : (n,) ndarray
        Output vector.
    alpha : float
        Decay rate (> 0).

    Returns
    -------
    (nu, P)
        After a numpy re-check; ``(inf, None)`` when infeasible.

    Examples
    --------
    >>> import numpy as np
    >>> nu, P = adaptive_lmi(np.array([[1.0, 1.0], [0.0, -1.0]]), np.array([1.0, 1.0]), np.array([1.0, 0.0]), 1.0)
    >>> nu, P
    (inf, None)
    """
    n = A_o.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    nu = cp.Variable(nonneg=True)
    bb = b0.reshape(n, 1)
    M = cp.bmat([[A_o.T @ P + P @ A_o + alpha * P, P @ bb], [bb.T @ P, -cp.reshape(nu, (1, 1), order="F")]])
    solve(cp.Problem(cp.Minimize(nu), [M << 0, P @ b0 == c, P >> 1e-9 * np.eye(n)]))
    if P.value is None:
        return math.inf, None
    Pv = 0.5 * (P.value + P.value.T)
    if np.linalg.norm(Pv @ b0 - c) > 1e-7:
        return math.inf, None
    nv = float(nu.value)
    for _ in range(80):
        Mv = np.block([[A_o.T @ Pv + Pv @ A_o + alpha * Pv, Pv @ bb], [bb.T @ Pv, -np.array([[nv]])]])
        if max_eig(Mv) <= 0 and min_eig(Pv) > 0:
            return nv, Pv
        nv = nv * (1 + 1e-4) + 1e-12
    return math.inf, None


def theorem1b_adaptive(design, asm, observer, filt) -> tuple:
    """Theorem 1 (b) for Gamma = gamma I: the quadratic form (T10), the learning-rate small gain (T11) and the
    adaptive radii.

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
    observer : ObserverBound or None
        Theorem 1 (a); its ultimate r_e bounds Delta (T12). None when it failed (the radii are then inf).
    filt : FilterGains
        N1 (L1 gain of N^-1), Z1 (L1 gain of (sI-A_N)^-1 B_N, per unit), C1 (L1 of C_N (sI-A_N)^-1).

    Returns
    -------
    (list of Check, AdaptiveBound)
        The checks ``adaptive_leakage``, ``adaptive_lmi``, ``learning_rate_swap`` and the bounds.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, theorem1a_observer
    >>> from ncskit.verification.filters import filter_gains
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> checks, adaptive = theorem1b_adaptive(d, asm, theorem1a_observer(d, asm)[1], filter_gains(d))
    >>> [c.name for c in checks], all(c.passed for c in checks), adaptive.alpha_b
    (['adaptive_leakage', 'adaptive_lmi', 'learning_rate_swap'], True, 20.0)
    """
    g = design.gains
    ad = design.adaptation
    gamma, sigma = ad.gamma, ad.sigma
    decay = float(-np.max(np.linalg.eigvals(g.A_o).real))
    alpha = min(sigma * gamma, 1.9 * decay)
    checks = []
    checks.append(make_check(
        "adaptive_leakage", alpha, 0.0, ">",
        f"alpha = min(sigma*gamma, 1.9*decay(A_o)) = {alpha:.4g} > 0 needs sigma > 0 and gamma > 0", "(T10)"))
    nu, P = adaptive_lmi(g.A_o, g.b0, g.c, alpha) if alpha > 0 else (math.inf, None)
    checks.append(make_check(
        "adaptive_lmi", nu, math.inf, "<",
        f"quadratic form (T10) negative semidefinite with P b0 = c: nu = {nu:.4g} (numpy re-checked)"
        if P is not None else "quadratic form (T10) infeasible", "(T10)", extra_ok=P is not None))
    psi_sup = asm.psi_sup
    psi_f = filt.N1 * psi_sup
    zeta = filt.Z1 * psi_sup
    rho_set = set_radius(design, design.regressor_size)
    kappa = filt.C1 * zeta * gamma * psi_f                       # |eta| <= kappa Y + eta0   (T11a)
    eta0 = filt.C1 * zeta * gamma * sigma * rho_set
    r_e = observer.r_e if observer else math.inf
    Delta_f = filt.N1 * (asm.L_h_uncentred * r_e + asm.eps_bar + asm.b_d)    # (T12)
    if P is not None:
        cPc = float(g.c @ np.linalg.solve(P, g.c))
        G = math.sqrt(cPc * nu / alpha)
        loop = G * kappa
    else:
        cPc, G, loop = math.inf, math.inf, math.inf
    checks.append(make_check(
        "learning_rate_swap", loop, 1.0, "<",
        f"small gain of the swap-term loop sqrt(c^T P^-1 c nu/alpha) * C1 Z1 gamma psi_f_sup psi_sup = {loop:.4g}",
        "(T11)", data={"kappa": kappa, "G": G}))
    if loop < 1 and P is not None:
        Y = (G * (eta0 + Delta_f) + math.sqrt(cPc * sigma / alpha) * asm.rho_star) / (1 - loop)
        w_bar = kappa * Y + eta0 + Delta_f
        Vb = (nu * w_bar**2 + sigma * asm.rho_star**2) / alpha
        W_rad = math.sqrt(gamma * Vb)
    else:
        Y, W_rad = math.inf, math.inf
    return checks, AdaptiveBound(adaptive_output=Y, adaptive_weights=W_rad, alpha_b=alpha, nu_b=nu)
