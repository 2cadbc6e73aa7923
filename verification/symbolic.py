"""CasADi expressions of the design's reference, control law and projection set, for the IPOPT searches (T18a, T20).

The searches evaluate the code's own control law at a reference phase instead of a time, so that one period of
the reference covers every time.
"""
from __future__ import annotations

import math

import casadi as ca

__all__ = ["reference_at_phase", "control_law", "projection_set_constraints"]


def reference_at_phase(design, phase) -> list:
    """(y_d, y_d', ..., y_d^(n)) at the phase omega t = ``phase`` of the reference, as expressions.

    Parameters
    ----------
    design : ncskit.design.Design
    phase : casadi.SX or float

    Returns
    -------
    list of n + 1 expressions

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> r = reference_at_phase(d, 0.0)
    >>> len(r) == d.n + 1 and float(r[1]) == d.reference.amplitude * d.reference.omega
    True
    """
    ref = design.reference
    amplitudes = ref.derivative_amplitudes(design.n)  # A omega^k, the one formula of ReferenceSettings
    return [float(amplitudes[k]) * ca.sin(phase + k * math.pi / 2) + (ref.offset if k == 0 else 0)
            for k in range(design.n + 1)]


def control_law(design, x_p, r, W):
    """The code's control law (the one in ``ncskit.design.closed_loop``) with the NN model at weights W.

    Parameters
    ----------
    design : ncskit.design.Design
    x_p : casadi.SX
        The predicted state.
    r : list of expressions
        The reference vector, as ``reference_at_phase`` returns it.
    W : casadi.SX
        The weights.

    Returns
    -------
    (u, u_raw, g_clip, f_hat, s) : tuple of casadi.SX
        The saturated and the raw input, the clipped g_hat, f_hat and the sliding variable.

    Examples
    --------
    >>> import casadi as ca
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> x_p, W, phase = ca.SX.sym("x_p", 2), ca.SX.sym("W", d.regressor_size), ca.SX.sym("phase")
    >>> u, u_raw, g_clip, f_hat, s = control_law(d, x_p, reference_at_phase(d, phase), W)
    >>> law = ca.Function("law", [x_p, W, phase], [u, u_raw])
    >>> [float(v) for v in law([0.5, 0.0], d.prior, 0.0)][0] == -d.plant_settings.u_max  # saturated far off
    True
    """
    from ncskit.design.closed_loop import _control_law
    from ncskit.design.model import NNModel

    return _control_law(design, NNModel(design, W), x_p, ca.vertcat(*r))


def projection_set_constraints(design, W) -> list:
    """Constraints ``<= 0`` that, with the box W0 +- rho, keep W in the projection set (the ball adds one).

    Parameters
    ----------
    design : ncskit.design.Design
    W : casadi.SX

    Returns
    -------
    list of casadi.SX

    Examples
    --------
    >>> import casadi as ca
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> W = ca.SX.sym("W", d.regressor_size)
    >>> [g] = projection_set_constraints(d, W)  # the ball ||W - W0||^2 - rho^2 <= 0
    >>> float(ca.Function("g", [W], [g])(d.prior)) == -d.adaptation.rho ** 2
    True
    """
    ad = design.adaptation
    if ad.projection == "ball":
        return [ca.sumsqr(W - ca.DM(design.prior)) - ad.rho**2]
    return []
