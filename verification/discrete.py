"""Discrete-time conditions for the code that runs at period h (T19): closed_loop.py's update equations."""
from __future__ import annotations

import casadi as ca
import numpy as np

from ncskit.design.model import rk4

from .checks import make_check

__all__ = ["observer_error_map", "discrete_checks"]


def observer_error_map(design) -> np.ndarray:
    """The linear part of the discrete observer's error map: e <- (R(h A_s) - h L c^T) e (T19a).

    The observer runs xi_hat <- RK4_h(model) + h L (y_m - c^T xi_hat); its linear part is the RK4 step of
    x' = A_s x. The matrix is the Jacobian of that step, built with the code's own ``rk4`` (``rk4_substeps``
    sub-steps) on a CasADi symbol, so the RK4 formula is written once.

    Parameters
    ----------
    design : ncskit.design.Design
        (Anything with ``gains.A_s``, ``gains.L``, ``gains.c``, ``timing.h`` and ``timing.rk4_substeps``.)

    Returns
    -------
    (n, n) ndarray

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> E = observer_error_map(pendulum_design())
    >>> bool(np.max(np.abs(np.linalg.eigvals(E))) < 1)
    True
    """
    g, t = design.gains, design.timing
    e = ca.SX.sym("e", g.A_s.shape[0])
    A_s = ca.DM(g.A_s)
    e_next = rk4(lambda z: ca.mtimes(A_s, z), e, t.h, t.rk4_substeps) - t.h * ca.DM(g.L) * ca.dot(ca.DM(g.c), e)
    return np.array(ca.evalf(ca.jacobian(e_next, e)))


def discrete_checks(design, asm, filt) -> list:
    """Spectral radii of the discretised observer and filter, h sigma gamma < 1, h gamma psi_f_sup^2 < 1 (T19).

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions
        (Its ``psi_sup``.)
    filt : FilterGains
        (Its ``N1``.)

    Returns
    -------
    list of Check
        ``discrete_observer_stable``, ``discrete_filter_stable``, ``discrete_leakage``, ``discrete_gradient_step``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import compute_assumptions
    >>> from ncskit.verification.filters import filter_gains
    >>> d = pendulum_design()
    >>> [(c.name, c.passed) for c in discrete_checks(d, compute_assumptions(d), filter_gains(d))]  # doctest: +NORMALIZE_WHITESPACE
    [('discrete_observer_stable', True), ('discrete_filter_stable', True), ('discrete_leakage', True),
     ('discrete_gradient_step', True)]
    """
    g = design.gains
    t = design.timing
    ad = design.adaptation
    out = []
    rho_o = float(np.max(np.abs(np.linalg.eigvals(observer_error_map(design)))))
    out.append(make_check("discrete_observer_stable", rho_o, 1.0, "<",
                          f"spectral radius of RK4_h(A_s) - h L c^T = {rho_o:.6f} (h = {t.h:g})", "(T19a)"))
    if design.n > 1:
        F = np.eye(g.A_N.shape[0]) + t.h * g.A_N                               # zeta <- zeta + h(A_N zeta + ...) (T19b)
        rho_f = float(np.max(np.abs(np.linalg.eigvals(F))))
    else:
        rho_f = 0.0
    out.append(make_check("discrete_filter_stable", rho_f, 1.0, "<",
                          f"spectral radius of I + h A_N (Euler filter) = {rho_f:.6f}", "(T19b)"))
    lk = t.h * ad.sigma * ad.gamma
    out.append(make_check("discrete_leakage", lk, 1.0, "<",
                          f"h sigma lambda_max(Gamma) = {lk:.4g}", "(T19c)"))
    psi_f = filt.N1 * asm.psi_sup
    step = t.h * ad.gamma * psi_f**2
    out.append(make_check("discrete_gradient_step", step, 1.0, "<",
                          f"h lambda_max(Gamma) sup||psi_f||^2 = {step:.4g} (psi_f_sup = {psi_f:.4g})", "(T19d)"))
    return out
