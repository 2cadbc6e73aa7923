"""Lemma 1 (KYP/SPR with b0), eq. (T5): P > 0, A_o^T P + P A_o = -Q < 0, P b0 = c."""
from __future__ import annotations

import cvxpy as cp
import numpy as np

from .checks import make_check
from .sdp import min_eig, solve

__all__ = ["kyp_check"]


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
    margin = min(lp, lq)
    ok = resid < 1e-7 * max(1.0, np.linalg.norm(c))
    return make_check(
        "kyp_lemma1", margin, 0.0, ">",
        f"P b0 = c with lambda_min(P) = {lp:.4g}, lambda_min(Q) = {lq:.4g} (numpy), ||P b0 - c|| = {resid:.1e}",
        "(T5)", extra_ok=ok, data={"lambda_min_P": lp, "lambda_min_Q": lq, "residual": resid, "status": status}), Pv, Qv
