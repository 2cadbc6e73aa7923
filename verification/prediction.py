"""Lemma 2: the rollout's Groenwall prediction bound with an SDP-weighted logarithmic norm (T13, T14)."""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from .checks import make_check
from .sdp import max_eig, min_eig, solve

__all__ = ["PredictionBound", "lemma2_prediction", "box_vertices", "lognorm_lmi", "prediction_bound"]


@dataclass(frozen=True)
class PredictionBound:
    """Lemma 2 (ii): the bound of e_p(t) = x(t+T) - x_p(t) over the rollout horizon 2T (T13, T14).

    Parameters
    ----------
    r_p : float
        Ultimate bound of ||e_p|| (the radius "prediction").
    r_pP : float
        Ultimate bound of ||e_p||_P.
    P : ndarray
        The weight of the logarithmic norm (T13).
    nu : float
        The P-weighted logarithmic norm over the Jacobian box, re-checked with numpy.

    Examples
    --------
    >>> import numpy as np
    >>> PredictionBound(r_p=0.1, r_pP=0.1, P=np.eye(2), nu=-1.0).box.tolist()
    [0.1, 0.1]
    """

    r_p: float
    r_pP: float
    P: np.ndarray
    nu: float

    @property
    def box(self) -> np.ndarray:
        """Ultimate componentwise bounds |e_p,i| <= r_pP sqrt((P^-1)_ii) (T17).

        Returns
        -------
        ndarray
        """
        return self.r_pP * np.sqrt(np.diag(np.linalg.inv(self.P)))


def box_vertices(lo, hi) -> np.ndarray:
    """The 2^n vertices of the box [lo, hi] (rows).

    Parameters
    ----------
    lo, hi : array_like of length n

    Returns
    -------
    (2^n, n) ndarray

    Examples
    --------
    >>> box_vertices([0.0, 0.0], [1.0, 2.0]).tolist()
    [[0.0, 0.0], [0.0, 2.0], [1.0, 0.0], [1.0, 2.0]]
    """
    return np.array(list(itertools.product(*zip(lo, hi))))


def lognorm_lmi(mats, nu):
    """(T13): find P with I <= P <= t I and J_i^T P + P J_i <= 2 nu P at every vertex; minimise t.

    Parameters
    ----------
    mats : list of (n, n) ndarray
        The vertex matrices J_i.
    nu : float
        The claimed logarithmic norm.

    Returns
    -------
    (P, nu_P) or None
        P and the logarithmic norm it achieves by a numpy re-check (never smaller than ``nu``); None when
        infeasible.

    Examples
    --------
    >>> import numpy as np
    >>> P, nu_P = lognorm_lmi([np.diag([-1.0, -2.0])], -1.0)
    >>> bool(np.allclose(P, np.eye(2), atol=1e-6)), round(nu_P, 6)
    (True, -1.0)
    >>> lognorm_lmi([np.diag([-1.0, -2.0])], -1.5) is None  # below the largest eigenvalue: infeasible
    True
    """
    n = mats[0].shape[0]
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    cons = [P >> np.eye(n), P << t * np.eye(n)]
    cons += [J.T @ P + P @ J - 2 * nu * P << 0 for J in mats]
    solve(cp.Problem(cp.Minimize(t), cons))
    if P.value is None:
        return None
    Pv = 0.5 * (P.value + P.value.T)
    ok = all(max_eig(J.T @ Pv + Pv @ J - 2 * nu * Pv) <= 1e-9 * max(1.0, abs(nu)) * max_eig(Pv) for J in mats)
    if not ok or min_eig(Pv) <= 0:
        return None
    # numpy re-check with the exact nu_P the matrix achieves (never smaller than claimed)
    Pi = np.linalg.inv(np.linalg.cholesky(Pv))
    nu_true = max(max_eig(Pi @ (J.T @ Pv + Pv @ J) @ Pi.T) / 2 for J in mats)
    return Pv, max(nu, nu_true)


