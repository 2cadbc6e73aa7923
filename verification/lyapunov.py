"""Eq. (T1) (the paper's eq. 4): A_s^T P_s + P_s A_s = -Q with P_s > 0, by cvxpy and re-checked with scipy."""
from __future__ import annotations

import cvxpy as cp
import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from .checks import make_check
from .sdp import min_eig, solve

__all__ = ["lyapunov_check"]


def lyapunov_check(A_s: np.ndarray, Q: np.ndarray | None = None):
    """Solve (T1) for P_s with cvxpy; re-compute the residual and eigenvalues with numpy/scipy.

    Parameters
    ----------
    A_s : (n, n) ndarray
        The companion matrix of the model poles.
    Q : (n, n) ndarray, optional
        Right-hand side (default I).

    Returns
    -------
    (Check, P_s)
        The check ``lyapunov_eq4`` (value = lambda_min(P_s), threshold 0) and the solution P_s.

    Examples
    --------
    >>> import numpy as np
    >>> lyapunov_check(np.array([[0.0, 1.0], [-4.0, -4.0]]))[0].passed
    True
    """
    n = A_s.shape[0]
    Q = np.eye(n) if Q is None else np.asarray(Q, float)
    P = cp.Variable((n, n), symmetric=True)
    # (T1): A_s^T P_s + P_s A_s = -Q, P_s >= t I, maximise t
    t = cp.Variable()
    prob = cp.Problem(cp.Maximize(t), [A_s.T @ P + P @ A_s == -Q, P >> t * np.eye(n), t <= 1e6])
    status = solve(prob)
    Ps = np.asarray(P.value) if P.value is not None else np.full((n, n), np.nan)
    Ps = 0.5 * (Ps + Ps.T)
    hurwitz = bool(np.max(np.linalg.eigvals(A_s).real) < 0)
    if hurwitz:
        P_ref = solve_continuous_lyapunov(A_s.T, -Q)
        ref_gap = float(np.linalg.norm(Ps - P_ref) / max(1.0, np.linalg.norm(P_ref)))
    else:
        ref_gap = float("inf")
    resid = float(np.linalg.norm(A_s.T @ Ps + Ps @ A_s + Q) / max(1.0, np.linalg.norm(Q))) if np.all(np.isfinite(Ps)) \
        else float("inf")
    lam = min_eig(Ps) if np.all(np.isfinite(Ps)) else float("nan")
    ok = hurwitz and resid < 1e-6 and ref_gap < 1e-5
    return make_check(
        "lyapunov_eq4", lam, 0.0, ">",
        f"A_s^T P_s + P_s A_s = -I: lambda_min(P_s) = {lam:.4g} (numpy), residual {resid:.1e}, "
        f"gap to scipy {ref_gap:.1e}, solver {status}", "(T1)", extra_ok=ok,
        data={"residual": resid, "scipy_gap": ref_gap, "status": status}), Ps
