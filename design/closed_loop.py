"""The symbolic discrete-time closed loop as CasADi Functions (period h, T_sc = m_sc h, T_ca = m_ca h).

One controller step at t_k (``controller_step``), given y_m = y(t_k - T_sc), its validity flag valid_k and the
reference r_k = (y_d, y_d', ..., y_d^(n)) at t_k; M = m_sc + m_ca is the prediction horizon, S the shift
matrix, b = e_n, c = e_1, H_W(x, v) = f_hat_W(x) + g_hat_W(x) v the NN model::

    (start-up, ``design.startup``: with "hold", until the first valid sample u = 0 and the state is
     unchanged but for the input buffer; at the first one xi_hat_1 <- y_m; u = 0 and no learning until
     control_on, settle/h steps later)
    y~     = valid * (y_m - c^T xi_hat)                               innovation
    d_c    = clip(d_hat, -d_max, d_max)                               (disturbance estimate only; else 0)
    x_p    = predictor(xi_hat, ubuf, y~, d_c)                         estimate of x(t_k + T_ca)
    r      = (x_d + o, y_d^(n) + (A o)_n)                             (reference shaping only, ``design.shaping``)
    u      = sat_umax([-f_hat(x_p) - d_c + y_d^(n) - sum lam_i e_{c,i+1} - k s] / clip(g_hat(x_p)))
    v      = u_{k-M}  (= u when M = 0)                                input of xi
    xi_hat <- RK4_h(x -> S x + b (H_W(x, v) + d_hat)) (xi_hat) + h L y~   discrete observer
    d_hat  <- d_hat + h l_d y~                                        (disturbance estimate only)
    W      <- the adaptation law (``design.adaptation_law``), zeta its filter
    ubuf   <- [u, ubuf[:-1]]

Without the disturbance estimate (``observer.disturbance = "none"``) d_hat and d_c are absent and L is the
paper's observer gain; this is the paper's controller: the observer is RK4_h(A_s xi + b[g_c v + W^T psi(xi,
v)]) + h L y~ and the law the filtered observer error, W <- Proj(W + h gamma [psi_f y~ - sigma (W - W0)]).
With it (``design.extended_observer``) L and l_d are the extended observer's.

Predictors (``predictor.kind``) are the registered kinds of ``design.predictors``: each computes x_p
and may keep controller-state fields of its own (the classic Smith predictor's ``zbuf``). The
shipped ones:

- ``rollout``: Z(0) = xi_hat, integrate the NN model (+ b d_c) over M h with the stored inputs in
  blocks of ``predictor.block`` samples (each ``rk4_substeps`` RK4 steps over its r samples, with the mean
  input of its samples), x_p = Z(M h).
- ``rollout_innovation``: the same with L y~ added to the model over the whole horizon.
- ``smith``: x_p = z_k + xi_hat - z_{k-M}, z the delay-free NN model driven by u.
- ``none``: x_p = xi_hat (no delay compensation).
- ``true_model``: oracle baseline (an oracle kind); observer, rollout and control law use the plant's own f, g
  and no weights are learned.

The innovation enters after the model propagation (h L y~, not inside RK4), so that with a
perfect model and a perfect estimate the observer reproduces the plant's RK4 step exactly.

The loop (``loop_step``) has a sensor line of m_sc samples and an actuator line of m_ca samples. With
``startup = "hold"`` the sensor line starts empty: the first m_sc controller steps get valid = 0.

The time-stamped loop (``networked=True``, a design's ``[network]`` table; docs/theory.md §13) takes per step the
age a of the newest measurement and of the newest control and whether each is new. Its controller keeps the age
``lag`` of its estimate; the estimate is carried up to a new measurement's time stamp, the prediction runs over
a + m_ca samples, and without a new measurement the estimate waits until its age reaches the bound. The actuator
holds its last input until a newer control arrives.
"""
from __future__ import annotations

import math
from collections import OrderedDict

import casadi as ca
import numpy as np

from .adaptation_law import disturbance_step, observer_error_step, project
from .basis import working_precision
from .layout import Layout, aux_layout, controller_state_layout, diag_layout, loop_state_layout
from .model import _e_n, rk4
from .predictors import PredictorStep, predictor_kind
from .startup import startup_flags

__all__ = [
    "controller_layout",
    "loop_layout",
    "controller_step",
    "plant_step",
    "loop_step",
    "loop_rollout",
    "LoopRollout",
    "NETWORK_ROWS",
    "network_bounds",
    "initial_controller_state",
    "estimate_copies",
    "initial_loop_state",
]

