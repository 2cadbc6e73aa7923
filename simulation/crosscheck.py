"""Continuous-time cross-check: the plant integrated by CVODES between samples.

The package steps the plant with RK4 over each period h (``design.plant_step``, with
``timing.rk4_substeps`` sub-steps) while the input u(t - T) and the disturbance are held
(zero-order hold). This module integrates the same plant ODE with SUNDIALS CVODES through
``casadi.integrator`` from sample to sample (restarted at every sample, so the piecewise-constant
inputs are integrated exactly; tolerances 1e-12) and compares:

- ``one-step``: from every stepped state x_k, CVODES integrates one period with the recorded
  applied input and disturbance; ``max_k ||x_{k+1} - CVODES(x_k)||`` is the RK4 error per sample
  (an open-loop replay over the whole horizon would be meaningless: the inverted pendulum is
  open-loop unstable and amplifies any difference exponentially);
- ``closed_loop``: the whole networked loop is re-run with the design's controller step and
  exact shift-register delays, but with CVODES as the plant, so the controller reacts to the
  CVODES states (RK4 error as it propagates through the feedback).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ncskit.design.closed_loop import controller_step, initial_controller_state

__all__ = ["cvodes_plant_step", "CrossCheck", "crosscheck", "TOLERANCE"]

TOLERANCE = 1e-6
"""The largest RK4 error, against CVODES, that the cross-check accepts on the benchmark."""


def cvodes_plant_step(design, tol: float = 1e-12) -> ca.Function:
    """The plant over one period by CVODES, with u and d held.

    Parameters
    ----------
    design : Design
    tol : float
        Absolute and relative tolerance.

    Returns
    -------
    casadi.Function
        The integrator ``(x0, p = [u, d]) -> xf = x(t + h)``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> step = cvodes_plant_step(pendulum_design())
    >>> float(step(x0=[0.0, 0.0], p=[0.0, 0.0])["xf"][0])
    0.0
    """
    plant = design.plant
    x = ca.SX.sym("x", design.n)
    p = ca.SX.sym("p", 2)
    ode = plant.dynamics(x, p[0], p[1])
    return ca.integrator("ncs_cvodes_step", "cvodes", {"x": x, "p": p, "ode": ode}, 0.0, design.timing.h,
                         {"abstol": tol, "reltol": tol, "max_num_steps": 100000})


@dataclass(frozen=True)
class CrossCheck:
    """Result of the cross-check: max state differences, RK4 (package) vs CVODES.

    Parameters
    ----------
    t : (N,) array
        Sample times.
    x_rk4 : (N, n) array
        The package's states.
    x_cvodes_one_step : (N, n) array
        CVODES from every package state over one period.
    one_step_error : float
        max ||x_rk4 - x_cvodes_one_step||.
    x_cvodes_closed_loop : (N, n) array or None
        The loop re-run with CVODES as the plant.
    closed_loop_error : float or None
        Its largest difference from x_rk4.
    tolerance : float
        The acceptance level.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.networked import simulate
    >>> d = pendulum_design()
    >>> crosscheck(d, simulate(d, t_final=0.05), closed_loop=False).passed
    True
    """

    t: np.ndarray
    x_rk4: np.ndarray
    x_cvodes_one_step: np.ndarray
    one_step_error: float
    x_cvodes_closed_loop: np.ndarray | None
    closed_loop_error: float | None
    tolerance: float = TOLERANCE

    @property
    def passed(self) -> bool:
        """Every error finite and below the tolerance."""
        errs = [self.one_step_error] + ([self.closed_loop_error] if self.closed_loop_error is not None else [])
        return bool(all(np.isfinite(e) and e < self.tolerance for e in errs))

    def summary(self) -> str:
        """One line with the errors and the verdict.

        Returns
        -------
        str
        """
        cl = "" if self.closed_loop_error is None else f", closed loop {self.closed_loop_error:.3g}"
        verdict = "agrees" if self.passed else "DISAGREES"
        return (f"CVODES cross-check over {self.t[-1] + self.t[1] - self.t[0]:g} s: max ||x_rk4 - x_cvodes|| "
                f"one-step {self.one_step_error:.3g}{cl} (tolerance {self.tolerance:g}): {verdict}")


def _closed_loop_cvodes(design, traj, step) -> np.ndarray:
    """The networked loop with CVODES as the plant (same reference, disturbance, initial states)."""
    m, N = design.timing.m, traj.t.size
    ctrl = controller_step(design)
    c = initial_controller_state(design, traj.xi_hat[0])
    x = traj.x[0].copy()
    yline = np.full(m, x[0])
    uline = np.zeros(m)
    R = traj_reference(design, traj)
    out = np.empty((N, design.n))
    for k in range(N):
        out[k] = x
        y_m = yline[m - 1] if m else x[0]
        u, c_next, _ = ctrl(y_m, R[:, k], 1.0, c)
        u = float(u)
        u_app = uline[m - 1] if m else u
        x = np.array(step(x0=x, p=[u_app, traj.disturbance[k]])["xf"]).ravel()
        c = np.array(c_next).ravel()
        if m:
            yline = np.concatenate([[out[k][0]], yline[:-1]])
            uline = np.concatenate([[u], uline[:-1]])
    return out


def traj_reference(design, traj) -> np.ndarray:
    """The (n+1, N) reference rows of a run: x_d(t - T) shifted back by T, differentiated once more.

    ``Trajectory`` stores x_d(t - T) for the n state rows; the controller also needs y_d^(n).
    The reference is a sinusoid (``ReferenceSettings``), so it is rebuilt from the design unless
    the run's stored rows differ from it, in which case ``ValueError`` is raised.

    Parameters
    ----------
    design : Design
        The design whose reference the run used.
    traj : Trajectory
        The run.

    Returns
    -------
    (n+1, N) array

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.networked import simulate
    >>> d = pendulum_design()
    >>> traj_reference(d, simulate(d, t_final=0.01)).shape
    (3, 10)
    """
    n, T = design.n, design.timing.T
    R = design.reference.vector(traj.t, n)
    again = design.reference.vector(traj.t - T, n)[:n].T
    if not np.allclose(again, traj.x_delayed_ref, atol=1e-12):
        raise ValueError("closed-loop cross-check: the trajectory used a reference other than the design's; "
                         "pass reference=... to crosscheck")
    return R


def crosscheck(design, traj, closed_loop: bool = True, tol: float = 1e-12, reference=None) -> CrossCheck:
    """Compare a package trajectory with CVODES (see the module docstring).

    Parameters
    ----------
    design : Design
        The design that produced ``traj``.
    traj : Trajectory
        A run of ``design``.
    closed_loop : bool
        Also re-run the loop with CVODES as the plant (a Python loop; use short horizons).
    tol : float
        CVODES absolute and relative tolerance.
    reference : ReferenceSettings, optional
        The reference of the run, when it was not the design's.

    Returns
    -------
    CrossCheck

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.networked import simulate
    >>> d = pendulum_design()
    >>> check = crosscheck(d, simulate(d, t_final=0.02))
    >>> bool(check.closed_loop_error < check.tolerance)
    True
    """
    if traj.design_hash != design.hash:
        raise ValueError("crosscheck: the trajectory was produced by another design (hash differs)")
    step = cvodes_plant_step(design, tol)
    N = traj.t.size
    many = step.map(N - 1)
    P = np.vstack([traj.u_applied[:-1], traj.disturbance[:-1]])
    X = np.array(many(x0=traj.x[:-1].T, p=P)["xf"]).T  # CVODES(x_k) for k = 0..N-2
    x_cv = np.vstack([traj.x[:1], X])
    one_step = float(np.max(np.linalg.norm(x_cv - traj.x, axis=1)))
    x_cl, cl_err = None, None
    if closed_loop:
        if reference is not None:
            design_ref = design.with_(reference=reference.to_dict())
            x_cl = _closed_loop_cvodes(design_ref, traj, cvodes_plant_step(design_ref, tol))
        else:
            x_cl = _closed_loop_cvodes(design, traj, step)
        cl_err = float(np.max(np.linalg.norm(x_cl - traj.x, axis=1)))
    return CrossCheck(t=traj.t, x_rk4=traj.x, x_cvodes_one_step=x_cv, one_step_error=one_step,
                      x_cvodes_closed_loop=x_cl, closed_loop_error=cl_err)
