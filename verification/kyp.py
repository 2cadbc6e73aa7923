"""Lemma 1 (KYP/SPR with b0), eq. (T5): P > 0, A_o^T P + P A_o = -Q < 0, P b0 = c.

The solver's P satisfies P b0 = c only up to a residual r. ``exact_kyp_margin`` proves that an exact solution
exists next to it: P + D with the symmetric D = -(r b0^T + b0 r^T)/|b0|^2 + (r^T b0) b0 b0^T/|b0|^4 satisfies
(P + D) b0 = c exactly, and ||D||_2 <= 3 ||r|| / ||b0||; by Weyl's inequality P + D > 0 and
-(A_o^T (P + D) + (P + D) A_o) > 0 as long as the proven lower bounds of lambda_min(P) and lambda_min(Q) exceed
||D|| and 2 ||A_o|| ||D||.
"""
from __future__ import annotations

import math

import casadi as ca
import cvxpy as cp
import numpy as np

from .checks import make_check
from .definite import certainly_positive_definite, min_eig_lower
from .sdp import min_eig, solve

__all__ = ["kyp_check", "exact_kyp_margin"]


def _lyapunov_shifted(A, P, m):
    """-(A^T P + P A) - m I as a CasADi expression."""
    return -(ca.mtimes(A.T, P) + ca.mtimes(P, A)) - m * ca.SX.eye(P.size1())


def exact_kyp_margin(A_o, b0, c, P) -> float:
    """A proven lower bound of min(lambda_min(P'), lambda_min(Q')) for an exact solution P' of (T5) next to P.

    Parameters
    ----------
    A_o : (n, n) ndarray
    b0, c : (n,) ndarray
    P : (n, n) ndarray
        The solver's answer (symmetric).

    Returns
    -------
    float
        > 0 proves that some P' > 0 with P' b0 = c and A_o^T P' + P' A_o < 0 exists (module docstring); -inf when
        P, Q are not proven positive definite.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[-1.0, 0.0], [0.0, -2.0]])
    >>> m = exact_kyp_margin(A, np.array([1.0, 1.0]), np.array([1.0, 1.0]), np.eye(2))
    >>> bool(0.99 < m <= 1.0)
    True
    """
    n = len(c)
    u = np.finfo(float).eps / 2
    r = float(np.linalg.norm(P @ b0 - c)) + (n + 2) * u * float(np.linalg.norm(np.abs(P) @ np.abs(b0) + np.abs(c)))
    D = 3.0 * 2.0 * r / float(np.linalg.norm(b0))  # doubled for the rounding of the norms themselves
    lp = min_eig_lower(P)
    Q = -(A_o.T @ P + P @ A_o)
    lq_float = float(np.linalg.eigvalsh(0.5 * (Q + Q.T))[0])
    lq = 0.0
    for shrink in (1e-12, 1e-9, 1e-6):
        m = lq_float - shrink * max(abs(lq_float), 1.0)
        if m > 0 and certainly_positive_definite(_lyapunov_shifted, [A_o, P, m]):
            lq = m
            break
    if lp <= 0 or lq <= 0:
        return -math.inf
    norm_A = float(np.linalg.norm(A_o, 2)) * (1 + 1e-12)
    return min(lp - D, lq - 2 * norm_A * D)


def kyp_check(A_o: np.ndarray, b0: np.ndarray, c: np.ndarray):
    """Maximise the margin t with P >= t I, -(A_o^T P + P A_o) >= t I, P b0 = c  (T5).

    The verdict uses numpy eigenvalues of the returned P and Q = -(A_o^T P + P A_o) and the
    residual ||P b0 - c||, never the solver status alone.

    Parameters
    ----------
    A_o : (n, n) ndarray
        The observer matrix.
    b0 : (n,) ndarray
        The vector of Lemma 1.
    c : (n,) ndarray
        Output vector.

    Returns
    -------
    (Check, P, Q)
        The check ``kyp_lemma1`` and the matrices (nan when infeasible).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> g = pendulum_design().gains
    >>> kyp_check(g.A_o, g.b0, g.c)[0].passed
    True
    """
    n = A_o.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    I = np.eye(n)
    cons = [P >> t * I, -(A_o.T @ P + P @ A_o) >> t * I, P @ b0 == c, t <= 1e3]
    status = solve(cp.Problem(cp.Maximize(t), cons))
    if P.value is None:
        nan = np.full((n, n), np.nan)
        return make_check("kyp_lemma1", float("nan"), 0.0, ">", f"KYP LMI (T5) infeasible ({status})", "(T5)",
                          extra_ok=False), nan, nan
    Pv = 0.5 * (P.value + P.value.T)
    Qv = -(A_o.T @ Pv + Pv @ A_o)
    lp, lq = min_eig(Pv), min_eig(Qv)
    resid = float(np.linalg.norm(Pv @ b0 - c))
    margin = exact_kyp_margin(A_o, b0, c, Pv)
    return make_check(
        "kyp_lemma1", margin, 0.0, ">",
        f"an exact P b0 = c next to the solver's P (residual {resid:.1e}) with proven lambda_min(P), "
        f"lambda_min(Q) >= {margin:.4g} (numpy: {lp:.4g}, {lq:.4g})",
        "(T5)", data={"lambda_min_P": lp, "lambda_min_Q": lq, "residual": resid, "status": status}), Pv, Qv
