"""The extended-state observer: the estimate xi_hat and a lumped disturbance d_hat, by pole placement.

With ``observer.disturbance = "estimate"`` the controller's observer is (S the shift matrix, b = e_n, c = e_1)::

    xi_hat <- RK4_h(x -> S x + b (H_W(x, v) + d_hat)) (xi_hat) + h L y~
    d_hat  <- d_hat + h l_d y~

Its gains come from the linearisation at the centre of Omega: A_J = S + b j0^T with j0 = dH_W0/dx there
(v = 0, W0 the prior), and (L, l_d) place the poles of the extended error matrix::

    A_e = [[A_J - L c^T, b], [-l_d c^T, 0]]

at ``observer.poles`` (``scipy.signal.place_poles`` on the transposed pair, the result's eigenvalues checked).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.signal

__all__ = ["ExtendedObserverGains", "model_jacobian", "extended_error_matrix", "place_extended_observer",
           "design_extended_observer", "PLACEMENT_TOLERANCE"]

PLACEMENT_TOLERANCE = 1e-6
"""Largest accepted distance of a placed eigenvalue (as numpy computes it) from its requested pole, relative to
max(1, |pole|): a check that the placement worked. numpy's eigenvalues of this companion-like matrix are accurate
only to about eps times their condition number, which reaches 1e8 for clustered poles (n = 3, poles -40 to -58);
tests/design/test_extended_observer.py checks the placed matrices' exact eigenvalues (arb) to 1e-8."""


@dataclass(frozen=True)
class ExtendedObserverGains:
    """The extended observer's gains and the matrices they were placed on (``design_extended_observer``).

    Parameters
    ----------
    j0 : (n,) array
        dH_W0/dx at the centre of Omega with v = 0.
    A_J : (n, n) array
        S + b j0^T, the linearised model.
    L : (n,) array
        Output injection into xi_hat.
    l_d : float
        Output injection into d_hat.
    A_e : (n+1, n+1) array
        The error matrix [[A_J - L c^T, b], [-l_d c^T, 0]].
    poles : tuple
        The requested poles (its eigenvalues).

    Examples
    --------
    >>> g = design_extended_observer_from(np.zeros(2), [-1.0, -2.0, -3.0])
    >>> np.sort(np.linalg.eigvals(g.A_e).real).round(9).tolist()
    [-3.0, -2.0, -1.0]
    """

    j0: np.ndarray
    A_J: np.ndarray
    L: np.ndarray
    l_d: float
    A_e: np.ndarray
    poles: tuple

    @property
    def n(self) -> int:
        """The plant order."""
        return self.L.size


def model_jacobian(design) -> np.ndarray:
    """j0 = dH_W0/dx at the centre of Omega with v = 0: the gradient of the prior model's f_hat there.

    Parameters
    ----------
    design : Design

    Returns
    -------
    (n,) array

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> model_jacobian(pendulum_design()).shape
    (2,)
    """
    from .model import NNModel

    x = ca.SX.sym("x", design.n)
    model = NNModel(design, ca.DM(design.prior))
    jac = ca.Function("j0", [x], [ca.jacobian(model.f_hat(x), x)])
    return np.array(jac(design.plant.omega.center)).ravel()


def extended_error_matrix(A_J, L, l_d) -> np.ndarray:
    """[[A_J - L c^T, b], [-l_d c^T, 0]] with b = e_n, c = e_1.

    Parameters
    ----------
    A_J : (n, n) array
    L : (n,) array
    l_d : float

    Returns
    -------
    (n+1, n+1) array

    Examples
    --------
    >>> extended_error_matrix(np.array([[0.0, 1.0], [0.0, 0.0]]), [3.0, 2.0], 1.0).tolist()
    [[-3.0, 1.0, 0.0], [-2.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]
    """
    A_J = np.asarray(A_J, dtype=float)
    n = A_J.shape[0]
    A_e = np.zeros((n + 1, n + 1))
    A_e[:n, :n] = A_J
    A_e[:n, 0] -= np.asarray(L, dtype=float)
    A_e[n - 1, n] = 1.0
    A_e[n, 0] = -float(l_d)
    return A_e


