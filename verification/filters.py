"""L1 norms of impulse responses (the sup-norm gains of stable LTI filters) used by the cascade bounds, and the
gains of the observer's filter N(s)^-1 (T11a, T12)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

__all__ = ["l1_gain", "FilterGains", "filter_gains"]


def l1_gain(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray | float = 0.0, samples: int = 4000) -> np.ndarray:
    """Per-output L1 norm ``int_0^inf |C_j e^{At} B| dt + |D_j|`` (upper Riemann sum on a fine grid + tail bound).

    The horizon is 40 / (slowest decay rate); beyond it the response is below e^-40 of its peak.

    Parameters
    ----------
    A : (r, r) ndarray
        Hurwitz state matrix (inf gains otherwise).
    B : (r,) array_like
        Input vector.
    C : (k, r) array_like
        Output rows.
    D : float or (k,) array_like
        Feedthrough.
    samples : int
        Intervals of the Riemann sum.

    Returns
    -------
    (k,) ndarray
        Upper bounds of the L1 norms (inflated by 1e-3).

    Examples
    --------
    >>> import numpy as np
    >>> g = l1_gain(np.array([[-20.0]]), np.array([1.0]), np.array([[1.0]]))[0]
    >>> bool(0.05 <= g <= 0.0505)
    True
    """
    A = np.atleast_2d(A)
    B = np.asarray(B, float).reshape(A.shape[0], 1)
    C = np.atleast_2d(C)
    D = np.broadcast_to(np.asarray(D, float), (C.shape[0],))
    rate = -np.max(np.linalg.eigvals(A).real)
    if rate <= 0:
        return np.full(C.shape[0], np.inf)
    T = 40.0 / rate
    dt = T / samples
    # x(k dt) = E^k B for k = 0..samples, by doubling: columns [0, m) give [m, 2m) through E^m
    X = np.empty((A.shape[0], samples + 1))
    X[:, 0] = B[:, 0]
    Em, m = expm(A * dt), 1
    while m <= samples:
        k = min(m, samples + 1 - m)
        X[:, m:m + k] = Em @ X[:, :k]
        Em, m = Em @ Em, 2 * m
    vals = np.abs(C @ X).T
    # upper Riemann: max of neighbouring samples per interval
    upper = np.maximum(vals[:-1], vals[1:]).sum(axis=0) * dt
    return upper * (1 + 1e-3) + np.abs(D)


@dataclass(frozen=True)
class FilterGains:
    """The L1 gains of the observer's filter N(s)^-1 = C_N (sI - A_N)^-1 B_N (T11a, T12).

    Parameters
    ----------
    N1 : float
        L1 gain of N(s)^-1: ||psi_f|| <= N1 sup ||psi||.
    Z1 : float
        2-norm of the per-state L1 gains of (sI - A_N)^-1 B_N: ||zeta||_F <= Z1 sup ||psi||.
    C1 : float
        2-norm of the per-input L1 gains of C_N (sI - A_N)^-1.

    Examples
    --------
    >>> FilterGains(N1=0.01, Z1=0.01, C1=0.01).N1
    0.01
    """

    N1: float
    Z1: float
    C1: float


def filter_gains(design) -> FilterGains:
    """L1 gains of N(s)^-1 (N1), of its state (sI-A_N)^-1 B_N (Z1) and of C_N (sI-A_N)^-1 (C1).

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    FilterGains
        ``FilterGains(1, 0, 0)`` for n = 1 (no filter).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> d.observer.filter_roots  # N(s) = s + 100: its L1 gain is 1/100 (inflated by the upper Riemann sum)
    (-100.0,)
    >>> bool(0.01 <= filter_gains(d).N1 < 0.0101)
    True
    """
    g = design.gains
    if design.n == 1:
        return FilterGains(N1=1.0, Z1=0.0, C1=0.0)
    A, B, C = g.A_N, g.B_N, g.C_N
    r = A.shape[0]
    N1 = float(l1_gain(A, B, C.reshape(1, r))[0])
    Z1 = float(np.linalg.norm(l1_gain(A, B, np.eye(r))))
    # C1: sup-norm gain from an r-vector input to C x, bounded by the 2-norm of the per-input L1 gains
    C1 = float(np.linalg.norm([l1_gain(A, np.eye(r)[:, j], C.reshape(1, r))[0] for j in range(r)]))
    return FilterGains(N1=N1, Z1=Z1, C1=C1)
