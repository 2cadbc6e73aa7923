"""Monic polynomials, companion matrices and Hurwitz checks.

Coefficient convention everywhere: ``[1, p1, ..., pn]`` means ``s^n + p1 s^(n-1) + ... + pn``
(numpy's ``poly`` order).
"""
from __future__ import annotations

import numpy as np

__all__ = [
    "poly_from_roots",
    "is_hurwitz",
    "require_hurwitz",
    "companion",
    "require_finite",
]


def require_finite(name: str, value) -> np.ndarray:
    """``value`` as a float array, or ``ValueError`` naming ``name`` if it holds NaN or inf.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : array_like
        Number or numbers to check.

    Returns
    -------
    numpy.ndarray
        ``value`` as floats.

    Examples
    --------
    >>> require_finite("timing.h", [0.001]).tolist()
    [0.001]
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError, RecursionError):
        raise ValueError(f"{name} = {_shown(value)}: must be a number or a list of numbers") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {np.asarray(value).tolist()!r}: must be finite (no NaN or inf)")
    return arr


def _shown(value, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters (a message stays one short line)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def poly_from_roots(roots) -> np.ndarray:
    """Real monic coefficients ``[1, p1, ..., pn]`` of ``prod (s - r_i)``.

    Parameters
    ----------
    roots : array_like
        The roots; complex ones must come in conjugate pairs (the imaginary residue is checked).

    Returns
    -------
    numpy.ndarray
        n + 1 real coefficients, highest power first (``[1.0]`` for no roots).

    Examples
    --------
    >>> poly_from_roots([-1.0, -2.0]).tolist()
    [1.0, 3.0, 2.0]
    """
    roots = np.atleast_1d(np.asarray(roots, dtype=complex))
    coeffs = np.poly(roots) if roots.size else np.array([1.0])
    if np.max(np.abs(np.imag(coeffs))) > 1e-9 * max(1.0, np.max(np.abs(coeffs))):
        raise ValueError(f"roots = {roots.tolist()!r}: complex roots must come in conjugate pairs")
    return np.real(coeffs).astype(float)


def is_hurwitz(coeffs, margin: float = 0.0) -> bool:
    """Whether every root of the monic polynomial has real part < -margin.

    Parameters
    ----------
    coeffs : array_like
        Monic coefficients ``[1, p1, ..., pn]``.
    margin : float
        Required distance of the roots from the imaginary axis.

    Returns
    -------
    bool

    Examples
    --------
    >>> is_hurwitz([1.0, 3.0, 2.0]), is_hurwitz([1.0, -1.0])
    (True, False)
    """
    coeffs = np.asarray(coeffs, dtype=float)
    if coeffs.size <= 1:
        return True
    return bool(np.max(np.real(np.roots(coeffs))) < -margin)


def require_hurwitz(name: str, coeffs) -> np.ndarray:
    """The coefficients of a monic Hurwitz polynomial, or ``ValueError`` naming the parameter.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    coeffs : array_like
        Monic coefficients ``[1, p1, ..., pn]``.

    Returns
    -------
    numpy.ndarray
        ``coeffs`` as floats.

    Examples
    --------
    >>> require_hurwitz("companion.poles", [1.0, 0.2, 0.01]).tolist()
    [1.0, 0.2, 0.01]
    """
    coeffs = require_finite(name, coeffs)
    if coeffs.ndim != 1 or coeffs.size == 0 or coeffs[0] != 1.0:
        raise ValueError(f"{name} = {coeffs.tolist()!r}: must be monic coefficients [1, p1, ..., pn]")
    if not is_hurwitz(coeffs):
        roots = np.roots(coeffs)
        raise ValueError(
            f"{name} = {coeffs.tolist()!r}: not Hurwitz, roots {np.round(roots, 6).tolist()!r} "
            f"include Re >= 0 (max real part {np.max(roots.real):.6g})"
        )
    return coeffs


def companion(coeffs) -> np.ndarray:
    """The companion matrix A_s of eq. (3): ones on the super-diagonal, last row ``[-a_n, ..., -a_1]``.

    Parameters
    ----------
    coeffs : array_like
        Monic coefficients ``[1, a1, ..., an]``.

    Returns
    -------
    numpy.ndarray
        n x n matrix whose characteristic polynomial is ``coeffs``.

    Examples
    --------
    >>> companion([1.0, 3.0, 2.0]).tolist()
    [[0.0, 1.0], [-2.0, -3.0]]
    """
    coeffs = np.asarray(coeffs, dtype=float)
    n = coeffs.size - 1
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -coeffs[1:][::-1]
    return A