def place_extended_observer(A_J, poles) -> tuple[np.ndarray, float]:
    """(L, l_d) placing the eigenvalues of ``extended_error_matrix(A_J, L, l_d)`` at ``poles``.

    Parameters
    ----------
    A_J : (n, n) array
        The linearised model S + b j0^T.
    poles : sequence
        n+1 poles (Re < 0; complex ones in conjugate pairs).

    Returns
    -------
    (L, l_d) : ((n,) array, float)

    Raises
    ------
    ValueError
        When the placement fails (e.g. a pole repeated, which a single output cannot place) or the result's
        eigenvalues are off the requested poles by more than ``PLACEMENT_TOLERANCE``.

    Examples
    --------
    >>> L, l_d = place_extended_observer(np.array([[0.0, 1.0], [0.0, 0.0]]), [-1.0, -2.0, -3.0])
    >>> L.round(9).tolist(), round(l_d, 9)
    ([6.0, 11.0], 6.0)
    """
    A_J = np.asarray(A_J, dtype=float)
    n = A_J.shape[0]
    p = np.asarray(poles, dtype=complex)
    shown = np.real_if_close(p).tolist()
    if p.size != n + 1:
        raise ValueError(f"observer.poles = {shown!r}: the extended observer has n + 1 = {n + 1} poles")
    A_open = extended_error_matrix(A_J, np.zeros(n), 0.0)  # [[A_J, b], [0, 0]]
    C = np.zeros((1, n + 1))
    C[0, 0] = 1.0
    wanted = p.real if np.all(p.imag == 0) else p
    try:
        K = scipy.signal.place_poles(A_open.T, C.T, wanted).gain_matrix
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise ValueError(f"observer.poles = {shown!r}: pole placement failed ({exc})") from None
    gain = np.asarray(K, dtype=float).ravel()
    L, l_d = gain[:n].copy(), float(gain[n])
    got = np.linalg.eigvals(extended_error_matrix(A_J, L, l_d))
    off = _pole_distance(got, p)
    if not np.all(np.isfinite(gain)) or off > PLACEMENT_TOLERANCE:
        raise ValueError(f"observer.poles = {shown!r}: pole placement failed (eigenvalues "
                         f"{np.round(got, 6).tolist()!r}, off by {off:.3g} relative)")
    return L, l_d


def _pole_distance(got, wanted) -> float:
    """max over the wanted poles of |eigenvalue - pole| / max(1, |pole|), each eigenvalue used once."""
    left = list(np.asarray(got, dtype=complex))
    worst = 0.0
    for w in sorted(np.asarray(wanted, dtype=complex), key=lambda z: (z.real, z.imag)):
        i = int(np.argmin([abs(g - w) for g in left]))
        worst = max(worst, abs(left.pop(i) - w) / max(1.0, abs(w)))
    return worst


def design_extended_observer_from(j0, poles) -> ExtendedObserverGains:
    """The extended observer for the model gradient ``j0`` (A_J = S + b j0^T) and the given poles.

    Parameters
    ----------
    j0 : (n,) array
        dH/dx of the model at the linearisation point.
    poles : sequence
        The n+1 poles.

    Returns
    -------
    ExtendedObserverGains

    Examples
    --------
    >>> round(design_extended_observer_from([0.0, 0.0], [-1.0, -2.0, -3.0]).l_d, 9)
    6.0
    """
    j0 = np.asarray(j0, dtype=float).ravel()
    n = j0.size
    A_J = np.zeros((n, n))
    A_J[:-1, 1:] = np.eye(n - 1)
    A_J[-1, :] += j0
    L, l_d = place_extended_observer(A_J, poles)
    arrays = dict(j0=j0, A_J=A_J, L=L, A_e=extended_error_matrix(A_J, L, l_d))
    for v in arrays.values():
        v.setflags(write=False)
    return ExtendedObserverGains(l_d=l_d, poles=tuple(poles), **arrays)


def design_extended_observer(design) -> ExtendedObserverGains:
    """The extended observer of ``design`` (``observer.poles``, linearised at the centre of Omega).

    Parameters
    ----------
    design : Design
        With ``observer.disturbance = "estimate"``.

    Returns
    -------
    ExtendedObserverGains

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(observer={"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]})
    >>> design_extended_observer(d).L.shape
    (2,)
    """
    if not design.observer.estimates_disturbance:
        raise ValueError("observer.disturbance = 'none': the design has no extended observer")
    return design_extended_observer_from(model_jacobian(design), design.observer.poles)
