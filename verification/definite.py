"""Rigorous positive definiteness of a symmetric matrix formed from floating-point data.

An SDP solver's answer, and even the numpy re-check of it, is a floating-point statement: ``max_eig(M) <= 0``
computed in double precision says nothing exact when the true maximum is within rounding of zero. The proof needs
exact statements such as "J^T P + P J - 2 nu P is negative semidefinite for this P and this nu".

``certainly_positive_definite(build, values)`` decides N(values) > 0 exactly, for the real-number matrix N that
``build`` forms from the float ``values``:

1. numpy gives approximate eigenvectors V of N (any matrix V works; good ones make step 3 sharp);
2. interval arithmetic (``ncskit.verification.interval``, outward rounding) encloses every entry of V^T N V and
   of V^T V, with every number of the formula an input of the CasADi function, so that nothing is folded in
   round-to-nearest before the enclosure;
3. Gershgorin's theorem on the enclosures: if every disc of V^T V lies in (0, inf), V is nonsingular; if every
   disc of V^T N V does, V^T N V is positive definite for every matrix in the enclosure, hence so is N
   (Sylvester's law of inertia: a congruence by a nonsingular V keeps the signs of the eigenvalues).

A ``False`` answer means "not proven" (the matrix may still be definite, within rounding of singular).
"""
from __future__ import annotations

import functools
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from .interval import IntervalFunction

__all__ = ["certainly_positive_definite", "gershgorin_lower", "min_eig_lower", "proven_positive_definite"]


def gershgorin_lower(lo: np.ndarray, hi: np.ndarray) -> float:
    """A lower bound of the smallest eigenvalue of every symmetric matrix in the interval matrix [lo, hi].

    Parameters
    ----------
    lo, hi : (n, n) ndarray
        Entrywise enclosure.

    Returns
    -------
    float
        min_i (lo_ii - sum_{j != i} max(|lo_ij|, |hi_ij|)), with the sum rounded up.

    Examples
    --------
    >>> m = gershgorin_lower(np.array([[2.0, -0.5], [-0.5, 3.0]]), np.array([[2.0, -0.5], [-0.5, 3.0]]))
    >>> bool(1.5 - 1e-15 < m <= 1.5)
    True
    """
    mag = np.maximum(np.abs(lo), np.abs(hi))
    n = lo.shape[0]
    out = np.inf
    for i in range(n):
        off = 0.0
        for j in range(n):
            if j != i:
                off = float(np.nextafter(off + mag[i, j], np.inf)) if mag[i, j] else off
        out = min(out, float(np.nextafter(lo[i, i] - off, -np.inf)) if off else float(lo[i, i]))
    return out


@functools.lru_cache(maxsize=64)
def _congruence(build: Callable, shapes: tuple, n: int):
    syms = [ca.SX.sym(f"a{k}", *s) for k, s in enumerate(shapes)]
    V = ca.SX.sym("V", n, n)
    N = build(*syms)
    W = ca.mtimes([V.T, N, V])
    return (ca.Function("N", syms, [N]), IntervalFunction(ca.Function("VtNV", syms + [V], [W])),
            IntervalFunction(ca.Function("VtV", [V], [ca.mtimes(V.T, V)])))


def _point(x) -> tuple:
    a = np.asarray(x, float).reshape(1, -1, order="F")
    return a, a


def certainly_positive_definite(build: Callable, values: Sequence) -> bool:
    """Whether the matrix ``build(*values)`` is positive definite, proven in interval arithmetic.

    Parameters
    ----------
    build : callable
        ``build(*symbols) -> casadi.SX`` square matrix, written with CasADi operations; the same callable
        object is cached, so pass a module-level function rather than a new lambda per call when calling often.
    values : sequence of array_like
        The floats of each argument (scalars or matrices).

    Returns
    -------
    bool
        True when definiteness is proven; False when it is not (including when it is false).

    Examples
    --------
    >>> import casadi as ca
    >>> def shifted(A, c):
    ...     return A - c * ca.SX.eye(2)
    >>> A = np.array([[2.0, 1.0], [1.0, 2.0]])   # eigenvalues 1 and 3
    >>> certainly_positive_definite(shifted, [A, 0.999]), certainly_positive_definite(shifted, [A, 1.001])
    (True, False)
    """
    vals = [np.asarray(v, float) for v in values]
    shapes = tuple(v.shape if v.ndim == 2 else (v.size, 1) for v in vals)
    fN, fW, fV = _congruence(build, shapes, _size(build, shapes))
    N0 = np.array(fN(*[v.reshape(s, order="F") for v, s in zip(vals, shapes)]))
    if not np.all(np.isfinite(N0)):
        return False
    _, V = np.linalg.eigh(0.5 * (N0 + N0.T))
    n = N0.shape[0]
    G = fV(_point(V))[0]
    if gershgorin_lower(G.lo.reshape(n, n, order="F"), G.hi.reshape(n, n, order="F")) <= 0:
        return False
    W = fW(*[_point(v) for v in vals], _point(V))[0]
    return gershgorin_lower(W.lo.reshape(n, n, order="F"), W.hi.reshape(n, n, order="F")) > 0


@functools.lru_cache(maxsize=64)
def _size(build: Callable, shapes: tuple) -> int:
    syms = [ca.SX.sym(f"a{k}", *s) for k, s in enumerate(shapes)]
    N = build(*syms)
    if N.size1() != N.size2():
        raise ValueError(f"build: returns a {N.size1()}x{N.size2()} matrix; it must be square")
    return N.size1()


def _identity(M):
    return M


def proven_positive_definite(M) -> bool:
    """Whether the symmetric float matrix M is positive definite, proven (``certainly_positive_definite``).

    Parameters
    ----------
    M : (n, n) array_like
        Symmetric (the upper and lower triangles are both used as given).

    Returns
    -------
    bool

    Examples
    --------
    >>> proven_positive_definite(np.diag([1.0, 1e-300])), proven_positive_definite(np.diag([1.0, 0.0]))
    (True, False)
    """
    return certainly_positive_definite(_identity, [np.asarray(M, float)])


def _shifted(P, m):
    return P - m * ca.SX.eye(P.size1())


def min_eig_lower(P) -> float:
    """A proven lower bound of the smallest eigenvalue of the symmetric float matrix P (0.0 if none is proven).

    Parameters
    ----------
    P : (n, n) array_like

    Returns
    -------
    float
        m with P - m I proven positive definite, m slightly below numpy's smallest eigenvalue; 0.0 when P is
        not proven positive definite.

    Examples
    --------
    >>> m = min_eig_lower(np.diag([2.0, 5.0]))
    >>> bool(0 < m < 2.0 and 2.0 - m < 1e-8)
    True
    """
    P = np.asarray(P, float)
    lam = float(np.linalg.eigvalsh(0.5 * (P + P.T))[0])
    for shrink in (1e-12, 1e-9, 1e-6):
        m = lam - shrink * max(abs(lam), 1.0)
        if m > 0 and certainly_positive_definite(_shifted, [P, m]):
            return m
    return 0.0