CACHE_SIZE = 32
"""How many built Functions ``_cached`` keeps (least recently used dropped first)."""

_CACHE: OrderedDict[tuple, ca.Function] = OrderedDict()


def _cached(what: str, design, build, *args):
    """``build()`` once per (what, design hash, predictor entry, args), kept in a bounded LRU cache."""
    # the predictor's registry entry is part of the key: the design hash covers its name, not its code
    key = (what, design.hash, predictor_kind(design.predictor.kind), *args)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    value = build()
    _CACHE[key] = value
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return value


def network_bounds(design, networked: bool = True) -> tuple[int, int]:
    """The delay bounds (A_sc, A_ca) in samples the time-stamped loop is sized by.

    Parameters
    ----------
    design : Design
    networked : bool
        False: the nominal delays (m_sc, m_ca), the loop without ``[network]``.

    Returns
    -------
    (int, int)
        ``network.T_sc_max / h`` and ``network.T_ca_max / h`` (the nominal delays where not given or without a
        ``[network]`` table).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> network_bounds(pendulum_design().with_(network={"T_sc_max": 0.06}))
    (60, 50)
    """
    tm = design.timing
    if not networked or design.network is None:
        return tm.m_sc, tm.m_ca
    return design.network.bound_samples(tm)


def _older_inputs(design, networked: bool) -> int:
    """A_sc - m_sc: how many controls before the horizon the time-stamped controller keeps (``uold``)."""
    return network_bounds(design, networked)[0] - design.timing.m_sc


def controller_layout(design, networked: bool = False) -> Layout:
    """The controller state of ``design``: the shared fields, then its predictor kind's own.

    Parameters
    ----------
    design : Design
    networked : bool
        The time-stamped controller (``controller_step(design, networked=True)``): with a time-varying sensor
        delay it keeps ``uold`` and ``lag`` too.

    Returns
    -------
    Layout
        ``controller_state_layout`` with the kind's ``state_fields``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> controller_layout(pendulum_design().with_(predictor={"kind": "smith"})).names
    ('xi_hat', 'zeta', 'W', 'ubuf', 'zbuf')
    """
    own = predictor_kind(design.predictor.kind).state_fields(design)
    hold = design.timing.startup == "hold"
    return controller_state_layout(
        design.n, design.regressor_size, design.timing.M, own,
        filter_states=design.adaptation.law == "observer_error", disturbance=design.observer.estimates_disturbance,
        started=hold, age=hold and design.timing.settle_steps > 0, offset=bool(design.controller.shaping_poles),
        older_inputs=_older_inputs(design, networked))


def loop_layout(design, networked: bool = False) -> Layout:
    """The loop state of ``design``: plant, controller, both delay lines (and the sensor line's fill count).

    Parameters
    ----------
    design : Design
    networked : bool
        The time-stamped loop (``loop_step(design, networked=True)``): lines as long as the delay bounds, the
        time-stamped controller and the actuator's held input ``uheld``.

    Returns
    -------
    Layout

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> loop_layout(pendulum_design()).sizes[2:]
    (50, 50)
    """
    tm = design.timing
    if networked:
        A_sc, A_ca = network_bounds(design)
        return loop_state_layout(design.n, controller_layout(design, True), A_sc, A_ca, held_input=True)
    return loop_state_layout(design.n, controller_layout(design), tm.m_sc, tm.m_ca, _counts_fill(design))


def _counts_fill(design) -> bool:
    """The loop keeps ``yfilled``: the sensor line starts empty ("hold") and has slots."""
    return design.timing.startup == "hold" and design.timing.m_sc > 0


def _shift_in(new, line):
    """A shift register of len(line) entries after step k: [new, line[:-1]] (empty stays empty)."""
    return ca.vertcat(new, line)[: line.shape[0]]


