"""The networked closed loop run through the design's CasADi rollout (shift-register delays, ZOH).

The delays are exact: T_sc = m_sc h and T_ca = m_ca h, the sensor-to-controller and
controller-to-actuator lines are shift registers of m_sc and m_ca samples inside the loop state
(``design.loop_layout``), and the actuator holds each applied input over one period (zero-order hold,
RK4 over h in ``design.plant_step``). A measurement may be dropped (``simulate(..., valid=...)``); with
``timing.startup = "hold"`` none arrives before step m_sc (the sensor line starts empty). A design with a
``[network]`` table (or ``simulate(..., network=...)``) runs the time-stamped loop instead: per-packet delays up
to a bound and lost packets, drawn by ``simulation.network`` (empirical; the certificate covers constant delays).
``simulate`` evaluates that loop either with CasADi's virtual machine (``backend="vm"``, the
design's ``loop_rollout``) or as compiled C (``backend="compiled"``, ``simulation.compiled``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ncskit.design.budget import STREAM_CHUNK, check_simulation, check_stream
from ncskit.design.closed_loop import controller_layout, initial_loop_state, loop_layout, loop_rollout, loop_step
from ncskit.design.layout import diag_layout
from ncskit.design.polynomials import require_finite

__all__ = ["Trajectory", "simulate", "simulate_scenario", "tracking_metrics", "BACKENDS"]

BACKENDS = ("vm", "compiled")
"""The simulation backends: "vm", CasADi's virtual machine, and "compiled", the same loop compiled to C
(``simulation.compiled``)."""


@dataclass(frozen=True)
class Trajectory:
    """One simulated run. Arrays are indexed by sample k (time t_k = k h, state before step k).

    ``x_delayed_ref`` is x_d(t - T_ca), the target of eq. (5) (the control computed at t_k against x_d(t_k)
    acts at t_k + T_ca); ``observer_error`` is
    ||xi(t_k) - xi_hat(t_k)|| = ||x(t_k - T_sc) - xi_hat_k|| (NaN for the first m_sc samples);
    ``prediction_error`` is ||x(t_k + T_ca) - x_p(t_k)|| (NaN for the last m_ca samples);
    ``tracking_norm`` is ||x(t_k) - x_d(t_k - T_ca)||. Where an error is defined but the run has
    diverged (a NaN or inf state) it is inf, never NaN, so that no check mistakes it for undefined.
    ``ctrl`` (only with ``return_states=True``) holds the controller state before step k,
    one row per sample (``design.controller_layout``). In a time-stamped run (``network``) xi_hat_k estimates
    x(t_k - lag_k h), the controller state's ``lag`` (m_sc <= lag_k <= the bound), so ``observer_error``, taken
    against x(t_k - T_sc), also contains that difference of ages.

    Parameters
    ----------
    design_hash : str
        ``Design.hash`` of the simulated design.
    kind : str
        Its predictor kind.
    t : (N,) array
        Sample times k h.
    x, xi_hat, x_p : (N, n) arrays
        Plant state, observer estimate of x(t - T_sc) and prediction of x(t + T_ca).
    u, u_applied : (N,) arrays
        Control computed at t_k and the input the plant receives (u delayed by T_ca).
    y_m, y_tilde : (N,) arrays
        Measurement the controller sees (y delayed by T_sc) and the innovation.
    W_norm : (N,) array
        ||W_hat||.
    x_delayed_ref : (N, n) array
        x_d(t - T_ca).
    disturbance : (N,) array
        The samples d_k.
    m_sc, m_ca : int
        The sensor-to-controller and controller-to-actuator delays in samples.
    wall_time : float
        Seconds the run took (building the loop excluded).
    ctrl : (N, size) array, optional
        Controller states before each step.
    valid : (N,) array, optional
        The validity sequence the run was given (None: every measurement that reached the controller).
    V : (N,) array, optional
        The ``lyapunov`` function given to ``simulate`` along the run (the controller state before each step).
    network : NetworkRealisation, optional
        The drawn network of a time-stamped run (None: constant delays).
    estimate_start : int, optional
        The first sample whose estimate runs on a true measurement (``first_estimate``; None: m_sc).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> traj = simulate(pendulum_design(), t_final=0.1)
    >>> traj.x.shape, traj.m, bool(np.isnan(traj.observer_error[0]))
    ((100, 2), 50, True)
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
    m_sc: int
    m_ca: int
    wall_time: float
    ctrl: np.ndarray | None = None
    valid: np.ndarray | None = None
    V: np.ndarray | None = None
    network: object = None
    estimate_start: int | None = None

    @property
    def first_estimate(self) -> int:
        """The first sample whose estimate runs on true data: ``estimate_start``, else m_sc. With a hold start-up
        it is m_sc + 1 (step m_sc sets xi_hat_1 to the first measurement; before it the estimate is held)."""
        return self.m_sc if self.estimate_start is None else int(self.estimate_start)

    @property
    def m(self) -> int:
        """The one-way delay in samples (equal delays only; see ``m_sc``, ``m_ca``)."""
        if self.m_sc != self.m_ca:
            raise ValueError(f"trajectory: m_sc = {self.m_sc} and m_ca = {self.m_ca} differ, so there is no single "
                             "one-way delay m")
        return self.m_sc

    @property
    def tracking_error(self) -> np.ndarray:
        """y - y_d(t - T_ca)."""
        return self.x[:, 0] - self.x_delayed_ref[:, 0]

    @property
    def tracking_norm(self) -> np.ndarray:
        """||x(t) - x_d(t - T_ca)|| (inf once diverged)."""
        return error_norms(self.x - self.x_delayed_ref)

    @property
    def observer_error(self) -> np.ndarray:
        """||x(t_k - T_sc) - xi_hat_k||, NaN before ``first_estimate`` (m_sc, or m_sc + 1 with a hold start-up)."""
        m, N = self.m_sc, self.t.size
        out = np.full(N, np.nan)
        if N > m:  # a run shorter than the delay has no defined sample
            out[m:] = error_norms(self.x[: N - m] - self.xi_hat[m:])
        out[: min(self.first_estimate, N)] = np.nan
        return out

    @property
    def prediction_error(self) -> np.ndarray:
        """||x(t_k + T_ca) - x_p(t_k)||, NaN for the last m_ca samples."""
        m, N = self.m_ca, self.t.size
        out = np.full(N, np.nan)
        if N > m:
            out[: N - m] = error_norms(self.x[m:] - self.x_p[: N - m])
        return out

    @property
    def xi(self) -> np.ndarray:
        """xi(t_k) = x(t_k - T_sc), with the plant at rest at x(0) before t = 0 (the loop's initial state)."""
        m = self.m_sc
        if not m:
            return self.x.copy()
        return np.vstack([np.repeat(self.x[:1], m, axis=0), self.x[: max(self.t.size - m, 0)]])[: self.t.size]


