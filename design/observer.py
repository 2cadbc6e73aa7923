"""Observer design: the gain L, A_o = A_s - L c^T, the vector b0 and the filter N(s)^-1 (docs/theory.md)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .polynomials import companion, poly_from_roots, require_finite, require_hurwitz

__all__ = ["ObserverGains", "design_observer", "observer_gain", "b0_vector", "filter_realization", "observability",
           "markov_parameters"]


@dataclass(frozen=True)
class ObserverGains:
    """Everything the observer needs, derived from A_s, N(s) and alpha0 (built by ``design_observer``).

    Parameters
    ----------
    A_s, b, c : arrays
        Eq. (3): the companion matrix, the input vector e_n and the output vector e_1.
    L : (n,) array
        Output-injection gain; ``det(sI - A_o) = N(s) (s + alpha0)``.
    A_o : (n, n) array
        ``A_s - L c^T``.
    b0 : (n,) array
        Unique vector with ``c^T (sI - A_o)^-1 b0 = N(s) / det(sI - A_o)`` (Lemma 1).
    N : (n,) array
        Monic coefficients of N(s) (degree n-1).
    observer_poly : (n + 1,) array
        Monic coefficients of det(sI - A_o) = N(s) (s + alpha0).
    A_N, B_N, C_N : arrays
        Controllable-canonical realisation of ``1/N(s)`` (empty when n = 1).

    Examples
    --------
    >>> g = design_observer([1.0, 0.2, 0.01], [-100.0], 200.0)
    >>> np.allclose(np.poly(g.A_o), g.observer_poly)
    True
    """

    A_s: np.ndarray
    b: np.ndarray
    c: np.ndarray
    L: np.ndarray
    A_o: np.ndarray
    b0: np.ndarray
    N: np.ndarray
    observer_poly: np.ndarray
    A_N: np.ndarray
    B_N: np.ndarray
    C_N: np.ndarray

    @property
    def n(self) -> int:
        """The plant order."""
        return self.A_s.shape[0]

    def transfer(self, s: complex, vector: np.ndarray | None = None) -> complex:
        """``c^T (sI - A_o)^-1 v`` at complex s.

        Parameters
        ----------
        s : complex
            Point of the complex plane (not an eigenvalue of A_o).
        vector : (n,) array, optional
            The input vector v (default b0).

        Returns
        -------
        complex
        """
        v = self.b0 if vector is None else vector
        return complex(self.c @ np.linalg.solve(s * np.eye(self.n) - self.A_o, v))


def observability(A: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The observability matrix [c^T; c^T A; ...; c^T A^(n-1)].

    Parameters
    ----------
    A : (n, n) array
        State matrix.
    c : (n,) array
        Output vector.

    Returns
    -------
    (n, n) array

    Examples
    --------
    >>> observability(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([1.0, 0.0])).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    rows = [c]
    for _ in range(A.shape[0] - 1):
        rows.append(rows[-1] @ A)
    return np.array(rows)


def observer_gain(A_s: np.ndarray, c: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Ackermann's formula for the dual: ``L = p(A_s) O^-1 e_n``, so that ``det(sI - A_s + L c^T) = p``.

    Parameters
    ----------
    A_s : (n, n) array
        State matrix.
    c : (n,) array
        Output vector ((A_s, c) observable).
    poly : (n + 1,) array
        Monic coefficients of the wanted characteristic polynomial p.

    Returns
    -------
    (n,) array
        The gain L.

    Examples
    --------
    >>> A = np.array([[0.0, 1.0], [0.0, 0.0]])
    >>> observer_gain(A, np.array([1.0, 0.0]), [1.0, 3.0, 2.0]).tolist()
    [3.0, 2.0]
    """
    n = A_s.shape[0]
    p_of_A = np.zeros((n, n))
    for coef in poly:
        p_of_A = p_of_A @ A_s + coef * np.eye(n)
    e_n = np.zeros(n)
    e_n[-1] = 1.0
    return p_of_A @ np.linalg.solve(observability(A_s, c), e_n)


def markov_parameters(num: np.ndarray, den: np.ndarray, count: int) -> np.ndarray:
    """The first Markov parameters m_k of the strictly proper ``num/den = sum_k m_k s^-(k+1)``.

    Parameters
    ----------
    num : array_like
        Numerator coefficients, highest power first (degree below that of ``den``).
    den : array_like
        Monic denominator coefficients.
    count : int
        How many parameters.

    Returns
    -------
    numpy.ndarray
        m_0, ..., m_{count-1}.

    Examples
    --------
    >>> markov_parameters([1.0], [1.0, 2.0], 3).tolist()
    [1.0, -2.0, 4.0]
    """
    den = np.asarray(den, dtype=float)
    n = den.size - 1
    num = np.concatenate([np.zeros(n - np.asarray(num).size), np.asarray(num, dtype=float)])
    # long division of num(s) * s^0 by den(s): m_k from the recursion m_k = num_{k} - sum den_j m_{k-j}
    m = np.zeros(count)
    for k in range(count):
        acc = num[k] if k < n else 0.0
        for j in range(1, min(k, n) + 1):
            acc -= den[j] * m[k - j]
        m[k] = acc
    return m


