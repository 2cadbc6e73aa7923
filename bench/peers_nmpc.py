"""The NMPC peer: do-mpc (CasADi + IPOPT) on the nominal nonlinear pendulum, with the delay predicted away.

- **Observer**: the Luenberger observer with a disturbance state of ``peers_lqr`` (nominal linearisation,
  poles -200 (1, 1.2, 1.4), run every sample h), which estimates xi = x(t - T) and an input disturbance d_hat.
- **Prediction**: the estimate carried over 2T with the NOMINAL NONLINEAR model (the design plant's own CasADi f
  and g, one RK4 step of h per stored input, d_hat held): x_p = x(t_k + T), the state the plant has when the
  control computed now lands.
- **MPC**: every ``period`` (10 ms) from x_p, ``horizon`` (30) steps of ``period``, inputs held over each step,
  the continuous nominal model ``x2' = f(x) + g(x) u + d_hat`` discretised by do-mpc's orthogonal collocation,
  |u| <= u_max, stage and terminal cost ``q1 (x1 - y_d)^2 + q2 (x2 - y_d')^2`` against the reference shifted by T
  (x(t_k + T + j period) aims at x_d(t_k + j period)) and a penalty ``r_du`` on input moves. Between MPC
  instants the last input is held. IPOPT warm-starts from the previous solution.

The wall time of every ``make_step`` (what a control loop pays: do-mpc's bookkeeping included) and of every
IPOPT call inside it are recorded, and the process CPU time of every ``make_step`` (on a shared machine the wall
time also counts the waits for a core).
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from peers_lqr import DelayedObserver, SmithModel, bench_disturbance, smith_model
from peers_plant import Pendulum, run_loop, steady_error

__all__ = ["NMPCSettings", "NMPC", "NMPCResult", "run_nmpc", "available"]


def available() -> bool:
    """Whether do-mpc can be imported (it is a bench extra).

    Returns
    -------
    bool
    """
    try:
        _import_do_mpc()
    except ImportError:
        return False
    return True


def _import_do_mpc():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its optional features (ONNX, OPC UA, torch) warn on import
        import do_mpc
    return do_mpc


@dataclass(frozen=True)
class NMPCSettings:
    """The NMPC's settings.

    Parameters
    ----------
    period : float
        MPC sample time [s] (a multiple of the loop's h).
    horizon : int
        Prediction steps.
    q1, q2 : float
        Weights on the angle and rate errors.
    r_du : float
        Weight on input moves (u_j - u_{j-1})^2.
    use_d_hat : bool
        Feed the observer's disturbance estimate to the prediction and the MPC model (offset-free MPC); with
        False both use d = 0 (the observer still estimates it, as the state estimate needs).
    """

    period: float = 0.01
    horizon: int = 30
    q1: float = 1e4
    q2: float = 1e2
    r_du: float = 1e-2
    use_d_hat: bool = True


class NMPC:
    """The controller of the module docstring (``step`` for ``peers_plant.run_loop``, batch of one).

    Parameters
    ----------
    design : Design
        Nominal plant (f, g, u_max) and timing h.
    model : peers_lqr.SmithModel
        Observer of the delayed state and delay m.
    R : (3, N) array
        Reference vectors at the sample times.
    reference : ReferenceSettings
        y_d(t), evaluated over the MPC horizon.
    xhat0 : (2,) array
        Initial estimate.
    settings : NMPCSettings
    """

    def __init__(self, design, model: SmithModel, R, reference, xhat0, settings: NMPCSettings = NMPCSettings()):
        h = model.h
        ratio = int(round(settings.period / h))
        if ratio < 1 or abs(ratio * h - settings.period) > 1e-12:
            raise ValueError(f"period = {settings.period!r}: must be a positive multiple of h = {h}")
        if settings.horizon < 1:
            raise ValueError(f"horizon = {settings.horizon!r}: need at least one step")
        self.model, self.settings, self.ratio = model, settings, ratio
        self.R = np.asarray(R, dtype=float)
        self.reference = reference
        self.observer = DelayedObserver(model, self.R.shape[1], 1, xhat0)
        self.u_hold = 0.0
        self.make_step_times: list[float] = []
        self.make_step_cpu: list[float] = []
        self.ipopt_times: list[float] = []
        self.failures = 0
        plant = design.plant
        self._now = 0.0
        self._tvp_index = None
        self._predict = _nominal_predictor(plant, h, 2 * model.m)
        self._mpc = _build_mpc(plant, settings, self)
        self._solver = _TimedSolver(self._mpc.S)
        self._mpc.S = self._solver

    def _tvp(self, _t):
        """The reference over the horizon and the held d_hat, from the time set by ``step``."""
        tmpl = self._tvp_template
        yd = self.reference.vector(self._now + np.arange(self.settings.horizon + 1) * self.settings.period, 2)
        # by flat index: the structure's own item lookup costs about as much as the IPOPT solve
        if self._tvp_index is None:
            self._tvp_index = {name: tmpl.f["_tvp", :, name] for name in ("y_d", "y_d_dot", "d_hat")}
        index = self._tvp_index
        tmpl.master[index["y_d"]] = yd[0]
        tmpl.master[index["y_d_dot"]] = yd[1]
        tmpl.master[index["d_hat"]] = np.full(yd.shape[1], self._d_hat())
        return tmpl

    def _d_hat(self) -> float:
        """The disturbance the prediction and the MPC model hold: the estimate, or 0 (``use_d_hat``)."""
        return float(self.observer.z[2, 0]) if self.settings.use_d_hat else 0.0

    def step(self, k: int, y_m: np.ndarray) -> np.ndarray:
        """u_k from y_m = y(t_k - T); an MPC solve every ``ratio`` samples, the input held in between.

        Parameters
        ----------
        k : int
        y_m : (1,) array

        Returns
        -------
        (1,) array
        """
        if k % self.ratio == 0:
            x_p = np.array(self._predict(self.observer.z[:2, 0], self.observer.stored(k).T, self._d_hat())).ravel()
            self._now = k * self.model.h
            start, cpu = time.perf_counter(), time.process_time()
            self.u_hold = float(np.asarray(self._mpc.make_step(x_p[:, None])).ravel()[0])
            self.make_step_times.append(time.perf_counter() - start)
            self.make_step_cpu.append(time.process_time() - cpu)
            self.ipopt_times.append(self._solver.last)
            self.failures += not self._mpc.solver_stats.get("success", False)
        u = np.array([self.u_hold])
        self.observer.update(k, y_m, u)
        return u


class _TimedSolver:
    """The IPOPT solver Function do-mpc calls, timed per call (``last``: wall time of the latest solve [s])."""

    def __init__(self, solver):
        self.solver = solver
        self.last = float("nan")

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        out = self.solver(*args, **kwargs)
        self.last = time.perf_counter() - start
        return out

    def __getattr__(self, name):
        return getattr(self.solver, name)


def _nominal_predictor(plant, h: float, steps: int) -> ca.Function:
    """(xi_hat, inputs (1 x steps), d_hat) -> x after ``steps`` RK4 steps of h of the nominal model."""
    x, u, d = plant.symbols(), ca.SX.sym("u"), ca.SX.sym("d")
    rhs = ca.Function("rhs", [x, u, d], [plant.dynamics(x, u, d)])
    k1 = rhs(x, u, d)
    k2 = rhs(x + h / 2 * k1, u, d)
    k3 = rhs(x + h / 2 * k2, u, d)
    k4 = rhs(x + h * k3, u, d)
    one = ca.Function("rk4", [x, u, d], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    X = one.mapaccum("horizon", steps, [0], [0])
    xi, U, dd = ca.MX.sym("xi", plant.n), ca.MX.sym("U", 1, steps), ca.MX.sym("d")
    return ca.Function("predict", [xi, U, dd], [X(xi, U, dd)[:, -1]])


def _build_mpc(plant, settings: NMPCSettings, owner: NMPC):
    do_mpc = _import_do_mpc()
    model = do_mpc.model.Model("continuous")
    x = model.set_variable("_x", "x", shape=(plant.n, 1))
    u = model.set_variable("_u", "u")
    y_d = model.set_variable("_tvp", "y_d")
    y_d_dot = model.set_variable("_tvp", "y_d_dot")
    d_hat = model.set_variable("_tvp", "d_hat")
    model.set_rhs("x", plant.dynamics(x, u, d_hat))
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = settings.horizon
    mpc.settings.t_step = settings.period
    mpc.settings.store_full_solution = False
    mpc.settings.store_solver_stats = ["success", "t_wall_total"]
    mpc.settings.supress_ipopt_output()
    cost = settings.q1 * (x[0] - y_d) ** 2 + settings.q2 * (x[1] - y_d_dot) ** 2
    mpc.set_objective(lterm=cost, mterm=cost)
    mpc.set_rterm(u=settings.r_du)
    mpc.bounds["lower", "_u", "u"] = -plant.u_max
    mpc.bounds["upper", "_u", "u"] = plant.u_max
    owner._tvp_template = mpc.get_tvp_template()
    mpc.set_tvp_fun(owner._tvp)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mpc.setup()
    mpc.x0 = np.zeros((plant.n, 1))
    mpc.set_initial_guess()
    return mpc


@dataclass(frozen=True)
class NMPCResult:
    """One NMPC run on one plant.

    Parameters
    ----------
    error : float
        max |y - y_d(t - T)| over the steady-state window (inf if the run went non-finite).
    make_step_mean, make_step_max : float
        Wall time of ``make_step`` [s].
    make_step_cpu_mean, make_step_cpu_max : float
        Process CPU time of ``make_step`` [s].
    ipopt_mean, ipopt_max : float
        Wall time of the IPOPT call inside ``make_step`` [s].
    solves, failures : int
        MPC solves, and those IPOPT did not report as successful.
    """

    error: float
    make_step_mean: float
    make_step_max: float
    make_step_cpu_mean: float
    make_step_cpu_max: float
    ipopt_mean: float
    ipopt_max: float
    solves: int
    failures: int


def run_nmpc(design, T: float, member: dict, t_final: float, after: float,
             settings: NMPCSettings = NMPCSettings()) -> NMPCResult:
    """The NMPC built on ``design``'s nominal plant at delay T, run on the plant ``member`` (``Pendulum.batch``).

    Parameters
    ----------
    design : Design
        Nominal plant and bench scenario.
    T : float
        Delay each way.
    member : dict
        Changes of the simulated plant (``m``, ``l``, ``f_scale``, ``g_scale``); the controller keeps the nominal.
    t_final, after : float
        Horizon and start of the steady-state window.
    settings : NMPCSettings

    Returns
    -------
    NMPCResult
    """
    model = smith_model(design, T)
    t = design.timing.sample_times(t_final)
    ctl = NMPC(design, model, design.reference.vector(t, 2), design.reference, design.xhat0, settings)
    plant = Pendulum.batch(design.plant.params, [member])
    run = run_loop(plant, ctl, h=model.h, m=model.m, x0=design.x0, disturbance=bench_disturbance(design, t))
    ref = design.reference.vector(run.t - T, 2)[0]
    error = float(steady_error(run.t, run.x[:, 0, 0], ref, after))
    ms, cpu, ip = np.array(ctl.make_step_times), np.array(ctl.make_step_cpu), np.array(ctl.ipopt_times)
    return NMPCResult(error=error, make_step_mean=float(ms.mean()), make_step_max=float(ms.max()),
                      make_step_cpu_mean=float(cpu.mean()), make_step_cpu_max=float(cpu.max()),
                      ipopt_mean=float(np.nanmean(ip)), ipopt_max=float(np.nanmax(ip)), solves=ms.size,
                      failures=ctl.failures)
