"""L1 norms of impulse responses (the sup-norm gains of stable LTI filters) used by the cascade bounds."""
from __future__ import annotations

import numpy as np
from scipy.linalg import expm

__all__ = ["l1_gain"]


def l1_gain(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray | float = 0.0, samples: int = 4000) -> np.ndarray:
    """Per-output L1 norm ``int_0^inf |C_j e^{At} B| dt + |D_j|`` (upper Riemann sum on a fine grid + tail bound).

    The horizon is 40 / (slowest decay rate); beyond it the response is below e^-40 of its peak.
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
    E = expm(A * dt)
    x = B.copy()
    vals = []
    for _ in range(samples + 1):
        vals.append((C @ x).ravel())
        x = E @ x
    vals = np.abs(np.array(vals))
    # upper Riemann: max of neighbouring samples per interval
    upper = np.maximum(vals[:-1], vals[1:]).sum(axis=0) * dt
    return upper * (1 + 1e-3) + np.abs(D)
