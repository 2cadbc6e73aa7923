"""The textbook baseline a control engineer would write instead: LQR + disturbance observer + exact prediction.

It knows the design's plant only through its linearisation at the rest x = 0, ``x' = A x + [0, b] (u + d / b)``
(``A`` = [[0, 1], df/dx(0)], ``b`` = g(0), from the plant's own CasADi f and g), and runs in the networked loop
of ``simulation.networked``: period h, delay T = m h each way, the same plant step (``design.closed_loop.plant_step``),
delay lines, initial states, reference and disturbance samples. At step k the controller has y_m = y(t_k - T) and
the inputs it sent:

- **observer** of xi = x(t - T) and an input disturbance d (a held state of the model): the zero-order-hold
  discretisation ``z_{k+1} = A_z z_k + B_z u_{k-2m} + L (y_m - z_1)``, z = (x1, x2, d); u_{k-2m} is the input the
  plant received at t_k - T. L places the eigenvalues of A_z - L C at exp(p h), p = -200 (1, 1.2, 1.4)
  (``scipy.signal.place_poles``);
- **prediction** of x(t_k + T), exact for the linear model (a Smith-type predictor written out as its discrete
  sum): ``z_p = A_z^{2m} z_k + sum_j A_z^{2m-1-j} B_z u_{k-2m+j}`` over the 2m stored inputs, d held;
- **control**: ``u_k = sat(u_ff - K (x_p - x_d(t_k)) - d_hat / b)``, u_ff = (y_d'' - A_2 x_d) / b the linear
  model's input for the reference, K the discrete LQR gain of the delay-free model (``scipy.linalg
  .solve_discrete_are``) with R = 1 and Q = ``TUNED_Q``.

``TUNED_Q`` comes from the repository's peer benchmark (``bench/peers.py``, column ``lqr``): the Q = diag(q1, q2)
whose worst error max |y - y_d(t - T)| (t >= 10 s of 20 s, d = 0.1 sin 2t, y_d = (pi/30) sin t, T = 50 ms) over
the nominal pendulum with f and g scaled by every combination of 0.8, 1, 1.2 is smallest, found by a log grid
over log10 q1 in [1, 7], log10 q2 in [-3, 5] refined twice around its best point. The bench computes the same
baseline with python-control; ``tests/simulation/test_lqr_baseline.py`` checks that the two agree.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.linalg import expm, solve, solve_discrete_are
from scipy.signal import place_poles

from ncskit.design.closed_loop import plant_step

from .networked import Trajectory
from .scenario import Scenario, scenario_from_design

__all__ = ["LQR_LABEL", "LQR_KIND", "TUNED_Q", "OBSERVER_POLES", "LQRSmith", "lqr_smith", "simulate_lqr_smith"]

LQR_LABEL = "tuned LQR + Smith predictor"
"""The label of the baseline in the demo's table."""

LQR_KIND = "lqr_smith"
"""``Trajectory.kind`` of a run of the baseline (it is no predictor kind of the registry)."""

TUNED_Q = (10.0**4.25, 10.0**-3)
"""(q1, q2) of Q = diag(q1, q2), R = 1: the tuning of ``bench/peers.py`` (module docstring)."""

OBSERVER_POLES = (-200.0, -240.0, -280.0)
"""Continuous-time poles of the observer of (x1, x2, d), -200 (1, 1.2, 1.4) [1/s]."""