def prediction_bound(A_s, b, J_lo, J_hi, horizon, delta_bar, P_e, level) -> PredictionBound | None:
    """Groenwall over the rollout horizon 2T (T14) with the best weight P found over a grid of nu.

    ``||e_p||_P <= e^{nu H} ||e||_P + sqrt(b^T P b) delta_bar (e^{nu H} - 1)/nu``, ``||e||_P`` bounded on the
    observer's ellipsoid e^T P_e e <= level.

    Parameters
    ----------
    A_s : (n, n) ndarray
        The companion matrix of the model poles.
    b : (n,) ndarray
        Input vector.
    J_lo, J_hi : (n,) ndarray
        The Jacobian box of h (T6).
    horizon : float
        The rollout horizon H = 2T.
    delta_bar : float
        Total model-error bound (T4).
    P_e : (n, n) ndarray
        The observer's Lyapunov matrix (T8).
    level : float
        limsup e^T P_e e (T9).

    Returns
    -------
    PredictionBound or None
        None when (T13) is infeasible for every nu of the grid.

    Examples
    --------
    >>> import numpy as np
    >>> # e' = -e + delta over H = 0.1 from ||e|| <= 0.1, |delta| <= 0.1: ||e_p|| <= 0.1
    >>> bound = prediction_bound(np.array([[-1.0]]), np.array([1.0]), np.zeros(1), np.zeros(1), 0.1, 0.1,
    ...                          np.eye(1), 0.01)
    >>> bool(0.1 <= bound.r_p < 0.1002)
    True
    """
    mats = [A_s + np.outer(b, th) for th in box_vertices(J_lo, J_hi)]
    # smallest possible nu: the largest real part of the vertex eigenvalues
    nu_min = max(float(np.max(np.linalg.eigvals(J).real)) for J in mats)
    best = None
    for f in (1.02, 1.1, 1.25, 1.5, 2.0, 3.0):
        nu = nu_min * f if nu_min > 0 else nu_min / f + 1e-6
        if abs(nu) < 1e-9:
            nu = 1e-6
        res = lognorm_lmi(mats, nu)
        if res is None:
            continue
        P, nu_c = res
        Le = np.linalg.cholesky(P_e)
        Li = np.linalg.inv(Le)
        eP = math.sqrt(level * max_eig(Li @ P @ Li.T))
        grow = math.exp(nu_c * horizon)
        integ = (grow - 1) / nu_c if abs(nu_c) > 1e-12 else horizon
        rP = grow * eP + math.sqrt(float(b @ P @ b)) * delta_bar * integ
        r = rP / math.sqrt(min_eig(P))
        if best is None or r < best.r_p:
            best = PredictionBound(r_p=r, r_pP=rP, P=P, nu=nu_c)
    return best


def lemma2_prediction(design, asm, observer) -> tuple:
    """Lemma 2 (ii): the prediction bound over 2T from the observer's ultimate ellipsoid (T13, T14).

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
        The Jacobian box (T6) and delta_bar (T4).
    observer : ObserverBound or None
        Theorem 1 (a); None when it failed.

    Returns
    -------
    (Check, PredictionBound or None)
        The check ``prediction_lognorm`` and the bound (None without an observer bound or when infeasible).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, theorem1a_observer
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> check, bound = lemma2_prediction(d, asm, theorem1a_observer(d, asm)[1])
    >>> check.name, check.passed, bool(bound.r_p < 0.2)
    ('prediction_lognorm', True, True)
    """
    g = design.gains
    horizon = 2 * design.timing.T
    bound = None
    if observer is not None:
        bound = prediction_bound(g.A_s, g.b, asm.J_lo, asm.J_hi, horizon, asm.delta_bar, observer.P, observer.level)
    return make_check(
        "prediction_lognorm", bound.nu if bound else math.inf, math.inf, "<",
        (f"(T13) weighted log norm nu = {bound.nu:.4g} over the Jacobian box, r_p = {bound.r_p:.4g} over "
         f"2T = {horizon:g} s") if bound else "(T13) not available (observer bound missing) or infeasible",
        "(T13)", extra_ok=bound is not None), bound