def b0_vector(A_o: np.ndarray, c: np.ndarray, N: np.ndarray, D: np.ndarray) -> np.ndarray:
    """The vector b0 of Lemma 1: ``c^T A_o^k b0 = m_k`` (k < n) for the Markov parameters m_k of ``N/D``.

    Parameters
    ----------
    A_o : (n, n) array
        Observer matrix A_s - L c^T.
    c : (n,) array
        Output vector.
    N : array_like
        Monic numerator N(s) (degree n-1).
    D : array_like
        Monic denominator det(sI - A_o) (degree n).

    Returns
    -------
    (n,) array
        b0, unique because (A_o, c) is observable.

    Examples
    --------
    >>> g = design_observer([1.0, 0.2, 0.01], [-100.0], 200.0)
    >>> np.allclose(b0_vector(g.A_o, g.c, g.N, g.observer_poly), g.b0)
    True
    """
    n = A_o.shape[0]
    return np.linalg.solve(observability(A_o, c), markov_parameters(N, D, n))


def filter_realization(N: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The controllable-canonical realisation (A, B, C) of ``1/N(s)``.

    Parameters
    ----------
    N : (r + 1,) array
        Monic coefficients of N(s); r = 0 gives empty matrices.

    Returns
    -------
    (A, B, C) : arrays
        r x r companion matrix, B = e_r and C = e_1, with ``C (sI - A)^-1 B = 1/N(s)``.

    Examples
    --------
    >>> A, B, C = filter_realization(np.array([1.0, 100.0]))
    >>> A.tolist(), B.tolist(), C.tolist()
    ([[-100.0]], [1.0], [1.0])
    """
    r = N.size - 1
    if r == 0:
        return np.zeros((0, 0)), np.zeros((0,)), np.zeros((0,))
    A = companion(N)
    B = np.zeros(r)
    B[-1] = 1.0
    C = np.zeros(r)
    C[0] = 1.0
    return A, B, C


def design_observer(companion_poly, filter_roots, alpha0: float) -> ObserverGains:
    """Observer gains from A_s's polynomial, the roots of N(s) and alpha0.

    Parameters
    ----------
    companion_poly : array
        Monic Hurwitz coefficients of ``s^n + a1 s^(n-1) + ... + an`` (defines A_s).
    filter_roots : array
        The n-1 roots of N(s) (Re < 0).
    alpha0 : float
        The extra observer pole is ``-alpha0`` (alpha0 > 0).

    Returns
    -------
    ObserverGains

    Examples
    --------
    >>> g = design_observer([1.0, 0.2, 0.01], [-100.0], 200.0)
    >>> np.round(np.sort(np.linalg.eigvals(g.A_o).real), 6).tolist()
    [-200.0, -100.0]
    """
    companion_poly = require_hurwitz("companion.poles (A_s)", companion_poly)
    n = companion_poly.size - 1
    roots = np.atleast_1d(np.asarray(filter_roots, dtype=complex))
    require_finite("observer.filter_roots", np.abs(roots) if roots.size else np.zeros(0))
    if roots.size != n - 1:
        raise ValueError(f"observer.filter_roots = {np.real_if_close(roots).tolist()!r}: N(s) must have degree n-1 = {n - 1}")
    N = poly_from_roots(roots)
    require_hurwitz("observer.filter_roots (N(s))", N)
    alpha0 = float(require_finite("observer.alpha0", alpha0))
    if alpha0 <= 0:
        raise ValueError(f"observer.alpha0 = {alpha0!r}: the observer pole -alpha0 must be in the open left half-plane")
    D = np.polymul(N, [1.0, alpha0])
    A_s = companion(companion_poly)
    b = np.zeros(n)
    b[-1] = 1.0
    c = np.zeros(n)
    c[0] = 1.0
    L = observer_gain(A_s, c, D)
    A_o = A_s - np.outer(L, c)
    b0 = b0_vector(A_o, c, N, D)
    A_N, B_N, C_N = filter_realization(N)
    arrays = dict(A_s=A_s, b=b, c=c, L=L, A_o=A_o, b0=b0, N=N, observer_poly=D, A_N=A_N, B_N=B_N, C_N=C_N)
    for v in arrays.values():
        v.setflags(write=False)
    return ObserverGains(**arrays)
