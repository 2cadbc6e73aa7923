"""The textbook peer: discrete LQR + Luenberger observer with a disturbance state + exact linear prediction.

Everything here uses only the NOMINAL pendulum (the design's plant as given, m = 0.1 and l = 0.5 for the shipped
file), linearised at the upright rest x = 0: ``x' = A x + b_n (u + d / b_n)`` with ``b_n = [0, b]``. Period h,
delay T = m h each way; at step k the controller has y_m = y(t_k - T) and the inputs it sent.

- **Observer** (of xi = x(t - T) and an input disturbance d, held constant in the model): the discretised
  (zero-order hold) augmented model ``z = (x1, x2, d)``, ``z_{k+1} = A_z z_k + B_z u_{k-2m} + L (y_m - z1)``,
  u_{k-2m} being the input the plant received at t_k - T. L by ``control.place`` so that the eigenvalues of
  A_z - L C are ``exp(p h)`` for the continuous poles p = -200 (1, 1.2, 1.4).
- **Prediction** of x(t_k + T), exact for the linear model: the estimate carried over the 2m samples of stored
  inputs u_{k-2m}, ..., u_{k-1}, with the disturbance estimate held: ``z_p = A_z^{2m} z_k + sum_j
  A_z^{2m-1-j} B_z u_{k-2m+j}`` (a Smith-type predictor written out as its exact discrete sum).
- **Control**: ``u_k = sat(u_ff - K (x_p - x_d(t_k)) - d_hat / b)``, K from ``control.dlqr`` on the delay-free
  discrete nominal model with Q = diag(q1, q2), R = 1, and u_ff = (y_d'' - A_2 x_d) / b the nominal linear model's
  input for the reference (x_p = x(t_k + T) aims at x_d(t_k), as the ncskit controller's does).
- **Tuning** (``tune``): (q1, q2) minimise the worst tracking error over the nominal plant with f and g scaled
  by every combination of 1 - s, 1, 1 + s (never over a test plant), by a coarse log grid and then finer ones
  around the best point, each evaluated in one batched run of ``peers_plant``. ``bench/peers.py`` tunes at T = 50 ms
  and keeps the gains at the other delays: at T = 200 ms no Q of the search box keeps every
  plant of the +-20 % set bounded, so a per-delay tuning would have nothing to choose from.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product

import casadi as ca
import control
import numpy as np

from peers_plant import Pendulum, run_loop, steady_error

__all__ = ["OBSERVER_POLES", "SmithModel", "smith_model", "lqr_gain", "DelayedObserver", "SmithLQR", "Tuning",
           "SEARCH_BOX", "scalings", "tune", "run_lqr", "bench_disturbance"]

OBSERVER_POLES = (-200.0, -240.0, -280.0)
"""Continuous-time observer poles, -200 (1, 1.2, 1.4) [1/s]."""


@dataclass(frozen=True)
class SmithModel:
    """The nominal linear pieces shared by every gain K: linearisation, observer and predictor.

    Parameters
    ----------
    h : float
        Sample period.
    m : int
        Delay in samples, each way.
    A : (2, 2) array
        Continuous nominal linearisation at x = 0.
    b : float
        Its input gain g(0).
    Ad, Bd : (2, 2), (2,) arrays
        The delay-free discretised (zero-order hold) model, for the LQR.
    Az, Bz : (3, 3), (3,) arrays
        The discretised model augmented with the held disturbance state.
    L : (3,) array
        Observer gain.
    P, G : (3, 3), (3, 2m) arrays
        Predictor: z_p = P z_k + G [u_{k-2m}, ..., u_{k-1}].
    u_max : float
        Actuator saturation.
    """

    h: float
    m: int
    A: np.ndarray = field(repr=False)
    b: float
    Ad: np.ndarray = field(repr=False)
    Bd: np.ndarray = field(repr=False)
    Az: np.ndarray = field(repr=False)
    Bz: np.ndarray = field(repr=False)
    L: np.ndarray = field(repr=False)
    P: np.ndarray = field(repr=False)
    G: np.ndarray = field(repr=False)
    u_max: float

    def feedforward(self, R: np.ndarray) -> np.ndarray:
        """u_ff = (y_d'' - A_2 x_d) / b for reference vectors R = (y_d, y_d', y_d'') (columns).

        Parameters
        ----------
        R : (3, N) array

        Returns
        -------
        (N,) array
        """
        return (R[2] - self.A[1] @ R[:2]) / self.b


def nominal_linearisation(design) -> tuple[np.ndarray, float]:
    """(A, b) of ``x' = A x + [0, b] u`` at x = 0, u = 0, from the design plant's own CasADi f and g.

    Parameters
    ----------
    design : Design

    Returns
    -------
    (A, b)

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> A, b = nominal_linearisation(pendulum_design())
    >>> round(float(A[1, 0]), 3), round(b, 4)
    (15.776, 1.4634)
    """
    plant = design.plant
    if plant.n != 2:
        raise ValueError(f"plant.n = {plant.n}: the LQR peer is written for second-order plants")
    x = plant.symbols()
    zero = np.zeros(2)
    jac_f = np.array(ca.Function("jf", [x], [ca.jacobian(plant.f(x), x)])(zero)).ravel()
    b = float(plant.g_function()(zero))
    return np.array([[0.0, 1.0], jac_f]), b


def smith_model(design, T: float) -> SmithModel:
    """Observer and predictor of the module docstring for ``design``'s nominal plant at delay T.

    Parameters
    ----------
    design : Design
        Its plant is the nominal model; its timing gives h.
    T : float
        Delay each way (a multiple of h).

    Returns
    -------
    SmithModel

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> sm = smith_model(pendulum_design(), 0.05)
    >>> sm.G.shape, np.allclose(np.sort(np.linalg.eigvals(sm.Az - np.outer(sm.L, [1, 0, 0])).real),
    ...                          np.sort(np.exp(np.array(OBSERVER_POLES) * 0.001)))
    ((3, 100), True)
    """
    h = design.timing.h
    m = int(round(T / h))
    if m < 1 or abs(m * h - T) > 1e-12:
        raise ValueError(f"T = {T!r}: must be a positive multiple of h = {h}")
    A, b = nominal_linearisation(design)
    # augmented continuous model (x1, x2, d): d enters the second row and is held constant
    Ac = np.zeros((3, 3))
    Ac[:2, :2] = A
    Ac[1, 2] = 1.0
    Bc = np.array([[0.0], [b], [0.0]])
    aug = control.c2d(control.ss(Ac, Bc, np.eye(3), 0), h, method="zoh")
    Az, Bz = np.asarray(aug.A), np.asarray(aug.B).ravel()
    plain = control.c2d(control.ss(A, Bc[:2], np.eye(2), 0), h, method="zoh")
    C = np.array([[1.0, 0.0, 0.0]])
    L = np.asarray(control.place(Az.T, C.T, np.exp(np.array(OBSERVER_POLES) * h))).T.ravel()
    # G column j: A_z^(2m-1-j) B_z, the effect on z(t_k + T) of the stored input u_{k-2m+j}
    G = np.empty((3, 2 * m))
    col = Bz.copy()
    for j in reversed(range(2 * m)):
        G[:, j] = col
        col = Az @ col
    P = np.linalg.matrix_power(Az, 2 * m)
    return SmithModel(h=h, m=m, A=A, b=b, Ad=np.asarray(plain.A), Bd=np.asarray(plain.B).ravel(), Az=Az, Bz=Bz,
                      L=L, P=P, G=G, u_max=design.plant.u_max)


def lqr_gain(model: SmithModel, q1: float, q2: float) -> np.ndarray:
    """K of ``control.dlqr`` on the delay-free discrete nominal model, Q = diag(q1, q2), R = 1.

    Parameters
    ----------
    model : SmithModel
    q1, q2 : float
        State weights (> 0).

    Returns
    -------
    (2,) array

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> K = lqr_gain(smith_model(pendulum_design(), 0.05), 1e4, 100.0)
    >>> bool(np.all(np.abs(np.linalg.eigvals(smith_model(pendulum_design(), 0.05).Ad
    ...      - np.outer(smith_model(pendulum_design(), 0.05).Bd, K))) < 1))
    True
    """
    if not (q1 > 0 and q2 > 0):
        raise ValueError(f"Q = diag({q1!r}, {q2!r}): weights must be > 0")
    K, _, _ = control.dlqr(model.Ad, model.Bd[:, None], np.diag([q1, q2]), np.eye(1))
    return np.asarray(K).ravel()


class DelayedObserver:
    """The observer of the module docstring for a batch of B loops, with the inputs it has sent.

    Parameters
    ----------
    model : SmithModel
    steps : int
        Steps of the run (the length of the input record).
    size : int
        Batch size B.
    xhat0 : (2,) array
        Initial estimate of xi (the disturbance estimate starts at 0).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> obs = DelayedObserver(smith_model(pendulum_design(), 0.05), 10, 2, [0.1, 0.0])
    >>> obs.z[:, 0].tolist(), obs.stored(0).shape
    ([0.1, 0.0, 0.0], (100, 2))
    """

    def __init__(self, model: SmithModel, steps: int, size: int, xhat0):
        self.model = model
        self.z = np.zeros((3, size))
        self.z[:2] = np.asarray(xhat0, dtype=float)[:, None]
        # every input sent, after 2m zeros (the buffer at rest): entries k .. k+2m-1 are u_{k-2m} .. u_{k-1}
        self.sent = np.zeros((steps + 2 * model.m, size))

    def stored(self, k: int) -> np.ndarray:
        """[u_{k-2m}, ..., u_{k-1}] at step k, (2m, B).

        Parameters
        ----------
        k : int

        Returns
        -------
        (2m, B) array
        """
        return self.sent[k:k + 2 * self.model.m]

    def predict(self, k: int) -> np.ndarray:
        """z_p = P z_k + G [u_{k-2m}, ..., u_{k-1}]: the linear model's (x(t_k + T), d_hat), (3, B).

        Parameters
        ----------
        k : int

        Returns
        -------
        (3, B) array
        """
        return self.model.P @ self.z + self.model.G @ self.stored(k)

    def update(self, k: int, y_m: np.ndarray, u: np.ndarray) -> None:
        """Step k of the observer with y_m = y(t_k - T), and record the control u_k just sent.

        Parameters
        ----------
        k : int
        y_m, u : (B,) arrays
        """
        sm = self.model
        v = self.sent[k]  # u_{k-2m}: the input the plant received at t_k - T
        self.z = sm.Az @ self.z + np.outer(sm.Bz, v) + np.outer(sm.L, y_m - self.z[0])
        self.sent[k + 2 * sm.m] = u


class SmithLQR:
    """The controller of the module docstring for a batch of gains (``step`` for ``peers_plant.run_loop``).

    Parameters
    ----------
    model : SmithModel
    K : (B, 2) array
        One LQR gain per batch member.
    R : (3, N) array
        Reference vectors (y_d, y_d', y_d'') at the sample times.
    xhat0 : (2,) array
        Initial estimate of xi (the disturbance estimate starts at 0).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> sm = smith_model(pendulum_design(), 0.05)
    >>> ctl = SmithLQR(sm, np.zeros((1, 2)), np.zeros((3, 10)), [0.0, 0.0])
    >>> ctl.step(0, np.zeros(1)).tolist()
    [0.0]
    """

    def __init__(self, model: SmithModel, K, R, xhat0):
        self.model = model
        self.K = np.atleast_2d(np.asarray(K, dtype=float))
        self.R = np.asarray(R, dtype=float)
        self.u_ff = model.feedforward(self.R)
        self.observer = DelayedObserver(model, self.R.shape[1], self.K.shape[0], xhat0)

    def step(self, k: int, y_m: np.ndarray) -> np.ndarray:
        """u_k from y_m = y(t_k - T); updates the estimate and stores u_k.

        Parameters
        ----------
        k : int
            Step index.
        y_m : (B,) array
            Delayed measurement.

        Returns
        -------
        (B,) array
        """
        sm = self.model
        z_p = self.observer.predict(k)
        e1, e2 = z_p[0] - self.R[0, k], z_p[1] - self.R[1, k]
        u_raw = self.u_ff[k] - self.K[:, 0] * e1 - self.K[:, 1] * e2 - z_p[2] / sm.b
        u = np.clip(u_raw, -sm.u_max, sm.u_max)
        self.observer.update(k, y_m, u)
        return u


@dataclass(frozen=True)
class Tuning:
    """The result of ``tune``.

    Parameters
    ----------
    T : float
        Delay the gains were tuned for.
    spread : float
        The scalings of f and g were 1 - spread, 1, 1 + spread.
    q1, q2 : float
        The chosen Q = diag(q1, q2) (R = 1).
    K : (2,) array
        Its LQR gain.
    objective : float
        Its worst tracking error over the scalings.
    evaluated : tuple of (q1, q2, objective)
        Every grid point evaluated, in order.
    """

    T: float
    spread: float
    q1: float
    q2: float
    K: np.ndarray = field(repr=False)
    objective: float
    evaluated: tuple = field(repr=False)


SEARCH_BOX = ((1.0, -3.0), (7.0, 5.0))
"""(log10 q1, log10 q2) lower and upper corners of the box ``tune`` searches."""


def scalings(spread: float) -> list[dict]:
    """The tuning plants: f and g scaled by each combination of 1 - spread, 1, 1 + spread.

    Parameters
    ----------
    spread : float
        In [0, 1).

    Returns
    -------
    list of dict
        ``{"f_scale": s_f, "g_scale": s_g}`` for ``peers_plant.Pendulum.batch``.

    Examples
    --------
    >>> len(scalings(0.2)), scalings(0.2)[0]
    (9, {'f_scale': 0.8, 'g_scale': 0.8})
    """
    if not 0 <= spread < 1:
        raise ValueError(f"spread = {spread!r}: must be in [0, 1)")
    levels = (1 - spread, 1.0, 1 + spread)
    return [{"f_scale": sf, "g_scale": sg} for sf, sg in product(levels, levels)]


def run_lqr(design, model: SmithModel, gains, members: list[dict], t_final: float):
    """One batched loop run: every gain on every plant member (gain-major), the bench scenario of ``design``.

    Parameters
    ----------
    design : Design
        Gives the nominal plant parameters, x0, xhat0, the reference and the disturbance (``sine`` only).
    model : SmithModel
    gains : (C, 2) array
        LQR gains.
    members : list of dict
        Plant changes per member (``Pendulum.batch``), S of them.
    t_final : float
        Horizon [s].

    Returns
    -------
    (peers_plant.LoopRun, SmithLQR)
        Batch member c * S + s is gain c on plant s.
    """
    gains = np.atleast_2d(np.asarray(gains, dtype=float))
    S = len(members)
    plant = Pendulum.batch(design.plant.params, [dict(mb) for _ in gains for mb in members])
    t = design.timing.sample_times(t_final)
    ctl = SmithLQR(model, np.repeat(gains, S, axis=0), design.reference.vector(t, 2), design.xhat0)
    run = run_loop(plant, ctl, h=model.h, m=model.m, x0=design.x0, disturbance=bench_disturbance(design, t))
    return run, ctl


def bench_disturbance(design, t) -> np.ndarray:
    """The design scenario's sine disturbance at the times t (the one profile the bench uses).

    Parameters
    ----------
    design : Design
    t : (N,) array

    Returns
    -------
    (N,) array
    """
    sc = design.scenario
    if sc.disturbance != "sine":
        raise ValueError(f"scenario.disturbance = {sc.disturbance!r}: the peer bench runs the sine disturbance")
    return sc.d_amplitude * np.sin(sc.d_omega * np.asarray(t))


def _worst(design, model, points, members, t_final, after) -> np.ndarray:
    """Worst steady error over ``members`` of each (q1, q2) in ``points``."""
    gains = np.array([lqr_gain(model, q1, q2) for q1, q2 in points])
    run, _ = run_lqr(design, model, gains, members, t_final)
    ref = design.reference.vector(run.t - model.m * model.h, 2)[0]
    errors = steady_error(run.t, run.x[:, 0, :], ref, after)
    return errors.reshape(len(points), len(members)).max(axis=1)


def tune(design, T: float, spread: float, *, t_final: float = 20.0, after: float = 10.0,
         stages: tuple[int, ...] = (7, 5, 5), log=None) -> Tuning:
    """Choose Q = diag(q1, q2) minimising the worst steady tracking error over ``scalings(spread)``.

    Stage 1: a ``stages[0]`` x ``stages[0]`` grid over the box ``SEARCH_BOX`` (log10 q1 in [1, 7], log10 q2 in
    [-3, 5]). Each later stage: a ``stages[i]`` x ``stages[i]`` grid with half the previous spacing, centred on the
    best point so far (moved inwards where it would leave the box). The best point of all stages is returned.
    The plants are the design's nominal plant scaled; no test plant enters.

    Parameters
    ----------
    design : Design
        Nominal plant and bench scenario.
    T : float
        Delay each way.
    spread : float
        Relative scaling of f and g.
    t_final, after : float
        Horizon of each run and start of the steady-state window.
    stages : tuple of int
        Grid points per axis of each stage (each >= 2).
    log : callable, optional
        Receives one line per stage.

    Returns
    -------
    Tuning
    """
    if not stages or min(stages) < 2:
        raise ValueError(f"stages = {stages!r}: need at least one stage, each of >= 2 points per axis")
    model = smith_model(design, T)
    members = scalings(spread)
    lo, hi = np.array(SEARCH_BOX[0]), np.array(SEARCH_BOX[1])
    centre, spacing = (lo + hi) / 2, (hi - lo) / (stages[0] - 1)
    evaluated: list[tuple[float, float, float]] = []
    for i, points_per_axis in enumerate(stages):
        if i:
            spacing = spacing / 2
        half = np.minimum(spacing * (points_per_axis - 1) / 2, (hi - lo) / 2)
        centre = np.clip(centre, lo + half, hi - half)
        axes = [np.linspace(c - w, c + w, points_per_axis) for c, w in zip(centre, half)]
        points = [(10.0**a, 10.0**c) for a in axes[0] for c in axes[1]]
        worst = _worst(design, model, points, members, t_final, after)
        evaluated += [(q1, q2, float(w)) for (q1, q2), w in zip(points, worst)]
        q1, q2, obj = min(evaluated, key=lambda row: row[2])
        centre = np.log10([q1, q2])
        if log is not None:
            log(f"  stage {i + 1}: {len(points)} points x {len(members)} plants, best so far Q = diag({q1:.4g}, "
                f"{q2:.4g}), worst error {obj:.4g}")
    q1, q2, obj = min(evaluated, key=lambda row: row[2])
    return Tuning(T=T, spread=spread, q1=q1, q2=q2, K=lqr_gain(model, q1, q2), objective=obj,
                  evaluated=tuple(evaluated))
