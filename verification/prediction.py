"""Lemma 2: the rollout's Groenwall prediction bound with an SDP-weighted logarithmic norm (T13, T14)."""
from __future__ import annotations

import functools
import itertools
import math
import threading
from dataclasses import dataclass

import casadi as ca
import cvxpy as cp
import numpy as np

from .checks import make_check
from .definite import certainly_positive_definite, min_eig_lower
from .sdp import max_eig, min_eig, solve

__all__ = ["PredictionBound", "lemma2_prediction", "box_vertices", "lognorm_lmi", "lognorm_candidates",
           "proven_lognorm", "prediction_bound"]


@dataclass(frozen=True)
class PredictionBound:
    """Lemma 2 (ii): the bound of e_p(t) = x(t+T_ca) - x_p(t) over the rollout horizon M h = T_sc + T_ca (T13, T14).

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


def lognorm_lmi(mats, nu, prove: bool = True):
    """(T13): find P with I <= P <= t I and J_i^T P + P J_i <= 2 nu P at every vertex; minimise t.

    Parameters
    ----------
    mats : list of (n, n) ndarray
        The vertex matrices J_i.
    nu : float
        The claimed logarithmic norm.
    prove : bool
        Prove the answer in interval arithmetic (``proven_lognorm``); False leaves that to the caller, which
        then must call ``proven_lognorm`` on the answer it uses.

    Returns
    -------
    (P, nu_P) or None
        P and the logarithmic norm it achieves by a numpy re-check (never smaller than ``nu``), proven when
        ``prove``; None when infeasible or not proven.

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
    problem, (Js, nu_param), P, lock = _lognorm_program(n, len(mats))
    with lock:  # one solve at a time per program (threads of one process share it)
        for J_param, J in zip(Js, mats):
            J_param.value = np.asarray(J, dtype=float)
        nu_param.value = float(nu)
        P.value = None  # no answer of an earlier solve may be read as this one's
        solve(problem)
        if P.value is None:
            return None
        Pv = 0.5 * (P.value + P.value.T)
    ok = all(max_eig(J.T @ Pv + Pv @ J - 2 * nu * Pv) <= 1e-9 * max(1.0, abs(nu)) * max_eig(Pv) for J in mats)
    if not ok or min_eig(Pv) <= 0:
        return None
    # numpy re-check with the nu_P the matrix achieves (never smaller than claimed)
    Pi = np.linalg.inv(np.linalg.cholesky(Pv))
    nu_P = max(nu, max(max_eig(Pi @ (J.T @ Pv + Pv @ J) @ Pi.T) / 2 for J in mats))
    if not prove:
        return Pv, nu_P
    nu_P = proven_lognorm(mats, Pv, nu_P)
    return None if nu_P is None else (Pv, nu_P)


@functools.lru_cache(maxsize=8)
def _lognorm_program(n: int, count: int):
    """The (T13) problem for ``count`` vertex matrices of size n, with the matrices and nu as cvxpy Parameters:
    compiled once, then only re-solved for every nu tried (and every later design of the same shape)."""
    Js = [cp.Parameter((n, n)) for _ in range(count)]
    nu = cp.Parameter()
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    cons = [P >> np.eye(n), P << t * np.eye(n)]
    cons += [J.T @ P + P @ J - 2 * nu * P << 0 for J in Js]
    return cp.Problem(cp.Minimize(t), cons), (Js, nu), P, threading.Lock()


def proven_lognorm(mats, P, nu) -> float | None:
    """The smallest of nu, nu + a few rounding steps for which J_i^T P + P J_i < 2 nu P is proven at every vertex.

    The proof is ``definite.certainly_positive_definite`` of 2 nu P - J_i^T P - P J_i (interval arithmetic);
    the steps (relative 1e-12) cover a float answer that sits exactly on the boundary.

    Parameters
    ----------
    mats : list of (n, n) ndarray
    P : (n, n) ndarray
    nu : float

    Returns
    -------
    float or None
        None when not proven within eight steps.

    Examples
    --------
    >>> import numpy as np
    >>> J = np.diag([-1.0, -2.0])
    >>> nu = proven_lognorm([J], np.eye(2), -1.0)   # exactly -1 is only semidefinite: one step above it
    >>> bool(-1.0 < nu < -1.0 + 1e-11), proven_lognorm([J], np.eye(2), -1.1) is None
    (True, True)
    """
    for _ in range(8):
        if all(certainly_positive_definite(_lognorm_gap, [P, J, nu]) for J in mats):
            return nu
        nu += 1e-12 * max(abs(nu), 1.0)
    return None


