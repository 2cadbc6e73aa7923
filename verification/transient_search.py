"""Counterexample search for the transient (T20c): runs of the code's own loop from the certified initial set.

The theorems take (H1) as given: the plant, the observer and the prediction stay in Omega and the actuator does
not saturate, on the way to the ultimate sets as well as inside them. No check proves that for the transient
(docs/theory.md, section 9). This search tries to refute it: it runs the closed loop exactly as the code runs it
(``ncskit.design.closed_loop.loop_rollout``, true plant, NN controller, delay lines) from the centre and the
2n axis points of the certified initial ball (radius ``scenario.initial_radius`` around x0, observer at xhat0),
each under the disturbances 0, +b_d and -b_d, for ``horizon`` seconds, and records the largest excursion

    max over samples of max( max_i |x_i - c_i| / w_i,  |u_raw| / u_max ),

with c and w the centre and half-widths of Omega. A value >= 1 is a run that leaves Omega or saturates: a real
counterexample to a premise of the theorems, and the check fails. A value < 1 refutes nothing and proves nothing
(these are samples).

``certify`` decides on the check for designs with the start-up hold (``timing.startup = "hold"``): their
start-up is modelled ((H2) holds by construction), so every sample of these runs is one the theorems speak about.
With the fill start-up the code's first T runs on the fill y(0) of the sensor line, which the theorems exclude,
and the check is not in the certificate: on the shipped pendulum that fill data drives u_raw to -16.1 > u_max = 15
at t = 6 ms from x0 = (0.06, 0), while with the hold the same search finds a largest excursion of 0.31
(docs/theory.md sections 7 and 9).
"""
from __future__ import annotations

import numpy as np

from ncskit.design.closed_loop import initial_loop_state, loop_rollout
from ncskit.design.layout import diag_layout

from .checks import Check, make_check

__all__ = ["transient_counterexample", "transient_starts"]


def transient_starts(design) -> np.ndarray:
    """The plant initial states tried: x0 and x0 +- r0 e_i (r0 the certified initial radius).

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    (2 n + 1, n) ndarray

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> transient_starts(pendulum_design()).shape
    (5, 2)
    """
    x0 = np.asarray(design.x0, float)
    r0 = float(design.scenario.initial_radius)
    eye = np.eye(design.n)
    return np.vstack([x0[None, :], x0 + r0 * eye, x0 - r0 * eye])


def transient_counterexample(design, horizon: float = 1.0) -> Check:
    """Check ``counterexample_transient`` (T20c): no sampled run from the initial set leaves Omega or saturates.

    Parameters
    ----------
    design : ncskit.design.Design
    horizon : float
        Seconds per run (at most the scenario's ``t_final``).

    Returns
    -------
    Check
        Value: the largest excursion (module docstring); passes when < 1.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> check = transient_counterexample(pendulum_design(), horizon=0.02)
    >>> check.name, check.passed   # the shipped start-up saturates at t = 6 ms
    ('counterexample_transient', False)
    """
    plant = design.plant
    lo, hi = np.asarray(plant.omega.lo, float), np.asarray(plant.omega.hi, float)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    h = design.timing.h
    N = max(1, int(round(min(horizon, design.scenario.t_final) / h)))
    t = np.arange(N) * h
    R = design.reference.vector(t, design.n)
    rollout = loop_rollout(design, N)
    lay = diag_layout(design.n)
    u_max, b = float(plant.u_max), float(plant.b_d)
    worst, where = -np.inf, ""
    # with the hold the controller sends u = 0 until the first valid sample (and settle after it)
    tm = design.timing
    control_from = tm.m_sc + tm.settle_steps if tm.startup == "hold" else 0
    for x0 in transient_starts(design):
        for d in (0.0, b, -b):
            _, G = rollout(initial_loop_state(design, x0, design.xhat0), R, np.full((1, N), d))
            G = np.asarray(G).T
            x = lay.get(G, "x")
            u_raw = lay.get(G, "u_raw")[:, 0].copy()
            u_raw[:control_from] = 0.0  # the law's value before control starts is never sent (u = 0 then)
            with np.errstate(invalid="ignore"):
                state = np.max(np.abs(x - centre) / half, axis=1)
                excursion = np.maximum(state, np.abs(u_raw) / u_max)
            excursion = np.where(np.isfinite(excursion), excursion, np.inf)
            k = int(np.argmax(excursion))
            if excursion[k] > worst:
                state_first = state[k] >= np.abs(u_raw[k]) / u_max
                if excursion[k] >= 1:
                    what = "leaves Omega" if state_first else "saturates"
                else:  # inside: name the limit it came closest to
                    what = "is closest to " + ("the boundary of Omega" if state_first else "u_max")
                worst = float(excursion[k])
                where = (f"x0 = {np.round(x0, 4).tolist()}, d = {d:+g}: at t = {t[k]:.3f} s the run {what} "
                         f"(x = {np.round(x[k], 4).tolist()}, u_raw = {u_raw[k]:.4g})")
    runs = 3 * (2 * design.n + 1)
    return make_check(
        "counterexample_transient", worst, 1.0, "<",
        f"{runs} runs of the loop from the initial set over {N * h:g} s: largest excursion {worst:.4g} of Omega "
        f"or u_max; {where}", "(T20c)", data={"runs": runs, "horizon": N * h})
