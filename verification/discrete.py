"""Discrete-time conditions for the code that runs at period h (T19): closed_loop.py's update equations."""
from __future__ import annotations


import numpy as np

from .checks import make_check

__all__ = ["rk4_matrix", "discrete_checks"]


def rk4_matrix(A: np.ndarray, h: float, q: int) -> np.ndarray:
    """The RK4 map of x' = A x over h in q sub-steps: R(hA/q)^q, R(X) = I + X + X^2/2 + X^3/6 + X^4/24."""
    n = A.shape[0]
    X = A * h / q
    R = np.eye(n) + X + X @ X / 2 + X @ X @ X / 6 + X @ X @ X @ X / 24
    return np.linalg.matrix_power(R, q)


def discrete_checks(design, asm, filt):
    """Spectral radii of the discretised observer and filter, h sigma gamma < 1, h gamma psi_f_sup^2 < 1."""
    g = design.gains
    t = design.timing
    ad = design.adaptation
    out = []
    E = rk4_matrix(g.A_s, t.h, t.rk4_substeps) - t.h * np.outer(g.L, g.c)   # xi_hat <- RK4_h(...) + h L y~ (T19a)
    rho_o = float(np.max(np.abs(np.linalg.eigvals(E))))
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
    psi_f = filt["N1"] * asm.psi_sup
    step = t.h * ad.gamma * psi_f**2
    out.append(make_check("discrete_gradient_step", step, 1.0, "<",
                          f"h lambda_max(Gamma) sup||psi_f||^2 = {step:.4g} (psi_f_sup = {psi_f:.4g})", "(T19d)"))
    return out
