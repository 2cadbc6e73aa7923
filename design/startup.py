"""The controller's start-up: hold until the first measurement, settle, then control (``timing.startup``).

With ``startup = "hold"`` the controller state has a flag ``started`` (0 until a valid measurement arrives) and,
with ``timing.settle > 0``, a counter ``age`` (steps since the first valid measurement, saturating at
N_s + 1, N_s = settle/h: one more than N_s so that the step control starts, age = N_s, is told apart from the
later ones). At step k, with valid_k::

    first      = not started and valid            the first measurement: xi_hat_1 <- y_m in this call
    started'   = started or valid                 the step runs the observer from here on
    control_on = started' and age >= N_s          u is computed (else u = 0) and W learns
    first_on   = control_on and age == N_s        (first, when N_s = 0): the step control starts
    age       <- min(age + 1, N_s + 1) if started' else age

While not started' the state is unchanged except the input buffer, which shifts in u = 0.
``startup = "fill"`` has none of this: every step is a started, controlling step (the paper's controller).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["StartupFlags", "startup_flags", "estimate_at_start"]


@dataclass(frozen=True)
class StartupFlags:
    """The start-up flags of one controller step (symbolic CasADi expressions), or None with ``"fill"``.

    Parameters
    ----------
    first : SX or None
        1 at the first valid measurement.
    started : SX or None
        1 when the step runs the observer (started before, or valid now).
    control_on : SX or None
        1 when the step controls and learns.
    first_on : SX or None
        1 at the step control starts.
    next_fields : dict
        The next values of the fields ``started`` and ``age`` (those the layout has).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> startup_flags(pendulum_design(), {}, ca.SX.sym("valid")).control_on is None
    True
    """

    first: object
    started: object
    control_on: object
    first_on: object
    next_fields: dict

    @property
    def hold(self) -> bool:
        """The design holds until the first measurement (``startup = "hold"``)."""
        return self.started is not None


def startup_flags(design, fields: dict, valid) -> StartupFlags:
    """The flags of the module docstring for one step.

    Parameters
    ----------
    design : Design
    fields : dict
        The controller-state fields at step k, name -> SX (``started`` and, with a settling time, ``age``).
    valid : SX
        The step's validity flag (> 0.5: a measurement arrived).

    Returns
    -------
    StartupFlags
        All None (and no fields) with ``startup = "fill"``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(timing={"startup": "hold"})
    >>> flags = startup_flags(d, {"started": ca.SX(0)}, ca.SX(1))
    >>> float(ca.evalf(flags.started)), sorted(flags.next_fields)
    (1.0, ['started'])
    """
    if design.timing.startup != "hold":
        return StartupFlags(None, None, None, None, {})
    was = fields["started"] > 0.5
    now = valid > 0.5
    first = ca.logic_and(ca.logic_not(was), now)
    started = ca.logic_or(was, now)
    settle = design.timing.settle_steps
    if settle == 0:
        return StartupFlags(first, started, started, first, {"started": started})
    age = fields["age"]
    control_on = ca.logic_and(started, age >= settle - 0.5)
    first_on = ca.logic_and(control_on, age < settle + 0.5)
    age_next = ca.if_else(started, ca.fmin(age + 1, settle + 1), age)
    return StartupFlags(first, started, control_on, first_on, {"started": started, "age": age_next})


def estimate_at_start(design, x0) -> np.ndarray:
    """The estimate xi_hat(t0) at the first step that runs on a true measurement, for the plant's start x(0) = x0.

    With ``"hold"`` that step is the first valid one, t0 = T_sc, and it sets xi_hat_1 <- y_m = x1(0): the estimate
    is (x0_1, xhat0_2, ..., xhat0_n), and the error e(t0) = x(0) - xi_hat(t0) has e_1 = 0 exactly (hypothesis
    (H2) of docs/theory.md holds by construction). With ``"fill"`` the controller runs from t = 0 on the fill
    y(0) of the sensor line, so at t0 = T_sc the estimate is not xhat0; the theorems take it to be xhat0, which is
    (H2) as an assumption (docs/theory.md §0).

    Parameters
    ----------
    design : Design
    x0 : (n,) array_like
        The plant's initial state.

    Returns
    -------
    (n,) ndarray

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(timing={"startup": "hold"}, scenario={"xhat0": [0.3, 0.2]})
    >>> estimate_at_start(d, [0.05, 0.0]).tolist()
    [0.05, 0.2]
    """
    x0 = np.asarray(x0, float)
    xhat = np.array(design.xhat0, float)
    if design.timing.startup == "hold":
        xhat[0] = x0[0]
    return xhat