@dataclass(frozen=True)
class LQRSmith:
    """The baseline's matrices for one plant, period and delay (``lqr_smith``).

    Parameters
    ----------
    h : float
        Sample period [s].
    m : int
        Delay each way, in samples.
    A : (2, 2) array
        Continuous linearisation at x = 0.
    b : float
        Its input gain g(0).
    Ad, Bd : (2, 2), (2,) arrays
        The delay-free zero-order-hold discretisation (the LQR's model).
    Az, Bz : (3, 3), (3,) arrays
        The discretisation augmented with the held disturbance.
    L : (3,) array
        Observer gain.
    P, G : (3, 3), (3, 2m) arrays
        Prediction z_p = P z_k + G [u_{k-2m}, ..., u_{k-1}].
    K : (2,) array
        LQR gain.
    Q : tuple of float
        (q1, q2) of the LQR's Q.
    u_max : float
        Actuator saturation.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> base = lqr_smith(pendulum_design())
    >>> base.m, base.G.shape, round(float(base.K[0]), 2)
    (50, (3, 100), 143.2)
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
    K: np.ndarray
    Q: tuple
    u_max: float

    def feedforward(self, R: np.ndarray) -> np.ndarray:
        """u_ff = (y_d'' - A_2 x_d) / b for reference columns R = (y_d, y_d', y_d'').

        Parameters
        ----------
        R : (3, N) array

        Returns
        -------
        (N,) array
        """
        return (R[2] - self.A[1] @ R[:2]) / self.b


def _zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation: expm([[A, B], [0, 0]] h) = [[Ad, Bd], [0, I]]."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, B
    E = expm(M * h)
    return E[:n, :n], E[:n, n]


def lqr_smith(design, Q=TUNED_Q) -> LQRSmith:
    """The baseline's matrices for ``design``'s plant, period and delay.

    Parameters
    ----------
    design : Design
        A second-order plant; its timing gives h and T (T = 0: no prediction).
    Q : tuple of float
        (q1, q2) > 0 of Q = diag(q1, q2) (R = 1); default ``TUNED_Q``.

    Returns
    -------
    LQRSmith

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> base = lqr_smith(pendulum_design())
    >>> observer = np.linalg.eigvals(base.Az - np.outer(base.L, [1.0, 0.0, 0.0]))
    >>> bool(np.allclose(np.sort(observer.real), np.exp(np.array(OBSERVER_POLES[::-1]) * base.h)))
    True
    """
    plant = design.plant
    if plant.n != 2:
        raise ValueError(f"plant.n = {plant.n}: the LQR + Smith baseline is written for second-order plants")
    q1, q2 = (float(q) for q in Q)
    if not (q1 > 0 and q2 > 0 and np.isfinite(q1) and np.isfinite(q2)):
        raise ValueError(f"Q = {tuple(Q)!r}: the weights must be finite and > 0")
    h, m = design.timing.h, design.timing.m
    x = plant.symbols()
    zero = np.zeros(2)
    A = np.array([[0.0, 1.0], np.array(ca.Function("df", [x], [ca.jacobian(plant.f(x), x)])(zero)).ravel()])
    b = float(plant.g_function()(zero))
    Ad, Bd = _zoh(A, np.array([0.0, b]), h)
    # (x1, x2, d): d enters the second row and is held
    Ac = np.zeros((3, 3))
    Ac[:2, :2], Ac[1, 2] = A, 1.0
    Az, Bz = _zoh(Ac, np.array([0.0, b, 0.0]), h)
    C = np.array([[1.0, 0.0, 0.0]])
    L = place_poles(Az.T, C.T, np.exp(np.array(OBSERVER_POLES) * h), method="YT").gain_matrix.ravel()
    X = solve_discrete_are(Ad, Bd[:, None], np.diag([q1, q2]), np.eye(1))
    K = solve(Bd[None, :] @ X @ Bd[:, None] + np.eye(1), Bd[None, :] @ X @ Ad).ravel()
    # column j of G: A_z^(2m-1-j) B_z, the effect on z(t_k + T) of the stored input u_{k-2m+j}
    G = np.empty((3, 2 * m))
    col = Bz.copy()
    for j in reversed(range(2 * m)):
        G[:, j] = col
        col = Az @ col
    return LQRSmith(h=h, m=m, A=A, b=b, Ad=Ad, Bd=Bd, Az=Az, Bz=Bz, L=L, P=np.linalg.matrix_power(Az, 2 * m), G=G,
                    K=K, Q=(q1, q2), u_max=plant.u_max)


def _loop_step(design, base: LQRSmith) -> ca.Function:
    """One sample of the baseline's networked loop: (state, r_k, d_k) -> (state_next, diag_k).

    The state is (x, z, sensor line, actuator line, the 2m inputs sent u_{k-2m} .. u_{k-1}); the lines are shift
    registers of m samples as in ``design.closed_loop.loop_step``, and the plant is the design's ``plant_step``.
    diag_k = (x, xi_hat, x_p, u, u_applied, y_m, y_tilde).
    """
    m = base.m
    x, z, r, d = ca.SX.sym("x", 2), ca.SX.sym("z", 3), ca.SX.sym("r", 3), ca.SX.sym("d")
    yline, uline, sent = ca.SX.sym("yline", m), ca.SX.sym("uline", m), ca.SX.sym("sent", 2 * m)
    y_m = yline[m - 1] if m else x[0]
    z_p = ca.mtimes(ca.DM(base.P), z) + (ca.mtimes(ca.DM(base.G), sent) if m else 0)
    u_ff = (r[2] - base.A[1, 0] * r[0] - base.A[1, 1] * r[1]) / base.b
    u_raw = u_ff - base.K[0] * (z_p[0] - r[0]) - base.K[1] * (z_p[1] - r[1]) - z_p[2] / base.b
    u = ca.fmin(ca.fmax(u_raw, -base.u_max), base.u_max)
    u_applied = uline[m - 1] if m else u
    v = sent[0] if m else u  # u_{k-2m}: the input the plant received at t_k - T
    innovation = y_m - z[0]
    z_next = ca.mtimes(ca.DM(base.Az), z) + ca.DM(base.Bz) * v + ca.DM(base.L) * innovation
    x_next = plant_step(design)(x, u_applied, d)
    shift = (lambda new, line: ca.vertcat(new, line)[:m]) if m else (lambda new, line: line)
    state = ca.vertcat(x, z, yline, uline, sent)
    state_next = ca.vertcat(x_next, z_next, shift(x[0], yline), shift(u, uline),
                            ca.vertcat(sent, u)[1:] if m else sent)
    diag = ca.vertcat(x, z[:2], z_p[:2], u, u_applied, y_m, innovation)
    return ca.Function("lqr_smith_loop_step", [state, r, d], [state_next, diag])


CHUNK = 500
"""Samples per evaluation of the baseline's rollout (``casadi.Function.mapaccum``)."""


def simulate_lqr_smith(design, scenario: Scenario | None = None, Q=TUNED_Q) -> Trajectory:
    """The baseline in the networked loop of ``design`` on ``scenario`` (default: the design's own).

    The plant at x0 with the sensor line filled with y(0) and the actuator line with 0 (the loop at rest before
    t = 0, as ``design.closed_loop.initial_loop_state``); the estimate starts at (xhat0, d_hat = 0). ``xi_hat``
    is the observer's estimate of x(t - T), ``x_p`` its prediction of x(t + T), ``y_tilde`` the innovation
    y_m - z_1; ``W_norm`` is NaN (no weights).

    Parameters
    ----------
    design : Design
        Its plant (the simulated plant and, linearised, the baseline's model), timing and u_max.
    scenario : Scenario, optional
        Horizon, initial states, reference and disturbance.
    Q : tuple of float
        (q1, q2) of the LQR's Q; default ``TUNED_Q``.

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.networked import tracking_metrics
    >>> traj = simulate_lqr_smith(pendulum_design().with_(scenario={"t_final": 2.0}))
    >>> traj.kind, tracking_metrics(traj, after=1.0)["max_tracking"] < 1e-3
    ('lqr_smith', True)
    """
    scenario = scenario_from_design(design) if scenario is None else scenario
    scenario.check(design)
    base = lqr_smith(design, Q)
    m, T = base.m, design.timing.T
    t = design.timing.sample_times(scenario.t_final)
    N = t.size
    R = scenario.reference.vector(t, 2)
    D = scenario.disturbance_samples(design)[None, :]
    x0 = np.asarray(scenario.x0, dtype=float)
    state = ca.DM(np.concatenate([x0, scenario.xhat0, [0.0], np.full(m, x0[0]), np.zeros(3 * m)]))
    step = _loop_step(design, base)
    widths = [min(CHUNK, N - k) for k in range(0, N, CHUNK)]
    rollouts = {w: step.mapaccum("lqr_smith_rollout", w) for w in set(widths)}  # building is not the run's time
    diags = []
    start = time.perf_counter()
    for k, width in zip(range(0, N, CHUNK), widths):
        states, diag = rollouts[width](state, R[:, k:k + width], D[:, k:k + width])
        state = states[:, -1]
        diags.append(np.array(diag))
    wall = time.perf_counter() - start
    G = np.hstack(diags).T
    return Trajectory(design_hash=design.hash, kind=LQR_KIND, t=t, x=G[:, 0:2], xi_hat=G[:, 2:4], x_p=G[:, 4:6],
                      u=G[:, 6], u_applied=G[:, 7], y_m=G[:, 8], y_tilde=G[:, 9], W_norm=np.full(N, np.nan),
                      x_delayed_ref=scenario.reference.vector(t - T, 2)[:2].T, disturbance=D[0], m_sc=m, m_ca=m,
                      wall_time=wall)
