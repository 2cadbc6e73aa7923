"""The networked closed loop run through the design's CasADi rollout (shift-register delays, ZOH)."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ncskit.design.closed_loop import initial_loop_state, loop_rollout
from ncskit.design.layout import diag_layout

__all__ = ["Trajectory", "simulate", "tracking_metrics"]


@dataclass(frozen=True)
class Trajectory:
    """One simulated run. Arrays are indexed by sample k (time t_k = k h, state before step k).

    ``x_delayed_ref`` is x_d(t - T), the target of eq. (5); ``observer_error`` is
    ||xi(t_k) - xi_hat(t_k)|| = ||x(t_k - T) - xi_hat_k|| (NaN for the first m samples);
    ``prediction_error`` is ||x(t_k + T) - x_p(t_k)|| (NaN for the last m samples).
    """

    design_hash: str
    kind: str
    t: np.ndarray
    x: np.ndarray
    xi_hat: np.ndarray
    x_p: np.ndarray
    u: np.ndarray
    u_applied: np.ndarray
    y_m: np.ndarray
    y_tilde: np.ndarray
    W_norm: np.ndarray
    x_delayed_ref: np.ndarray
    disturbance: np.ndarray
    m: int
    wall_time: float

    @property
    def tracking_error(self) -> np.ndarray:
        return self.x[:, 0] - self.x_delayed_ref[:, 0]

    @property
    def observer_error(self) -> np.ndarray:
        m, N = self.m, self.t.size
        out = np.full(N, np.nan)
        out[m:] = np.linalg.norm(self.x[: N - m] - self.xi_hat[m:], axis=1)
        return out

    @property
    def prediction_error(self) -> np.ndarray:
        m, N = self.m, self.t.size
        out = np.full(N, np.nan)
        out[: N - m] = np.linalg.norm(self.x[m:] - self.x_p[: N - m], axis=1)
        return out


def simulate(design, t_final: float | None = None, x0=None, xhat0=None, disturbance=None) -> Trajectory:
    """Run the networked loop of ``design`` from ``x0`` for ``t_final`` seconds.

    Parameters
    ----------
    design : Design
    t_final : float, optional
        Defaults to ``design.scenario.t_final``.
    x0, xhat0 : array, optional
        Plant and observer initial states (defaults from the scenario).
    disturbance : array, optional
        Samples d_k (held over each period); defaults to the scenario's profile.
    """
    h, T, n = design.timing.h, design.timing.T, design.n
    t_final = design.scenario.t_final if t_final is None else float(t_final)
    if not np.isfinite(t_final) or t_final <= 0:
        raise ValueError(f"t_final = {t_final!r}: must be a positive finite time")
    N = int(round(t_final / h))
    t = np.arange(N) * h
    R = design.reference.vector(t, n)
    D = design.scenario.disturbance_samples(t) if disturbance is None else np.asarray(disturbance, dtype=float)
    if D.shape != (N,):
        raise ValueError(f"disturbance has shape {D.shape}; need ({N},) samples for t_final = {t_final}")
    if not np.all(np.isfinite(D)):
        raise ValueError("disturbance: samples must be finite (no NaN or inf)")
    state0 = initial_loop_state(design, x0, xhat0)
    start = time.perf_counter()
    _, G = loop_rollout(design, N)(state0, R, D[None, :])
    wall = time.perf_counter() - start
    lay = diag_layout(n)
    G = G.T
    return Trajectory(
        design_hash=design.hash,
        kind=design.predictor.kind,
        t=t,
        x=lay.get(G, "x"),
        xi_hat=lay.get(G, "xi_hat"),
        x_p=lay.get(G, "x_p"),
        u=lay.get(G, "u")[:, 0],
        u_applied=lay.get(G, "u_applied")[:, 0],
        y_m=lay.get(G, "y_m")[:, 0],
        y_tilde=lay.get(G, "y_tilde")[:, 0],
        W_norm=lay.get(G, "W_norm")[:, 0],
        x_delayed_ref=design.reference.vector(t - T, n)[:n].T,
        disturbance=D,
        m=design.timing.m,
        wall_time=wall,
    )


def tracking_metrics(traj: Trajectory, after: float = 10.0) -> dict:
    """Steady-state figures after ``after`` seconds: max/RMS of y - y_d(t-T), observer error, max |u|."""
    mask = traj.t >= after
    if not np.any(mask):
        raise ValueError(f"after = {after!r}: the run ends at t = {traj.t[-1]:.6g}, no samples left")
    e = traj.tracking_error[mask]
    obs = traj.observer_error[mask]
    finite = bool(np.all(np.isfinite(traj.x)))
    return {
        "max_tracking": float(np.max(np.abs(e))) if finite else float("inf"),
        "rms_tracking": float(np.sqrt(np.mean(e**2))) if finite else float("inf"),
        "max_observer": float(np.nanmax(obs)) if finite else float("inf"),
        "max_u": float(np.max(np.abs(traj.u))),
        "wall_time": traj.wall_time,
    }
