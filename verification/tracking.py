"""Theorem 2: the sliding variable of the true future state, the bracket bound and the tracking radius (T15, T16)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .filters import l1_gain
from .prediction import box_vertices

__all__ = ["TrackingBound", "theorem2_tracking", "tracking_gain", "closed_loop_matrix", "sliding_gain_vector",
           "jacobian_box_vertices_H"]


@dataclass(frozen=True)
class TrackingBound:
    """Theorem 2: limsup |w| <= B (T15), limsup |s_chi| <= B / k and limsup |eps_i| <= g_i B (T16).

    Parameters
    ----------
    r_s : float
        B / k, the radius "sliding".
    bracket : float
        B, the bound of the bracket w.
    track_box : ndarray
        Componentwise bounds g_i B of eps = x(t+T) - x_d(t).
    r_track : float
        ||(g_i B)_i||, the radius "tracking".
    gains : ndarray
        The L1 gains g_i (T16).
    lip : float
        max over the vertices of ||c_G + theta||_{P^-1}.
    Lam_e_p : float
        Bound of |Lambda^T e_p|: ||Lambda||_{P^-1} r_pP.

    Examples
    --------
    >>> import numpy as np
    >>> B, k = 5.6, 10.0
    >>> b = TrackingBound(r_s=B / k, bracket=B, track_box=np.array([0.06, 0.42]), r_track=0.424,
    ...                   gains=np.array([0.01, 0.075]), lip=40.0, Lam_e_p=1.0)
    >>> round(b.r_s, 6)
    0.56
    """

    r_s: float
    bracket: float
    track_box: np.ndarray
    r_track: float
    gains: np.ndarray
    lip: float
    Lam_e_p: float


def closed_loop_matrix(lam, k) -> np.ndarray:
    """A_cl: companion matrix of (s + k)(s^{n-1} + lam_{n-1} s^{n-2} + ... + lam_1) (T16).

    Parameters
    ----------
    lam : sequence of float
        (lam_1, ..., lam_{n-1}).
    k : float
        The sliding gain.

    Returns
    -------
    (n, n) ndarray

    Examples
    --------
    >>> closed_loop_matrix([10.0], 10.0).tolist()
    [[0.0, 1.0], [-100.0, -20.0]]
    """
    lam_poly = np.concatenate([[1.0], np.asarray(lam, float)[::-1]])
    poly = np.polymul(lam_poly, [1.0, k])
    n = poly.size - 1
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -poly[1:][::-1]
    return A


def tracking_gain(lam, k) -> np.ndarray:
    """Per-component L1 gains of eps = (sI - A_cl)^-1 b w (T16): |eps_i|_sup <= gain_i |w|_sup.

    Parameters
    ----------
    lam : sequence of float
        (lam_1, ..., lam_{n-1}).
    k : float
        The sliding gain.

    Returns
    -------
    (n,) ndarray

    Examples
    --------
    >>> g = tracking_gain([10.0], 10.0)
    >>> bool(0.01 <= g[0] <= 0.0101)
    True
    """
    A = closed_loop_matrix(lam, k)
    n = A.shape[0]
    b = np.zeros(n)
    b[-1] = 1.0
    return l1_gain(A, b, np.eye(n))


def sliding_gain_vector(design) -> np.ndarray:
    """c_G = k Lambda + (0, lam_1, ..., lam_{n-1}): the gain of e_c in the control law (T15, T18a).

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    (n,) ndarray

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> d.controller.k, d.controller.lam, sliding_gain_vector(d).tolist()  # k Lambda + (0, lam_1)
    (10.0, (10.0,), [100.0, 20.0])
    """
    ctl = design.controller
    c_G = ctl.k * ctl.Lambda
    c_G[1:] += np.asarray(ctl.lam, float)
    return c_G


def jacobian_box_vertices_H(design, asm) -> np.ndarray:
    """Vertices of the Jacobian box of H = f + g u: the box of h (T6) shifted by the A_s row.

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions

    Returns
    -------
    (2^n, n) ndarray

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions
    >>> d = pendulum_design()
    >>> jacobian_box_vertices_H(d, compute_assumptions(d)).shape  # 2^n vertices
    (4, 2)
    """
    row = design.gains.A_s[-1, :]
    return box_vertices(asm.J_lo + row, asm.J_hi + row)


def theorem2_tracking(design, asm, prediction) -> TrackingBound | None:
    """Theorem 2: the bracket bound B (T15), r_s = B/k and the componentwise tracking bounds (T16).

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
        The Jacobian box (T6) and delta_bar (T4).
    prediction : PredictionBound or None
        Lemma 2; None when it failed.

    Returns
    -------
    TrackingBound or None
        None without a prediction bound.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions, lemma2_prediction, theorem1a_observer
    >>> d = pendulum_design()
    >>> asm = compute_assumptions(d)
    >>> tracking = theorem2_tracking(d, asm, lemma2_prediction(d, asm, theorem1a_observer(d, asm)[1])[1])
    >>> bool(tracking.r_track < 0.5), theorem2_tracking(d, asm, None) is None
    (True, True)
    """
    if prediction is None:
        return None
    ctl = design.controller
    Lam = ctl.Lambda
    c_G = sliding_gain_vector(design)
    Pinv = np.linalg.inv(prediction.P)
    lip = max(math.sqrt(float((c_G + th) @ Pinv @ (c_G + th))) for th in jacobian_box_vertices_H(design, asm))
    B = lip * prediction.r_pP + asm.delta_bar
    gains = tracking_gain(ctl.lam, ctl.k)
    track = gains * B
    lamP = math.sqrt(float(Lam @ Pinv @ Lam))
    return TrackingBound(r_s=B / ctl.k, bracket=B, track_box=track, r_track=float(np.linalg.norm(track)),
                         gains=gains, lip=lip, Lam_e_p=lamP * prediction.r_pP)
