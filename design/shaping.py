"""Reference shaping after the start-up hold: track x_d + o, the start-up error o decaying with chosen poles.

At the step where control starts (``timing.startup = "hold"``), the controller stores o = x_p - x_d(t_k) and from
then on tracks the shaped reference x_r = x_d + o, with o following o' = A o exactly in discrete time,
o <- expm(A h) o, where A is the companion matrix of the polynomial with ``controller.shaping_poles`` as roots.
The control law then uses the reference vector (x_d + o, y_d^(n) + (A o)_n), so a large initial error is
taken out at the pace of these poles instead of at the pace of the sliding surface.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from .polynomials import companion, poly_from_roots

__all__ = ["ReferenceShaping", "reference_shaping"]


@dataclass(frozen=True)
class ReferenceShaping:
    """The offset dynamics o' = A o and their exact discretisation o <- Phi o over one period.

    Parameters
    ----------
    A : (n, n) array
        Companion matrix of the polynomial with the shaping poles as roots.
    Phi : (n, n) array
        expm(A h).

    Examples
    --------
    >>> s = reference_shaping([-3.0, -3.5], 0.001)
    >>> np.allclose(np.linalg.eigvals(s.A).real, [-3.0, -3.5]) or np.allclose(np.linalg.eigvals(s.A).real, [-3.5, -3.0])
    True
    """

    A: np.ndarray
    Phi: np.ndarray


def reference_shaping(poles, h: float) -> ReferenceShaping:
    """The shaping of ``poles`` (n values, Re < 0) for period ``h``.

    Parameters
    ----------
    poles : sequence
        The n poles of the offset dynamics.
    h : float
        Sampling period.

    Returns
    -------
    ReferenceShaping

    Examples
    --------
    >>> reference_shaping([-2.0], 0.5).Phi.round(12).tolist()
    [[0.367879441171]]
    """
    A = companion(poly_from_roots(np.asarray(poles, dtype=complex)))
    Phi = expm(A * float(h))
    for v in (A, Phi):
        v.setflags(write=False)
    return ReferenceShaping(A=A, Phi=Phi)