def _lognorm_gap(P, J, nu):
    """2 nu P - (J^T P + P J): positive definite exactly when J^T P + P J < 2 nu P (T13)."""
    return 2 * nu * P - (ca.mtimes(J.T, P) + ca.mtimes(P, J))


def lognorm_candidates(mats) -> tuple:
    """The values of nu at which (T13) is tried: near the spectral abscissa, and up to where P = I works.

    Below ``nu_min``, the largest real part of the vertex eigenvalues, (T13) is infeasible; at
    ``nu_I = max_i lambda_max((J_i + J_i^T) / 2)`` it is feasible with P = I. The grid has six points
    just above ``nu_min`` (where a common P of a small box is best) and four between ``nu_min`` and ``nu_I``
    (where a wide box of stable vertices, which has no common P near ``nu_min``, still has one).

    Parameters
    ----------
    mats : list of (n, n) ndarray
        The vertex matrices J_i.

    Returns
    -------
    (list of float, list of float)
        The tier near ``nu_min`` and the wide tier up to ``nu_I``; never zero (the bound divides by nu).

    Examples
    --------
    >>> import numpy as np
    >>> near, wide = lognorm_candidates([np.array([[0.0, 1.0], [-4.0, -0.3]])])
    >>> min(near) > -0.15, round(max(wide), 4)   # spectral abscissa -0.15; (J + J^T)/2 has 1.3575
    (True, 1.3575)
    """
    nu_min = max(float(np.max(np.linalg.eigvals(J).real)) for J in mats)
    nu_I = max(max_eig(0.5 * (J + J.T)) for J in mats)

    def nonzero(nu):
        return 1e-6 if abs(nu) < 1e-9 else nu

    near = [nonzero(nu_min * f if nu_min > 0 else nu_min / f + 1e-6) for f in (1.02, 1.1, 1.25, 1.5, 2.0, 3.0)]
    wide = [nonzero(nu_min + s * (nu_I - nu_min)) for s in (0.1, 0.3, 0.6, 1.0)] if nu_I > nu_min else []
    return near, wide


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
        The rollout horizon H = M h (2T for equal delays).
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
    Le = np.linalg.cholesky(P_e)
    Li = np.linalg.inv(Le)

    def bound_for(P, nu_c):
        eP = math.sqrt(level * max_eig(Li @ P @ Li.T))
        grow = math.exp(nu_c * horizon)
        integ = (grow - 1) / nu_c if abs(nu_c) > 1e-12 else horizon
        rP = grow * eP + math.sqrt(float(b @ P @ b)) * delta_bar * integ
        m = min_eig_lower(P)  # proven: ||x|| <= ||x||_P / sqrt(m)
        return (rP / math.sqrt(m) if m > 0 else math.inf), rP

    near, wide = lognorm_candidates(mats)
    # the wide tier is tried only when no nu near the spectral abscissa is feasible (a wide box of stable
    # vertices): a box with a common P there never needs its SDP solves
    for tier in (near, wide):
        found = [res for res in (lognorm_lmi(mats, nu, prove=False) for nu in tier) if res is not None]
        # the float-checked answers in order of their bound; the first one proven in interval arithmetic is kept
        for P, nu_c in sorted(found, key=lambda res: bound_for(*res)[0]):
            nu_p = proven_lognorm(mats, P, nu_c)
            if nu_p is None:
                continue
            r, rP = bound_for(P, nu_p)
            if math.isfinite(r):
                return PredictionBound(r_p=r, r_pP=rP, P=P, nu=nu_p)
    return None


def lemma2_prediction(design, asm, observer) -> tuple:
    """Lemma 2 (ii): the prediction bound over M h = T_sc + T_ca (2T for equal delays) from the observer's ultimate
    ellipsoid (T13, T14).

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
    horizon = design.timing.horizon  # M h = T_sc + T_ca: from xi(t) = x(t - T_sc) to x(t + T_ca)
    bound = None
    if observer is not None:
        bound = prediction_bound(g.A_s, g.b, asm.J_lo, asm.J_hi, horizon, asm.delta_bar, observer.P, observer.level)
    return make_check(
        "prediction_lognorm", bound.nu if bound else math.inf, math.inf, "<",
        (f"(T13) weighted log norm nu = {bound.nu:.4g} over the Jacobian box, r_p = {bound.r_p:.4g} over "
         f"M h = {horizon:g} s") if bound else "(T13) not available (observer bound missing) or infeasible",
        "(T13)", extra_ok=bound is not None), bound
