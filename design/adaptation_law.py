"""The adaptation laws of the weights W, one step of each, as CasADi expressions (``adaptation.law``).

Both end in the same leakage and projection around the prior W0 (``project``)::

    W <- W0 + Proj((1 - h gamma sigma) (W - W0) + s)

with the learning step s of the law:

- ``observer_error`` (the paper's): s = h gamma y~ psi_f, psi_f = C_N zeta the regressor filtered by N(s)^-1,
  whose states follow zeta <- zeta + h (A_N zeta + B_N psi^T) (explicit Euler; n = 1: psi_f = psi, no zeta);
- ``disturbance``: s = h gamma psi(xi_hat, v) d_hat_c / (1 + ||psi||^2), scaled by
  min(1, h rate_limit / |psi^T s|) (so the model changes by at most h rate_limit at the current point), where
  psi^T s = h gamma d_hat_c ||psi||^2 / (1 + ||psi||^2).

Proj is the box |W_i - W0_i| <= rho or the ball ||W - W0|| <= rho (``adaptation.projection``).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .model import regressor

__all__ = ["observer_error_step", "disturbance_step", "project"]


def observer_error_step(design, xi, v, y_tilde, zeta):
    """The learning step and the next filter states of the law ``observer_error``.

    Parameters
    ----------
    design : Design
    xi : SX column
        The estimate xi_hat at step k.
    v : SX
        The input of xi (u_{k-M}).
    y_tilde : SX
        The innovation.
    zeta : SX matrix or None
        The filter states, (n-1) x p (None when n = 1).

    Returns
    -------
    (s, zeta_next) : (SX column, SX)
        s of length p; zeta_next (n-1) x p (an empty column when n = 1).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> s, z = observer_error_step(d, ca.SX.sym("x", 2), 0.0, ca.SX.sym("e"), ca.SX.sym("z", 1, d.regressor_size))
    >>> s.shape, z.shape
    ((70, 1), (1, 70))
    """
    n, h = design.n, design.timing.h
    g, ad = design.gains, design.adaptation
    step = h * ad.gamma
    if n == 1:
        return (step * y_tilde) * regressor(design, xi, v), ca.SX(0, 1)
    # zeta <- (I + h A_N) zeta + (h B_N) psi^T, where (h B_N) psi^T = [h B_N Phi^T, (h B_N v) Phi^T];
    # s = (h gamma y~) psi_f, psi_f = C_N zeta
    A_bar, B_bar = ca.DM(np.eye(n - 1) + h * g.A_N), ca.DM(h * g.B_N)
    C_N = ca.DM(g.C_N).T
    s = ca.mtimes((step * y_tilde) * C_N, zeta).T
    phi_t = design.basis.phi(xi).T
    drive = ca.mtimes(B_bar, phi_t)
    if ad.learn == "f_and_g":
        drive = ca.horzcat(drive, ca.mtimes(B_bar * v, phi_t))
    return s, ca.mtimes(A_bar, zeta) + drive


def disturbance_step(design, xi, v, d_c):
    """The learning step of the law ``disturbance`` (with its rate limit).

    Parameters
    ----------
    design : Design
    xi : SX column
        The estimate xi_hat at step k.
    v : SX
        The input of xi (u_{k-M}).
    d_c : SX
        The clipped disturbance estimate d_hat_c.

    Returns
    -------
    SX column
        s, length p.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(observer={"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]},
    ...                             adaptation={"law": "disturbance", "gamma": 10.0})
    >>> disturbance_step(d, ca.SX.sym("x", 2), 0.0, ca.SX.sym("d")).shape
    (70, 1)
    """
    ad, h = design.adaptation, design.timing.h
    psi = regressor(design, xi, v)
    q = ca.sumsqr(psi)
    a = (h * ad.gamma) * d_c / (1 + q)  # s = a psi
    if ad.rate_limit != math.inf:
        # |psi^T s| = |a| ||psi||^2; h r / 0 = inf leaves the step unscaled
        a = a * ca.fmin(1, (h * ad.rate_limit) / ca.fabs(a * q))
    return a * psi


def project(design, W, s):
    """W0 + Proj((1 - h gamma sigma) (W - W0) + s): the leakage towards W0 and the projection.

    Parameters
    ----------
    design : Design
    W : SX column
        The weights at step k.
    s : SX column
        The law's learning step.

    Returns
    -------
    SX column
        The weights at step k + 1.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> project(d, ca.SX.sym("W", 70), ca.SX.zeros(70)).shape
    (70, 1)
    """
    ad, h = design.adaptation, design.timing.h
    W0 = ca.DM(design.prior)
    dW = (1.0 - (h * ad.gamma) * ad.sigma) * (W - W0) + s
    if ad.projection == "box":
        return W0 + ca.fmin(ca.fmax(dW, -ad.rho), ad.rho)
    return W0 + dW * (ad.rho / ca.fmax(ca.norm_2(dW), ad.rho))
