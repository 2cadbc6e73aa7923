"""Eq. (T1) (the paper's eq. 4): A_s^T P_s + P_s A_s = -Q with P_s > 0, by cvxpy, compared with scipy, and the
exact solution's smallest eigenvalue bounded from below rigorously (``exact_lyapunov_lower``)."""
from __future__ import annotations

import functools
import math

import casadi as ca
import cvxpy as cp
import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from .checks import make_check
from .definite import certainly_positive_definite, min_eig_lower
from .interval import IntervalFunction
from .sdp import min_eig, solve

__all__ = ["lyapunov_check", "exact_lyapunov_lower"]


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
    proven = exact_lyapunov_lower(A_s, Q, Ps) if np.all(np.isfinite(Ps)) else -math.inf
    return make_check(
        "lyapunov_eq4", proven, 0.0, ">",
        f"A_s^T P_s + P_s A_s = -I: the exact P_s has lambda_min >= {proven:.4g} (proven; numpy {lam:.4g}), "
        f"residual {resid:.1e}, gap to scipy {ref_gap:.1e}, solver {status}", "(T1)",
        data={"residual": resid, "scipy_gap": ref_gap, "status": status, "hurwitz_numpy": hurwitz}), Ps


def _residual(A, P, Q):
    return ca.mtimes(A.T, P) + ca.mtimes(P, A) + Q


def exact_lyapunov_lower(A, Q, P) -> float:
    """A proven lower bound of lambda_min of the exact solution of A^T X + X A = -Q, from an approximate P.

    With R := A^T P + P A + Q (enclosed in interval arithmetic), the exact X = P + E solves A^T E + E A = -R. If
    P > 0 and -(A^T P + P A) > 0 are proven, A is Hurwitz (Lyapunov), X exists and is unique, and, since the
    solution map R -> E is monotone, |x^T E x| <= ||R|| x^T X_I x where X_I solves it with the identity; for
    Q = q I this gives ||E|| <= ||R|| ||X|| / q, hence ||E|| <= ||R|| ||P|| / (q - ||R||), and
    lambda_min(X) >= lambda_min(P) - ||E||.

    Parameters
    ----------
    A : (n, n) ndarray
    Q : (n, n) ndarray
        A positive multiple of the identity, q I.
    P : (n, n) ndarray
        The approximate solution (symmetric).

    Returns
    -------
    float
        The bound; -inf when A is not proven Hurwitz by P or Q is not a multiple of the identity.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[-1.0, 0.0], [0.0, -2.0]])
    >>> m = exact_lyapunov_lower(A, np.eye(2), np.diag([0.5, 0.25]))   # the exact solution
    >>> bool(0.25 - 1e-11 < m <= 0.25)
    True
    """
    n = A.shape[0]
    q = float(Q[0, 0])
    if not (q > 0 and np.array_equal(Q, q * np.eye(n))):
        return -math.inf
    lam = min_eig_lower(P)
    if lam <= 0 or not certainly_positive_definite(_minus_lyapunov, [A, P]):
        return -math.inf
    R = _residual_enclosure(n)(*[_point(v) for v in (A, P, Q)])[0]
    norm_R = float(np.nextafter(np.sqrt(np.sum(np.maximum(R.lo ** 2, R.hi ** 2))), np.inf))
    if norm_R >= q:
        return -math.inf
    norm_P = float(np.linalg.norm(P, 2)) * (1 + 1e-12) + 1e-300
    return float(lam - norm_R * norm_P / (q - norm_R) * (1 + 1e-12))


def _minus_lyapunov(A, P):
    return -(ca.mtimes(A.T, P) + ca.mtimes(P, A))


@functools.lru_cache(maxsize=8)
def _residual_enclosure(n: int) -> IntervalFunction:
    """Interval extension of A^T P + P A + Q (every entry an input, so nothing is folded in round-to-nearest)."""
    A, P, Q = (ca.SX.sym(name, n, n) for name in "APQ")
    return IntervalFunction(ca.Function("lyapunov_residual", [A, P, Q], [_residual(A, P, Q)]))


def _point(x):
    a = np.asarray(x, float).reshape(1, -1, order="F")
    return a, a
