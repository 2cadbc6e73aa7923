"""The networked pendulum as an independent numpy loop, batched over plants and controllers.

The peer baselines of ``bench/peers.py`` do not run through ncskit: they run here, in a loop written from the
physics with numpy alone, so that a mistake in ncskit's loop could not flatter or hurt them unseen. The loop is
the same networked set-up as ncskit's (and ``check_against_ncskit`` shows it, by replaying ncskit's own inputs):

- plant: the inverted pendulum on a cart, ``x1' = x2``, ``x2' = s_f f(x) + s_g g(x) u_a + d``, with f and g
  scaled by ``s_f``, ``s_g`` (1 for the physical plant), integrated by one classical RK4 step of h per sample
  with u_a and d held over the sample (zero-order hold);
- delays: T = m h each way as exact shift registers of m samples; the controller at step k sees y at sample
  k - m (the line starts filled with y(0): the plant at rest before t = 0) and the plant at step k receives the
  control computed at step k - m (the line starts at 0).

Every array carries a batch axis B last: one loop run simulates B (plant, controller) pairs at once, which is
what makes the tuning searches of ``peers_lqr`` affordable.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Pendulum", "LoopRun", "run_loop", "Replay", "steady_error", "check_against_ncskit"]


@dataclass(frozen=True)
class Pendulum:
    """A batch of B inverted pendulums on a cart, with f and g scaled.

    Parameters
    ----------
    g_a, m_c : float
        Gravity and cart mass (shared by the batch).
    m, l, f_scale, g_scale : (B,) arrays
        Pole mass and half-length, and the factors s_f, s_g on f and g, one per batch member.

    Examples
    --------
    >>> p = Pendulum.batch({"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5}, [{}, {"f_scale": 1.2}])
    >>> p.size, p.rhs(np.zeros(2), np.zeros(2), np.zeros(2), 1.0)[1].tolist()
    (2, [1.0, 1.0])
    """

    g_a: float
    m_c: float
    m: np.ndarray
    l: np.ndarray
    f_scale: np.ndarray
    g_scale: np.ndarray

    @classmethod
    def batch(cls, params: dict, members: list[dict]) -> "Pendulum":
        """B pendulums from shared ``params`` and one dict of changes per member.

        Parameters
        ----------
        params : dict
            ``g_a``, ``m_c``, ``m``, ``l`` (other keys are ignored).
        members : list of dict
            Per member, any of ``m``, ``l``, ``f_scale``, ``g_scale`` (missing: params, or 1 for the scales).

        Returns
        -------
        Pendulum
        """
        if not members:
            raise ValueError("members = []: need at least one plant in the batch")
        for member in members:
            unknown = set(member) - {"m", "l", "f_scale", "g_scale"}
            if unknown:
                raise ValueError(f"members: unknown key(s) {sorted(unknown)!r}; known: m, l, f_scale, g_scale")

        def column(key, default):
            return np.array([float(member.get(key, default)) for member in members])

        return cls(float(params["g_a"]), float(params["m_c"]), column("m", params["m"]), column("l", params["l"]),
                   column("f_scale", 1.0), column("g_scale", 1.0))

    @property
    def size(self) -> int:
        """The batch size B."""
        return self.m.size

    def rhs(self, x1, x2, u, d):
        """x' = (x1', x2') for the batch.

        Parameters
        ----------
        x1, x2 : (B,) arrays
            Angle and angular rate.
        u : (B,) array
            Applied input.
        d : float or (B,) array
            Disturbance (acceleration).

        Returns
        -------
        tuple of two (B,) arrays
        """
        c, s = np.cos(x1), np.sin(x1)
        total = self.m_c + self.m
        S = self.l * (4.0 / 3.0 - self.m * c**2 / total)
        f = (self.g_a * s - self.m * self.l * x2**2 * c * s / total) / S
        g = (c / total) / S
        return x2, self.f_scale * f + self.g_scale * g * u + d

    def step(self, x1, x2, u, d, h: float):
        """One classical RK4 step of size h with u and d held.

        Parameters
        ----------
        x1, x2 : (B,) arrays
        u : (B,) array
        d : float or (B,) array
        h : float

        Returns
        -------
        tuple of two (B,) arrays
            The state after h.
        """
        a1, a2 = self.rhs(x1, x2, u, d)
        b1, b2 = self.rhs(x1 + h / 2 * a1, x2 + h / 2 * a2, u, d)
        c1, c2 = self.rhs(x1 + h / 2 * b1, x2 + h / 2 * b2, u, d)
        d1, d2 = self.rhs(x1 + h * c1, x2 + h * c2, u, d)
        return (x1 + h / 6 * (a1 + 2 * b1 + 2 * c1 + d1), x2 + h / 6 * (a2 + 2 * b2 + 2 * c2 + d2))


@dataclass(frozen=True)
class LoopRun:
    """One batched run: arrays indexed by sample k (the state before step k), batch last.

    Parameters
    ----------
    t : (N,) array
        Sample times k h.
    x : (N, 2, B) array
        Plant state.
    u : (N, B) array
        Control computed at step k.
    u_applied : (N, B) array
        Input the plant received at step k (u delayed by m samples).
    y_m : (N, B) array
        Measurement the controller saw at step k (y delayed by m samples).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    u_applied: np.ndarray
    y_m: np.ndarray


def run_loop(plant: Pendulum, controller, *, h: float, m: int, x0, disturbance) -> LoopRun:
    """The networked loop of the module docstring over ``len(disturbance)`` samples.

    Parameters
    ----------
    plant : Pendulum
        B plants.
    controller : object
        ``controller.step(k, y_m) -> u``: y_m and u are (B,) arrays; the controller keeps its own state.
    h : float
        Sample period.
    m : int
        Delay in samples, each way (>= 1).
    x0 : (2,) array
        Initial plant state of every member.
    disturbance : (N,) array
        d_k, held over sample k.

    Returns
    -------
    LoopRun

    Examples
    --------
    >>> p = Pendulum.batch({"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5}, [{}])
    >>> run = run_loop(p, Replay(np.zeros(5)), h=0.001, m=2, x0=[0.0, 0.0], disturbance=np.zeros(5))
    >>> run.x.shape, float(np.abs(run.x).max())
    ((5, 2, 1), 0.0)
    """
    if int(m) != m or m < 1:
        raise ValueError(f"m = {m!r}: the loop needs a delay of at least one sample")
    D = np.asarray(disturbance, dtype=float)
    N, B = D.size, plant.size
    x1, x2 = (np.full(B, float(v)) for v in x0)
    # ring buffers: slot k % m holds, before step k, the entry of sample k - m
    yline = np.repeat(x1[None, :], m, axis=0)
    uline = np.zeros((m, B))
    X, U, UA, YM = np.empty((N, 2, B)), np.empty((N, B)), np.empty((N, B)), np.empty((N, B))
    with np.errstate(all="ignore"):  # a diverging member turns inf/NaN; it is reported, not stopped
        for k in range(N):
            slot = k % m
            X[k, 0], X[k, 1] = x1, x2
            y_m = yline[slot].copy()
            yline[slot] = x1
            u = np.broadcast_to(np.asarray(controller.step(k, y_m), dtype=float), (B,))
            u_applied = uline[slot].copy()
            uline[slot] = u
            U[k], UA[k], YM[k] = u, u_applied, y_m
            x1, x2 = plant.step(x1, x2, u_applied, D[k], h)
    return LoopRun(t=np.arange(N) * h, x=X, u=U, u_applied=UA, y_m=YM)


class Replay:
    """A controller that plays back a recorded input sequence, whatever it measures.

    Parameters
    ----------
    u : (N,) array
        u_k for each step.

    Examples
    --------
    >>> Replay([1.0, 2.0]).step(1, np.zeros(3)).tolist()
    [2.0, 2.0, 2.0]
    """

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)

    def step(self, k: int, y_m: np.ndarray) -> np.ndarray:
        """u_k for every member."""
        return np.full(y_m.shape, self.u[k])


def steady_error(t, y, y_d_delayed, after: float) -> np.ndarray:
    """max |y - y_d(t - T)| over t >= after, per member; inf for a member that went non-finite.

    Parameters
    ----------
    t : (N,) array
        Sample times.
    y : (N,) or (N, B) array
        Output.
    y_d_delayed : (N,) array
        y_d(t - T) at the sample times.
    after : float
        Start of the window [s].

    Returns
    -------
    float or (B,) array

    Examples
    --------
    >>> t = np.arange(4.0)
    >>> steady_error(t, np.array([[9.0, 0.0], [1.0, np.nan], [-2.0, 0.0], [0.5, 0.0]]), np.zeros(4), 1.0).tolist()
    [2.0, inf]
    """
    y = np.asarray(y, dtype=float)
    mask = np.asarray(t) >= after
    if not np.any(mask):
        raise ValueError(f"after = {after!r}: the run ends at t = {t[-1]:.6g}, no samples left")
    ref = np.asarray(y_d_delayed, dtype=float)[mask]
    e = np.abs(y[mask] - (ref if y.ndim == 1 else ref[:, None]))
    worst = np.max(e, axis=0)
    finite = np.all(np.isfinite(y), axis=0)
    return np.where(finite, worst, np.inf)


def check_against_ncskit(design, traj) -> dict:
    """Replay ncskit's recorded controls through this loop and compare with ncskit's recorded run.

    Parameters
    ----------
    design : Design
        The pendulum design ``traj`` was simulated from (its plant parameters, h, T and x0 are used).
    traj : ncskit.simulation.networked.Trajectory
        A run of ``design`` (any controller: only its u and its disturbance samples are replayed).

    Returns
    -------
    dict
        ``state`` (max |x_numpy - x_ncskit| over the run), ``u_applied`` (max difference of the actuator
        lines' outputs) and ``y_m`` (of the sensor lines' outputs from sample m on: before it the line holds
        what the loop starts with, not a measurement, and a design's start-up may treat it its own way).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.networked import simulate
    >>> d = pendulum_design().with_(predictor={"kind": "true_model"})
    >>> check_against_ncskit(d, simulate(d, t_final=0.2))["state"] < 1e-12
    True
    """
    if design.plant.name != "pendulum":
        raise ValueError(f"plant.name = {design.plant.name!r}: the numpy loop models the pendulum only")
    plant = Pendulum.batch(design.plant.params, [{}])
    run = run_loop(plant, Replay(traj.u), h=design.timing.h, m=design.timing.m, x0=traj.x[0],
                   disturbance=traj.disturbance)
    return {
        "state": float(np.max(np.abs(run.x[:, :, 0] - traj.x))),
        "u_applied": float(np.max(np.abs(run.u_applied[:, 0] - traj.u_applied))),
        "y_m": float(np.max(np.abs(run.y_m[design.timing.m:, 0] - traj.y_m[design.timing.m:]))),
    }