def _sat(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def _control_law(design, model, x_p, r, d_c=None):
    n = design.n
    ctl = design.controller
    plant = design.plant
    e_c = x_p - r[:n]
    Lam = ca.DM(ctl.Lambda)
    s = ca.dot(Lam, e_c)
    sgn = plant.g_sign
    g_raw = model.g_hat(x_p)
    g_clip = sgn * _sat(sgn * g_raw, ctl.g_lo, plant.g_d(x_p))
    f_hat = model.f_hat(x_p)
    shaping = 0
    for i in range(n - 1):
        shaping = shaping + ctl.lam[i] * e_c[i + 1]
    known = -f_hat if d_c is None else -f_hat - d_c
    u_raw = (known + r[n] - shaping - ctl.k * s) / g_clip
    u = _sat(u_raw, -plant.u_max, plant.u_max)
    return u, u_raw, g_clip, f_hat, s


def _select(candidates, index):
    """candidates[index] for a symbolic integer-valued index (clipped to the list; exact, no arithmetic)."""
    out = candidates[-1]
    for i in reversed(range(len(candidates) - 1)):
        out = ca.if_else(index < i + 0.5, candidates[i], out)
    return out


def _span(design, model, z, U, first, count, extra=None):
    """z advanced over ``count`` samples (symbolic, 0 gives z) whose inputs are U[first .. first + count - 1].

    One stretch of ``timing.rk4_substeps`` RK4 steps over count h with the mean of those inputs held, as a
    rollout block; only the entries U[M:] (the older inputs, ``uold``) can be in the stretch.
    """
    M = design.timing.M
    total = 0
    for i in range(M, U.shape[0]):
        total = total + ca.if_else((i > first - 0.5) * (i < first + count - 0.5), U[i], 0)
    held = model.held(total / ca.fmax(count, 1))
    f = held if extra is None else (lambda x: held(x) + extra)
    return rk4(f, z, count * design.timing.h, design.timing.rk4_substeps)


def _build_controller_step(design, networked: bool = False) -> ca.Function:
    n, M = design.n, design.timing.M
    h = design.timing.h
    q = design.timing.rk4_substeps
    kind = predictor_kind(design.predictor.kind)
    lay = controller_layout(design, networked)
    eso = design.observer.estimates_disturbance
    m_sc, m_ca = design.timing.m_sc, design.timing.m_ca
    older = _older_inputs(design, networked)  # > 0: time-varying sensor delay, the estimate's age varies

    y_m = ca.SX.sym("y_m")
    r = ca.SX.sym("ref", n + 1)
    valid = ca.SX.sym("valid")
    age = ca.SX.sym("age")
    state = ca.SX.sym("state", lay.size)
    fields = lay.unpack(state)
    xi, W, ubuf = fields["xi_hat"], fields["W"], fields["ubuf"]

    start = startup_flags(design, fields, valid)
    if start.hold:
        xi = ca.if_else(start.first, ca.vertcat(y_m, xi[1:]), xi)  # the first measurement sets xi_hat_1
    model = kind.model(design, W)
    L = ca.DM(design.output_injection)
    y_tilde = ca.if_else(valid > 0.5, y_m - xi[0], 0)
    d_hat = d_c = None
    if eso:
        d_hat = fields["d_hat"]
        d_max = design.observer.d_max
        d_c = d_hat if d_max == math.inf else _sat(d_hat, -d_max, d_max)

    if older:
        # the newest measurement y(t_k - a h), m_sc <= a <= A_sc, is at least as new as the estimate (age lag):
        # catch the estimate up to it, then predict over a + m_ca samples; without one, predict over lag + m_ca
        A_sc = m_sc + older
        lag = fields["lag"]
        U = ca.vertcat(ubuf, fields["uold"])  # U[i] = u_{k-1-i}, A_sc + m_ca entries
        g = ca.if_else(valid > 0.5, ca.fmin(ca.fmax(age, m_sc), lag), lag)
        extra = None if d_c is None else _e_n(n) * d_c
        xi = _span(design, model, xi, U, g + m_ca, lag - g, extra)
        y_tilde = ca.if_else(valid > 0.5, y_m - xi[0], 0)
        head = _span(design, model, xi, U, M, g - m_sc, extra)
    u_chrono = [ubuf[i] for i in reversed(range(M))]  # u_{k-M}, ..., u_{k-1}
    own = {name: fields[name] for name, _ in kind.state_fields(design)}
    pstep = PredictorStep(design, model, head if older else xi, u_chrono, y_tilde, own, d_c)
    x_p = kind.predict(pstep)

    ref, offset_next = r, None
    if design.controller.shaping_poles:
        # o = x_p - x_d at the step control starts, then o <- expm(A h) o; the law tracks (x_d + o, y_d^(n) + (A o)_n)
        shaping = design.shaping
        offset = ca.if_else(start.first_on, x_p - r[:n], fields["offset"])
        ref = ca.vertcat(r[:n] + offset, r[n] + ca.mtimes(ca.DM(shaping.A[-1:, :]), offset))
        offset_next = ca.if_else(start.control_on, ca.mtimes(ca.DM(shaping.Phi), offset), fields["offset"])
    u, u_raw, g_clip, f_hat, s = _control_law(design, model, x_p, ref, d_c)
    if start.hold:
        u = ca.if_else(start.control_on, u, 0)
    v = ubuf[M - 1] if M > 0 else u
    if older:
        v = _select([u] + [U[i] for i in range(U.shape[0])], g + m_ca)  # the input applied at t_k - g h

    held = model.held(v)
    observed = held if not eso else (lambda x: held(x) + _e_n(n) * d_hat)
    xi_next = rk4(observed, xi, h, q) + h * L * y_tilde
    if design.adaptation.law == "observer_error":
        zeta = ca.reshape(fields["zeta"], n - 1, design.regressor_size) if n > 1 else None
        learn, zeta_next = observer_error_step(design, xi, v, y_tilde, zeta)
    else:
        learn, zeta_next = disturbance_step(design, xi, v, d_c), None
    W_next = W if kind.oracle else project(design, W, learn)
    if start.hold:
        W_next = ca.if_else(start.control_on, W_next, W)

    nxt = dict(xi_hat=xi_next, W=W_next, ubuf=_shift_in(u, ubuf), **kind.update(pstep, u))
    if zeta_next is not None:
        nxt["zeta"] = zeta_next
    if eso:
        nxt["d_hat"] = d_hat + h * design.eso.l_d * y_tilde
    if offset_next is not None:
        nxt["offset"] = offset_next
    if older:
        # without a new measurement the estimate waits (its age grows) until the bound, then runs open loop;
        # the weights, filters and disturbance estimate live on the estimate's time axis and wait with it
        moves = ca.fmax(valid > 0.5, lag > A_sc - 0.5)
        for name in ("xi_hat", "W", "zeta", "d_hat"):
            if name in nxt:
                nxt[name] = ca.if_else(moves, ca.vec(nxt[name]), ca.vec(fields[name]))
        nxt["lag"] = ca.if_else(valid > 0.5, g, ca.fmin(lag + 1, A_sc))
        U_next = _shift_in(u, U)
        nxt["ubuf"], nxt["uold"] = U_next[:M], U_next[M:]
    if start.hold:
        # until the first valid sample nothing moves but the input buffer (which takes u = 0)
        nxt = {name: value if name == "ubuf" else ca.if_else(start.started, ca.vec(value), fields[name])
               for name, value in nxt.items()}
        nxt.update(start.next_fields)
    state_next = lay.pack_sx(**nxt)
    aux = aux_layout(n).pack_sx(x_p=x_p, y_tilde=y_tilde, u_raw=u_raw, g_hat=g_clip, f_hat=f_hat, s=s)
    u, state_next, aux = ca.cse([u, state_next, aux])
    if networked:
        return ca.Function("ncs_network_controller_step", [y_m, r, valid, age, state], [u, state_next, aux],
                           ["y_m", "ref", "valid", "age", "state"], ["u", "state_next", "aux"])
    return ca.Function(
        "ncs_controller_step",
        [y_m, r, valid, state],
        [u, state_next, aux],
        ["y_m", "ref", "valid", "state"],
        ["u", "state_next", "aux"],
    )


def controller_step(design, real: str = "double", networked: bool = False) -> ca.Function:
    """One controller step as a CasADi Function (the module docstring's equations).

    Parameters
    ----------
    design : Design
    real : {"double", "float"}
        The scalar type of the code that will evaluate it: float generated code needs the RBF
        clamps of ``EXP_RANGES["float"]`` (``working_precision``). CasADi itself evaluates in double.
    networked : bool
        The time-stamped controller: one more input, ``age``, the age a of y_m in samples (the module
        docstring's time-stamped step); its state is ``controller_layout(design, networked=True)``.

    Returns
    -------
    casadi.Function
        ``(y_m, ref, valid, state) -> (u, state_next, aux)``: y_m = y(t_k - T_sc), ref the (n+1)-vector of
        ``ReferenceSettings.vector``, ``valid = 0`` marks a dropped sample, state and state_next in
        ``controller_layout``, aux in ``aux_layout``. Built once per design (bounded cache). With
        ``networked``: ``(y_m, ref, valid, age, state) -> (u, state_next, aux)``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> u, nxt, aux = controller_step(d)(0.05, d.reference.vector(0.0, d.n), 1.0, initial_controller_state(d))
    >>> nxt.shape[0] == controller_layout(d).size
    True
    """
    def build():
        with working_precision(real):
            return _build_controller_step(design, networked)

    if networked:
        return _cached("network_controller", design, build, real)
    return _cached("controller", design, build, real)


def _build_plant_step(design) -> ca.Function:
    plant = design.plant
    x = ca.SX.sym("x", design.n)
    u = ca.SX.sym("u")
    d = ca.SX.sym("d")
    x_next = rk4(lambda z: plant.dynamics(z, u, d), x, design.timing.h, design.timing.rk4_substeps)
    x_next = ca.cse(x_next)  # f and g share their trigonometric terms
    return ca.Function("ncs_plant_step", [x, u, d], [x_next], ["x", "u", "d"], ["x_next"])


def plant_step(design) -> ca.Function:
    """The plant over one period as a CasADi Function: RK4 with u and d held (zero-order hold).

    Parameters
    ----------
    design : Design

    Returns
    -------
    casadi.Function
        ``(x, u, d) -> x_next`` (``timing.rk4_substeps`` RK4 steps over h).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> float(plant_step(pendulum_design())([0.0, 0.0], 0.0, 0.0)[0])
    0.0
    """
    return _cached("plant", design, lambda: _build_plant_step(design))


def _diag(n, clay, c, aux, u, u_applied, y_m, x):
    """The diagnostics of one loop step (``diag_layout``) from the controller state c and its aux output."""
    al = aux_layout(n)
    return diag_layout(n).pack_sx(
        u=u, u_applied=u_applied, y_m=y_m, x=x, xi_hat=clay.get(c, "xi_hat"), x_p=al.get(aux, "x_p"),
        y_tilde=al.get(aux, "y_tilde"), u_raw=al.get(aux, "u_raw"), g_hat=al.get(aux, "g_hat"), s=al.get(aux, "s"),
        W_norm=ca.norm_2(clay.get(c, "W")))


def _build_loop_step(design, with_valid: bool) -> ca.Function:
    n, m_sc, m_ca = design.n, design.timing.m_sc, design.timing.m_ca
    lay = loop_layout(design)
    clay = controller_layout(design)
    ctrl = controller_step(design)
    pstep = plant_step(design)
    state = ca.SX.sym("loop_state", lay.size)
    drive = ca.SX.sym("ref_valid" if with_valid else "ref", n + 2 if with_valid else n + 1)
    r = drive[: n + 1] if with_valid else drive
    d = ca.SX.sym("d")
    x = lay.get(state, "x")
    c = lay.get(state, "ctrl")
    yline = lay.get(state, "yline")
    uline = lay.get(state, "uline")
    y_now = x[0]
    y_m = yline[m_sc - 1] if m_sc > 0 else y_now
    valid = drive[n + 1] if with_valid else 1.0
    fields = {}
    if _counts_fill(design):
        # the sensor line starts empty: no measurement arrives before step m_sc
        filled = lay.get(state, "yfilled")
        valid = ca.if_else(filled > m_sc - 0.5, valid, 0)
        fields["yfilled"] = ca.fmin(filled + 1, m_sc)
    u, c_next, aux = ctrl(y_m, r, valid, c)
    u_applied = uline[m_ca - 1] if m_ca > 0 else u
    x_next = pstep(x, u_applied, d)
    state_next = lay.pack_sx(x=x_next, ctrl=c_next, yline=_shift_in(y_now, yline), uline=_shift_in(u, uline),
                             **fields)
    diag = _diag(n, clay, c, aux, u, u_applied, y_m, x)
    state_next, diag = ca.cse([state_next, diag])
    ref_name = "ref_valid" if with_valid else "ref"
    return ca.Function("ncs_loop_step", [state, drive, d], [state_next, diag], ["state", ref_name, "d"],
                       ["state_next", "diag"])


NETWORK_ROWS = ("sensor_age", "sensor_new", "actuator_age", "actuator_new")
"""The rows the time-stamped loop step takes after the reference, one column per sample: the age (samples) of
the newest measurement the controller holds and whether it is new at this step, the age of the newest control
the actuator holds and whether it is new."""


def _build_network_loop_step(design) -> ca.Function:
    n, m_sc, m_ca = design.n, design.timing.m_sc, design.timing.m_ca
    A_sc, A_ca = network_bounds(design)
    lay = loop_layout(design, networked=True)
    clay = controller_layout(design, networked=True)
    ctrl = controller_step(design, networked=True)
    pstep = plant_step(design)
    state = ca.SX.sym("loop_state", lay.size)
    drive = ca.SX.sym("ref_network", n + 1 + len(NETWORK_ROWS))
    r = drive[: n + 1]
    s_age, s_new, a_age, a_new = (drive[n + 1 + i] for i in range(len(NETWORK_ROWS)))
    d = ca.SX.sym("d")
    x = lay.get(state, "x")
    c = lay.get(state, "ctrl")
    yline = lay.get(state, "yline")
    uline = lay.get(state, "uline")
    y_now = x[0]
    # the receiver keeps the newest packet: y(t_k - a h) (a selects the sensor line), u_{k-b} (b the actuator's)
    a = ca.fmin(ca.fmax(s_age, m_sc), A_sc)
    y_m = _select([y_now] + [yline[i] for i in range(A_sc)], a)
    u, c_next, aux = ctrl(y_m, r, s_new, a, c)
    b = ca.fmin(ca.fmax(a_age, m_ca), A_ca)
    newest = _select([u] + [uline[i] for i in range(A_ca)], b)
    u_applied = ca.if_else(a_new > 0.5, newest, lay.get(state, "uheld"))  # no new control: hold the last one
    x_next = pstep(x, u_applied, d)
    state_next = lay.pack_sx(x=x_next, ctrl=c_next, yline=_shift_in(y_now, yline), uline=_shift_in(u, uline),
                             uheld=u_applied)
    diag = _diag(n, clay, c, aux, u, u_applied, y_m, x)
    state_next, diag = ca.cse([state_next, diag])
    return ca.Function("ncs_network_loop_step", [state, drive, d], [state_next, diag], ["state", "ref_network", "d"],
                       ["state_next", "diag"])


def loop_step(design, with_valid: bool = False, networked: bool = False) -> ca.Function:
    """One sample of the networked loop as a CasADi Function: controller, both delay lines, plant.

    Parameters
    ----------
    design : Design
    with_valid : bool
        Take the validity of each step's measurement as an input: the reference vector gets one more entry,
        valid_k (1: the measurement arrives, 0: it is dropped). Without it every measurement that the sensor
        line holds arrives.
    networked : bool
        The time-stamped loop of a time-varying, lossy network: the reference vector gets the rows
        ``NETWORK_ROWS`` (n + 5 entries; ``with_valid`` is then ignored, ``sensor_new`` is the validity). The
        controller uses the newest measurement, y(t_k - a h) with a = ``sensor_age``, and predicts over its age
        (``controller_step(..., networked=True)``); the actuator applies u_{k-b}, b = ``actuator_age``, when
        ``actuator_new`` and else holds its last input. The lines are as long as the delay bounds
        (``network_bounds``); ages are clipped to [nominal, bound].

    Returns
    -------
    casadi.Function
        ``(loop_state, ref_k, d_k) -> (loop_state_next, diag_k)``, the state in ``loop_layout``, the
        diagnostics in ``diag_layout``; with ``with_valid`` the second input is ``(ref_k, valid_k)`` (n + 2
        entries).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> loop_step(d).size1_out(1) == diag_layout(d.n).size
    True
    >>> loop_step(d, with_valid=True).size1_in(1)
    4
    >>> loop_step(d, networked=True).size1_in(1)
    7
    """
    if networked:
        return _cached("network_loop", design, lambda: _build_network_loop_step(design))
    return _cached("loop", design, lambda: _build_loop_step(design, bool(with_valid)), bool(with_valid))


class LoopRollout:
    """The loop over ``steps`` samples: ``(state0, R, D) -> (states, diags)`` as numpy arrays.

    R is (n+1) x N (reference vectors; n+2 rows with ``with_valid``, the last one valid_k), D is 1 x N
    (disturbance samples). Column k of ``states``
    is the loop state after step k, column k of ``diags`` the diagnostics of step k
    (``diag_layout``). The work is done by ``chunk``, a CasADi ``mapaccum`` of ``loop_step`` over
    at most ``CHUNK`` samples, called repeatedly: building one mapaccum over all N samples costs
    superlinear time in N (about 8 s for N = 20000 on the pendulum, 0.3 s for 1000).

    Parameters
    ----------
    design : Design
    steps : int
        Number of samples N (>= 1).
    with_valid : bool
        The loop step of ``loop_step(design, with_valid=True)``.
    networked : bool
        The time-stamped loop step (``loop_step(design, networked=True)``; R has the rows ``NETWORK_ROWS`` last).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> t = np.arange(10) * d.timing.h
    >>> states, diags = LoopRollout(d, 10)(initial_loop_state(d), d.reference.vector(t, d.n), np.zeros((1, 10)))
    >>> states.shape == (loop_layout(d).size, 10), diags.shape == (diag_layout(d.n).size, 10)
    (True, True)
    """

    CHUNK = 1000

    def __init__(self, design, steps: int, with_valid: bool = False, networked: bool = False):
        if int(steps) != steps or steps < 1:
            raise ValueError(f"steps = {steps!r}: need an integer >= 1")
        self.steps = int(steps)
        self.size = min(self.CHUNK, self.steps)
        with_valid = bool(with_valid)
        networked = bool(networked)

        def chunk(size):
            if networked:
                return _cached("network_mapaccum", design,
                               lambda: loop_step(design, networked=True).mapaccum("ncs_rollout", size), size)
            return _cached("mapaccum", design,
                           lambda: loop_step(design, with_valid).mapaccum("ncs_rollout", size), size, with_valid)

        self.chunk = chunk(self.size)
        self._tail = None
        rest = self.steps % self.size
        if rest:
            self._tail = chunk(rest)

    def __call__(self, state0, R, D):
        """Run the loop from ``state0``.

        Parameters
        ----------
        state0 : array_like
            Loop state before the first sample (``loop_layout``).
        R : (n+1, N) array
            Reference vectors, one column per sample (n+2 rows with ``with_valid``: the last is valid_k).
        D : (1, N) array
            Disturbance samples.

        Returns
        -------
        (states, diags) : numpy arrays
            Column k: the loop state after step k, and the diagnostics of step k.
        """
        R = np.atleast_2d(np.asarray(R, dtype=float))
        D = np.atleast_2d(np.asarray(D, dtype=float))
        if R.shape[1] != self.steps or D.shape[1] != self.steps:
            raise ValueError(f"reference/disturbance have {R.shape[1]}/{D.shape[1]} columns; rollout has {self.steps} steps")
        states, diags = [], []
        s = ca.DM(np.asarray(state0, dtype=float))
        k = 0
        while k < self.steps:
            fun = self.chunk if self.steps - k >= self.size else self._tail
            width = fun.size2_in(1)
            X, G = fun(s, R[:, k:k + width], D[:, k:k + width])
            states.append(np.array(X))
            diags.append(np.array(G))
            s = X[:, -1]
            k += width
        return np.hstack(states), np.hstack(diags)


def loop_rollout(design, steps: int, with_valid: bool = False, networked: bool = False) -> LoopRollout:
    """The loop over ``steps`` samples via ``mapaccum``.

    Parameters
    ----------
    design : Design
    steps : int
        Number of samples.
    with_valid : bool
        Each step's measurement validity is the last row of R (``loop_step``).
    networked : bool
        The time-stamped loop (``loop_step(design, networked=True)``).

    Returns
    -------
    LoopRollout

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> loop_rollout(pendulum_design(), 2500).size
    1000
    """
    return LoopRollout(design, steps, with_valid, networked)


def initial_controller_state(design, xhat0=None, W0=None, networked: bool = False) -> np.ndarray:
    """The controller at rest: xi_hat = xhat0, zero filters, W = W0, empty buffers, the predictor's initial state.

    The fields of the options are zero: d_hat, started (not started), age, offset.

    Parameters
    ----------
    design : Design
    xhat0 : array_like, optional
        Initial estimate (default the scenario's).
    W0 : array_like, optional
        Initial weights (default the prior).
    networked : bool
        The time-stamped controller's state (its estimate's age ``lag`` starts at m_sc, ``uold`` at 0).

    Returns
    -------
    numpy.ndarray
        In ``controller_layout(design, networked)``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(predictor={"kind": "smith", "block": 1}, timing={"T": 0.002})
    >>> controller_layout(d).get(initial_controller_state(d, xhat0=[0.1, 0.0]), "zbuf").tolist()
    [0.1, 0.0, 0.1, 0.0, 0.1, 0.0, 0.1, 0.0, 0.1, 0.0]
    """
    lay = controller_layout(design, networked)
    xhat0 = design.xhat0 if xhat0 is None else np.asarray(xhat0, dtype=float)
    W0 = design.prior if W0 is None else np.asarray(W0, dtype=float)
    own = predictor_kind(design.predictor.kind).initial(design, xhat0)
    values = {name: np.zeros(size) for name, size in zip(lay.names, lay.sizes)}
    values.update(xi_hat=xhat0, W=W0, **own)
    if "lag" in lay.names:
        values["lag"] = np.array([float(design.timing.m_sc)])
    return lay.pack(**values)


def estimate_copies(design, networked: bool = False) -> np.ndarray:
    """Where the controller state at rest copies the initial estimate: the entries ``xhat0`` sets.

    ``initial_controller_state(design, xhat0)`` is ``initial_controller_state(design, 0)`` with entry j
    replaced by ``xhat0[index[j]]`` wherever ``index[j] >= 0`` (``xi_hat``, and a predictor's fields
    that start at the estimate, e.g. the Smith ``zbuf``). Generated C sets a state from a run-time
    estimate with this table instead of knowing the predictor kind.

    Parameters
    ----------
    design : Design
    networked : bool
        The time-stamped controller's state (``initial_controller_state(..., networked=True)``).

    Returns
    -------
    numpy.ndarray of int
        One index per controller-state entry, -1 where the entry does not depend on xhat0.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(predictor={"kind": "smith", "block": 1}, timing={"T": 0.001})
    >>> index = estimate_copies(d)
    >>> index[:2].tolist(), index[controller_layout(d).slice("zbuf")].tolist()
    ([0, 1], [0, 1, 0, 1, 0, 1])
    """
    n = design.n
    if networked:
        def at_rest(xhat0):
            return initial_controller_state(design, xhat0, networked=True)
    else:
        def at_rest(xhat0):
            return initial_controller_state(design, xhat0)
    base = at_rest(np.zeros(n))
    index = np.full(base.size, -1)
    for i in range(n):
        changed = at_rest(np.eye(n)[i]) != base
        if np.any(changed & (index >= 0)):
            raise ValueError(f"predictor.kind = {design.predictor.kind!r}: a state entry at rest depends on more "
                             "than one entry of xhat0, so it is not a copy of the estimate")
        index[changed] = i
    probe = np.linspace(0.3, 0.7, n) + np.pi  # any estimate: the table must reproduce it exactly
    rebuilt = np.where(index >= 0, probe[np.maximum(index, 0)], base)
    if not np.array_equal(rebuilt, at_rest(probe)):
        raise ValueError(f"predictor.kind = {design.predictor.kind!r}: its state at rest is not a copy of xhat0 "
                         "entry by entry")
    return index


def initial_loop_state(design, x0=None, xhat0=None, W0=None, networked: bool = False) -> np.ndarray:
    """The loop at t = 0: plant at x0, controller at rest, sensor line filled with y(0), actuator line with 0.

    With ``timing.startup = "hold"`` the sensor line starts empty instead (``yfilled = 0``, its slots 0): the
    first measurement reaches the controller at step m_sc.

    Parameters
    ----------
    design : Design
    x0 : array_like, optional
        The plant's state at t = 0; its first entry fills the sensor line (default ``design.x0``).
    xhat0, W0 : array_like, optional
        The controller's initial estimate and weights, as in ``initial_controller_state``.
    networked : bool
        The time-stamped loop's state (lines as long as the bounds, ``uheld`` = 0).

    Returns
    -------
    numpy.ndarray
        In ``loop_layout(design, networked)``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> loop_layout(d).get(initial_loop_state(d, x0=[0.2, 0.0]), "yline")[:3].tolist()
    [0.2, 0.2, 0.2]
    """
    x0 = design.x0 if x0 is None else np.asarray(x0, dtype=float)
    tm = design.timing
    fill = x0[0] if tm.startup == "fill" else 0.0
    if networked:
        A_sc, A_ca = network_bounds(design)
        return loop_layout(design, True).pack(x=x0, ctrl=initial_controller_state(design, xhat0, W0, True),
                                              yline=np.full(A_sc, fill), uline=np.zeros(A_ca), uheld=np.zeros(1))
    extra = {"yfilled": 0.0} if _counts_fill(design) else {}
    return loop_layout(design).pack(
        x=x0, ctrl=initial_controller_state(design, xhat0, W0), yline=np.full(tm.m_sc, fill),
        uline=np.zeros(tm.m_ca), **extra
    )
