"""Lemma 2: the rollout's Groenwall prediction bound with an SDP-weighted logarithmic norm (T13, T14)."""
from __future__ import annotations

import itertools
import math

import cvxpy as cp
import numpy as np

from .sdp import max_eig, min_eig, solve

__all__ = ["box_vertices", "lognorm_lmi", "prediction_bound"]


def box_vertices(lo, hi) -> np.ndarray:
    return np.array(list(itertools.product(*zip(lo, hi))))


def lognorm_lmi(mats, nu):
    """(T13): find P with I <= P <= t I and J_i^T P + P J_i <= 2 nu P at every vertex; minimise t."""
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


def prediction_bound(A_s, b, J_lo, J_hi, horizon, delta_bar, P_e, level):
    """Groenwall over the rollout horizon 2T (T14) with the best weight P found over a grid of nu.

    ``||e_p||_P <= e^{nu H} ||e||_P + sqrt(b^T P b) delta_bar (e^{nu H} - 1)/nu``, ``||e||_P`` bounded on the
    observer's ellipsoid e^T P_e e <= level.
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
        if best is None or r < best["r_p"]:
            best = dict(r_p=r, r_pP=rP, P=P, nu=nu_c)
    return best