def error_norms(diff: np.ndarray) -> np.ndarray:
    """Euclidean norms over the last axis; a non-finite one (a diverged run) is inf, never NaN.

    Parameters
    ----------
    diff : array_like
        Error vectors along the last axis.

    Returns
    -------
    numpy.ndarray
        One norm per vector.

    Examples
    --------
    >>> error_norms(np.array([[3.0, 4.0], [np.nan, 0.0]])).tolist()
    [5.0, inf]
    """
    e = np.sqrt(np.einsum("...i,...i->...", diff, diff))
    return np.where(np.isfinite(e), e, np.inf)


_NETWORKED_LOOPS: dict = {}
"""The compiled time-stamped loops by design hash (the four most recent)."""


def _rollout(design, N, backend, with_states=True, with_valid=False, networked=False):
    if backend == "vm":
        return loop_rollout(design, N, with_valid, networked)
    if backend == "compiled":
        from .compiled import CompiledLoop, compiled_rollout

        if networked:
            loop = _NETWORKED_LOOPS.get(design.hash)
            if loop is None:  # built once per design: a Monte Carlo calls simulate for every run
                loop = CompiledLoop(design, step=loop_step(design, networked=True), key="network")
                _NETWORKED_LOOPS[design.hash] = loop
                while len(_NETWORKED_LOOPS) > 4:
                    _NETWORKED_LOOPS.pop(next(iter(_NETWORKED_LOOPS)))
            return lambda state0, R, D: loop.run(state0, R, D, with_states)

        if not with_valid:
            return compiled_rollout(design, N, with_states=with_states)
        loop = CompiledLoop(design, step=loop_step(design, with_valid=True), key="valid")
        return lambda state0, R, D: loop.run(state0, R, D, with_states)
    raise ValueError(f"backend = {backend!r}: must be one of {BACKENDS}")


