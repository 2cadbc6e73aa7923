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
    """Return ``value`` as a float array, or raise ``ValueError`` naming ``name`` if it has NaN/inf."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {np.asarray(value).tolist()!r}: must be finite (no NaN or inf)")
    return arr


def poly_from_roots(roots) -> np.ndarray:
    """Real monic coefficients ``[1, p1, ..., pn]`` of ``prod (s - r_i)``.

    Complex roots must come in conjugate pairs; the imaginary residue is checked.
    """
    roots = np.atleast_1d(np.asarray(roots, dtype=complex))
    coeffs = np.poly(roots) if roots.size else np.array([1.0])
    if np.max(np.abs(np.imag(coeffs))) > 1e-9 * max(1.0, np.max(np.abs(coeffs))):
        raise ValueError(f"roots = {roots.tolist()!r}: complex roots must come in conjugate pairs")
    return np.real(coeffs).astype(float)


def is_hurwitz(coeffs, margin: float = 0.0) -> bool:
    """True when every root of the monic polynomial has real part < -margin."""
    coeffs = np.asarray(coeffs, dtype=float)
    if coeffs.size <= 1:
        return True
    return bool(np.max(np.real(np.roots(coeffs))) < -margin)


def require_hurwitz(name: str, coeffs) -> np.ndarray:
    """Validate a monic Hurwitz polynomial; raise ``ValueError`` naming the parameter otherwise."""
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
    """The paper's A_s (eq. 3): ones on the super-diagonal, last row ``[-a_n, ..., -a_1]``."""
    coeffs = np.asarray(coeffs, dtype=float)
    n = coeffs.size - 1
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -coeffs[1:][::-1]
    return A