def _valid_samples(valid, N: int) -> np.ndarray:
    v = np.asarray(valid)
    if v.dtype == bool:
        v = v.astype(float)
    v = np.asarray(v, dtype=float)
    if v.shape != (N,) or not np.all((v == 0.0) | (v == 1.0)):
        raise ValueError(f"valid: need {N} flags, each 0 or 1 (got shape {v.shape})")
    return v


def _network_realisation(design, network, N: int):
    """The realisation a run uses: given, drawn from a model or from the design's ``[network]``, or None."""
    from .network import NetworkModel, NetworkRealisation

    if network is None:
        if design.network is None:
            return None
        network = NetworkModel.from_design(design)
    if isinstance(network, NetworkModel):
        network = network.realise(N, design.scenario.seed)
    if not isinstance(network, NetworkRealisation):
        raise ValueError(f"network = {network!r}: must be a NetworkModel or a NetworkRealisation")
    network.check(design, N)
    return network


def simulate(design, t_final: float | None = None, x0=None, xhat0=None, disturbance=None, *,
             reference=None, return_states: bool = False, backend: str = "vm", valid=None, store=None,
             lyapunov=None, network=None) -> Trajectory:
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
    reference : ReferenceSettings, optional
        y_d(t); defaults to ``design.reference``.
    return_states : bool
        Also return the controller state before every step (``Trajectory.ctrl``), needed to
        evaluate a certificate's Lyapunov function.
    backend : {"vm", "compiled"}
        CasADi virtual machine, or the same graph compiled to C (``simulation.compiled``).
    valid : array of 0/1, optional
        valid[k] = 0 drops the measurement of controller step k (the observer runs open loop). Default: every
        measurement arrives (with ``timing.startup = "hold"`` none arrives before step m_sc, whatever
        ``valid`` says).
    store : MemoryStore or DiskStore, optional
        Where the saved fields go (``simulation.stream``). With a ``DiskStore`` the run is streamed: the loop
        runs ``STREAM_CHUNK`` samples at a time and the fields are memory maps of files on disk; the result is
        the same, number for number, as the run held in memory.
    lyapunov : callable, optional
        ``lyapunov(xi, ctrl) -> (rows,)`` (as ``Certificate.lyapunov``), evaluated on the controller states
        chunk by chunk into ``Trajectory.V``: what a streamed run's validation needs instead of every state.
    network : NetworkRealisation or NetworkModel, optional
        Run the time-stamped loop over this network (a model is realised with ``scenario.seed``). Default: the
        design's ``[network]`` if it has one, else constant delays. Not together with ``valid`` (a realisation's
        ``sensor_new`` is its validity).

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> traj = simulate(pendulum_design().with_(predictor={"kind": "true_model"}), t_final=0.5)
    >>> bool(np.all(np.isfinite(traj.x))), traj.kind
    (True, 'true_model')
    >>> dropped = simulate(pendulum_design(), t_final=0.2, valid=np.arange(200) % 10 != 9)
    >>> bool(np.all(dropped.y_tilde[59::10] == 0.0))
    True
    >>> lossy = simulate(pendulum_design().with_(network={"T_sc_max": 0.06, "ca_loss": 0.1}), t_final=0.2)
    >>> lossy.network.steps, bool(np.all(np.isfinite(lossy.x)))
    (200, True)
    """
    from .stream import MEMORY

    T_ca, n = design.timing.actuator_delay, design.n
    t_final = design.scenario.t_final if t_final is None else float(t_final)
    if not np.isfinite(t_final) or t_final <= 0:
        raise ValueError(f"t_final = {t_final!r}: must be a positive finite time")
    store = MEMORY if store is None else store
    # before building or allocating anything
    if store.streamed:
        if return_states:
            raise ValueError("return_states: a streamed run keeps no loop states; pass lyapunov= instead")
        check_stream(design, t_final, 1, int(lyapunov is not None))
    else:
        check_simulation(design, t_final, 1, int(return_states or lyapunov is not None))
    for name, value in (("x0", x0), ("xhat0", xhat0)):
        if value is not None:
            require_finite(name, value)
    t = design.timing.sample_times(t_final)
    N = t.size
    if N < 1:
        raise ValueError(f"t_final = {t_final!r}: shorter than one sample (timing.h = {design.timing.h:g} s)")
    reference = design.reference if reference is None else reference
    if disturbance is None:
        D = design.scenario.disturbance_profile().samples(t, design.scenario.seed)
    else:
        D = np.asarray(disturbance, dtype=float)
    if D.shape != (N,):
        raise ValueError(f"disturbance has shape {D.shape}; need ({N},) samples for t_final = {t_final}")
    if not np.all(np.isfinite(D)):
        raise ValueError("disturbance: samples must be finite (no NaN or inf)")
    net = _network_realisation(design, network, N)
    if net is not None and valid is not None:
        raise ValueError("valid: not with a network (the realisation's sensor_new says which measurements arrive)")
    if valid is not None:
        valid = _valid_samples(valid, N)
    networked = net is not None
    state = initial_loop_state(design, x0, xhat0, networked=networked)
    chunk = STREAM_CHUNK if store.streamed else N
    with_states = return_states or lyapunov is not None
    # building/loading is not part of the run's time
    rollouts = {size: _rollout(design, size, backend, with_states, valid is not None, networked)
                for size in {min(chunk, N), N % chunk or chunk}}
    lay, ctrl_lay = diag_layout(n), loop_layout(design, networked)
    fields = {name: store.empty(name, (N, n)) for name in ("x", "xi_hat", "x_p", "x_delayed_ref")}
    fields.update({name: store.empty(name, (N,)) for name in ("u", "u_applied", "y_m", "y_tilde", "W_norm")})
    ctrl = np.empty((N, controller_layout(design, networked).size)) if return_states else None
    V = np.empty(N) if lyapunov is not None else None
    net_rows = net.rows() if networked else None
    wall = 0.0
    for i in range(0, N, chunk):
        j = min(i + chunk, N)
        R = reference.vector(t[i:j], n)
        if valid is not None:
            R = np.vstack([R, valid[None, i:j]])
        if networked:
            R = np.vstack([R, net_rows[:, i:j]])
        start = time.perf_counter()
        S, G = rollouts[j - i](state, R, D[None, i:j])
        wall += time.perf_counter() - start
        G = G.T
        for name in ("x", "xi_hat", "x_p"):
            fields[name][i:j] = lay.get(G, name)
        for name in ("u", "u_applied", "y_m", "y_tilde", "W_norm"):
            fields[name][i:j] = lay.get(G, name)[:, 0]
        fields["x_delayed_ref"][i:j] = reference.vector(t[i:j] - T_ca, n)[:n].T
        if with_states:
            before = ctrl_lay.get(np.hstack([state[:, None], S[:, :-1]]).T, "ctrl")
            if ctrl is not None:
                ctrl[i:j] = before
            if V is not None:  # xi(t_k) = x(t_k - T_sc), the plant at rest at x(0) before t = 0
                rows = np.maximum(np.arange(i, j) - design.timing.m_sc, 0)
                V[i:j] = np.asarray(lyapunov(fields["x"][rows], before), float)
        state = np.asarray(S[:, -1], dtype=float)
    fields = {name: store.done(array) for name, array in fields.items()}
    return Trajectory(
        design_hash=design.hash,
        kind=design.predictor.kind,
        t=t,
        disturbance=D,
        m_sc=design.timing.m_sc,
        m_ca=design.timing.m_ca,
        wall_time=wall,
        ctrl=ctrl,
        valid=valid,
        V=V,
        **fields,
        network=net,
        estimate_start=design.timing.m_sc + (design.timing.startup == "hold"),
    )


def simulate_scenario(design, scenario, *, return_states: bool = False, backend: str = "vm", store=None,
                      lyapunov=None) -> Trajectory:
    """``simulate`` on a ``simulation.scenario.Scenario`` (checked against the design first).

    Parameters
    ----------
    design : Design
    scenario : Scenario
        Horizon, initial states, reference and disturbance of the run.
    return_states : bool
        Keep the controller states (``Trajectory.ctrl``).
    backend : {"vm", "compiled"}
        As in ``simulate``.
    store, lyapunov : optional
        As in ``simulate`` (a streamed run).

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.scenario import named_scenario
    >>> d = pendulum_design()
    >>> float(simulate_scenario(d, named_scenario(d, "step", t_final=0.2)).disturbance.max()) == d.plant.b_d
    True
    """
    scenario.check(design)
    return simulate(design, scenario.t_final, np.array(scenario.x0), np.array(scenario.xhat0),
                    scenario.disturbance_samples(design), reference=scenario.reference,
                    return_states=return_states, backend=backend, store=store, lyapunov=lyapunov)


def tracking_metrics(traj: Trajectory, after: float = 10.0) -> dict:
    """Steady-state figures after ``after`` seconds.

    ``max_tracking`` and ``rms_tracking`` of y - y_d(t - T_ca), ``max_tracking_norm`` of
    ||x - x_d(t - T_ca)||, ``max_observer`` and ``max_prediction`` (over the samples where they are
    defined), ``max_u`` over the whole run, and the run's ``wall_time``. A run whose state went
    non-finite reports inf for every error (and for max_u if u did).

    Parameters
    ----------
    traj : Trajectory
    after : float
        Start of the steady-state window [s].

    Returns
    -------
    dict
        Name -> float.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> m = tracking_metrics(simulate(pendulum_design(), t_final=1.0), after=0.5)
    >>> sorted(m)[:3]
    ['max_observer', 'max_prediction', 'max_tracking']
    """
    mask = traj.t >= after
    if not np.any(mask):
        raise ValueError(f"after = {after!r}: the run ends at t = {traj.t[-1]:.6g}, no samples left")
    inf = float("inf")
    u_finite = bool(np.all(np.isfinite(traj.u)))
    out = {"max_u": float(np.max(np.abs(traj.u))) if u_finite else inf, "wall_time": traj.wall_time}
    if not np.all(np.isfinite(traj.x)):
        return {"max_tracking": inf, "rms_tracking": inf, "max_tracking_norm": inf, "max_observer": inf,
                "max_prediction": inf, **out}
    e = traj.tracking_error[mask]
    return {
        "max_tracking": float(np.max(np.abs(e))),
        "rms_tracking": float(np.sqrt(np.mean(e**2))),
        "max_tracking_norm": float(np.max(traj.tracking_norm[mask])),
        "max_observer": _nanmax(traj.observer_error[mask]),
        "max_prediction": _nanmax(traj.prediction_error[mask]),
        **out,
    }


def _nanmax(e: np.ndarray) -> float:
    """max over the defined (non-NaN) samples; NaN when none is defined."""
    e = e[~np.isnan(e)]
    return float(np.max(e)) if e.size else float("nan")
