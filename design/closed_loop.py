"""The symbolic discrete-time closed loop as CasADi Functions (period h, T = m h).

One controller step at t_k (``controller_step``), given y_m = y(t_k - T) and the reference
r_k = (y_d, y_d', ..., y_d^(n)) at t_k::

    y~     = valid * (y_m - c^T xi_hat)                               innovation
    x_p    = predictor(xi_hat, ubuf, y~)                              estimate of x(t_k + T)
    u      = sat_umax([-f_hat(x_p) + y_d^(n) - sum lam_i e_{c,i+1} - k s] / clip(g_hat(x_p)))
    v      = u_{k-2m}  (= u when m = 0)                               input of xi
    xi_hat <- RK4_h(A_s xi + b[g_c v + W^T psi(xi, v)]) + h L y~       discrete observer
    zeta   <- zeta + h (A_N zeta + B_N psi^T)                         filter N(s)^-1, Euler
    W      <- Proj(W + h gamma [psi_f y~ - sigma (W - W0)])           psi_f = C_N zeta
    ubuf   <- [u, ubuf[:-1]]

Predictors (``predictor.kind``) are the registered kinds of ``design.predictors``: each computes x_p
and may keep controller-state fields of its own (the classic Smith predictor's ``zbuf``). The
shipped ones:

- ``rollout``: Z(0) = xi_hat, integrate the NN model over 2T with the stored inputs in
  ``blocks`` blocks (each ``rk4_substeps`` RK4 steps over its r = 2m/blocks samples, with the mean input of
  its samples), x_p = Z(2T).
- ``rollout_innovation``: the same with L y~ added to the model over the whole horizon.
- ``smith``: x_p = z_k + xi_hat - z_{k-2m}, z the delay-free NN model driven by u.
- ``none``: x_p = xi_hat (no delay compensation).
- ``true_model``: oracle baseline (an oracle kind); observer, rollout and control law use the plant's own f, g
  and no weights are learned.

The innovation enters after the model propagation (h L y~, not inside RK4), so that with a
perfect model and a perfect estimate the observer reproduces the plant's RK4 step exactly.
"""
from __future__ import annotations

from collections import OrderedDict

import casadi as ca
import numpy as np

from .basis import working_precision
from .layout import Layout, aux_layout, controller_state_layout, diag_layout, loop_state_layout
from .model import regressor, rk4
from .predictors import PredictorStep, predictor_kind

__all__ = [
    "controller_layout",
    "loop_layout",
    "controller_step",
    "plant_step",
    "loop_step",
    "loop_rollout",
    "LoopRollout",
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


def controller_layout(design) -> Layout:
    """The controller state of ``design``: the shared fields, then its predictor kind's own.

    Parameters
    ----------
    design : Design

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
    return controller_state_layout(design.n, design.regressor_size, design.timing.m, own)


def loop_layout(design) -> Layout:
    """The loop state of ``design``: plant, controller and both delay lines.

    Parameters
    ----------
    design : Design

    Returns
    -------
    Layout

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> loop_layout(pendulum_design()).sizes[2:]
    (50, 50)
    """
    return loop_state_layout(design.n, controller_layout(design), design.timing.m)


def _shift_in(new, line):
    """A shift register of len(line) entries after step k: [new, line[:-1]] (empty stays empty)."""
    return ca.vertcat(new, line)[: line.shape[0]]


def _sat(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def _control_law(design, model, x_p, r):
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
    u_raw = (-f_hat + r[n] - shaping - ctl.k * s) / g_clip
    u = _sat(u_raw, -plant.u_max, plant.u_max)
    return u, u_raw, g_clip, f_hat, s


def _build_controller_step(design) -> ca.Function:
    n, p, m = design.n, design.regressor_size, design.timing.m
    h = design.timing.h
    q = design.timing.rk4_substeps
    kind = predictor_kind(design.predictor.kind)
    lay = controller_layout(design)
    g = design.gains
    ad = design.adaptation

    y_m = ca.SX.sym("y_m")
    r = ca.SX.sym("ref", n + 1)
    valid = ca.SX.sym("valid")
    state = ca.SX.sym("state", lay.size)
    xi = lay.get(state, "xi_hat")
    zeta = ca.reshape(lay.get(state, "zeta"), n - 1, p) if n > 1 else None
    W = lay.get(state, "W")
    ubuf = lay.get(state, "ubuf")

    model = kind.model(design, W)
    L = ca.DM(g.L)
    y_tilde = ca.if_else(valid > 0.5, y_m - xi[0], 0)

    u_chrono = [ubuf[i] for i in reversed(range(2 * m))]  # u_{k-2m}, ..., u_{k-1}
    own = {name: lay.get(state, name) for name, _ in kind.state_fields(design)}
    pstep = PredictorStep(design, model, xi, u_chrono, y_tilde, own)
    x_p = kind.predict(pstep)

    u, u_raw, g_clip, f_hat, s = _control_law(design, model, x_p, r)
    v = ubuf[2 * m - 1] if m > 0 else u

    xi_next = rk4(model.held(v), xi, h, q) + h * L * y_tilde
    # the filter and the adaptation law of the docstring, with the constants folded:
    # zeta <- (I + h A_N) zeta + (h B_N) psi^T, where (h B_N) psi^T = [h B_N Phi^T, (h B_N v) Phi^T];
    # W - W0 <- (1 - h gamma sigma)(W - W0) + (h gamma y~) psi_f, psi_f = C_N zeta; then the projection
    step = h * ad.gamma
    if n > 1:
        A_bar, B_bar = ca.DM(np.eye(n - 1) + h * g.A_N), ca.DM(h * g.B_N)
        C_N = ca.DM(g.C_N).T
        learn_drive = ca.mtimes((step * y_tilde) * C_N, zeta).T
        phi_t = design.basis.phi(xi).T
        drive = ca.mtimes(B_bar, phi_t)
        if ad.learn == "f_and_g":
            drive = ca.horzcat(drive, ca.mtimes(B_bar * v, phi_t))
        zeta_next = ca.mtimes(A_bar, zeta) + drive
    else:
        learn_drive = (step * y_tilde) * regressor(design, xi, v)
        zeta_next = ca.SX(0, 1)
    if kind.oracle:
        W_next = W
    else:
        W0 = ca.DM(design.prior)
        dW = (1.0 - step * ad.sigma) * (W - W0) + learn_drive
        if ad.projection == "box":
            W_next = W0 + _sat(dW, -ad.rho, ad.rho)
        else:
            W_next = W0 + dW * (ad.rho / ca.fmax(ca.norm_2(dW), ad.rho))

    state_next = lay.pack_sx(xi_hat=xi_next, zeta=zeta_next, W=W_next, ubuf=_shift_in(u, ubuf),
                             **kind.update(pstep, u))
    aux = aux_layout(n).pack_sx(x_p=x_p, y_tilde=y_tilde, u_raw=u_raw, g_hat=g_clip, f_hat=f_hat, s=s)
    u, state_next, aux = ca.cse([u, state_next, aux])
    return ca.Function(
        "ncs_controller_step",
        [y_m, r, valid, state],
        [u, state_next, aux],
        ["y_m", "ref", "valid", "state"],
        ["u", "state_next", "aux"],
    )


def controller_step(design, real: str = "double") -> ca.Function:
    """One controller step as a CasADi Function (the module docstring's equations).

    Parameters
    ----------
    design : Design
    real : {"double", "float"}
        The scalar type of the code that will evaluate it: float generated code needs the RBF
        clamps of ``EXP_RANGES["float"]`` (``working_precision``). CasADi itself evaluates in double.

    Returns
    -------
    casadi.Function
        ``(y_m, ref, valid, state) -> (u, state_next, aux)``: y_m = y(t_k - T), ref the (n+1)-vector of
        ``ReferenceSettings.vector``, ``valid = 0`` marks a dropped sample, state and state_next in
        ``controller_layout``, aux in ``aux_layout``. Built once per design (bounded cache).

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
            return _build_controller_step(design)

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


def _build_loop_step(design) -> ca.Function:
    n, m = design.n, design.timing.m
    lay = loop_layout(design)
    clay = controller_layout(design)
    ctrl = controller_step(design)
    pstep = plant_step(design)
    state = ca.SX.sym("loop_state", lay.size)
    r = ca.SX.sym("ref", n + 1)
    d = ca.SX.sym("d")
    x = lay.get(state, "x")
    c = lay.get(state, "ctrl")
    yline = lay.get(state, "yline")
    uline = lay.get(state, "uline")
    y_now = x[0]
    y_m = yline[m - 1] if m > 0 else y_now
    u, c_next, aux = ctrl(y_m, r, 1.0, c)
    u_applied = uline[m - 1] if m > 0 else u
    x_next = pstep(x, u_applied, d)
    state_next = lay.pack_sx(x=x_next, ctrl=c_next, yline=_shift_in(y_now, yline), uline=_shift_in(u, uline))
    al = aux_layout(n)
    diag = diag_layout(n).pack_sx(
        u=u, u_applied=u_applied, y_m=y_m, x=x, xi_hat=clay.get(c, "xi_hat"), x_p=al.get(aux, "x_p"),
        y_tilde=al.get(aux, "y_tilde"), u_raw=al.get(aux, "u_raw"), g_hat=al.get(aux, "g_hat"), s=al.get(aux, "s"),
        W_norm=ca.norm_2(clay.get(c, "W")))
    state_next, diag = ca.cse([state_next, diag])
    return ca.Function("ncs_loop_step", [state, r, d], [state_next, diag], ["state", "ref", "d"],
                       ["state_next", "diag"])


def loop_step(design) -> ca.Function:
    """One sample of the networked loop as a CasADi Function: controller, both delay lines, plant.

    Parameters
    ----------
    design : Design

    Returns
    -------
    casadi.Function
        ``(loop_state, ref_k, d_k) -> (loop_state_next, diag_k)``, the state in ``loop_layout``, the
        diagnostics in ``diag_layout``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> loop_step(d).size1_out(1) == diag_layout(d.n).size
    True
    """
    return _cached("loop", design, lambda: _build_loop_step(design))


class LoopRollout:
    """The loop over ``steps`` samples: ``(state0, R, D) -> (states, diags)`` as numpy arrays.

    R is (n+1) x N (reference vectors), D is 1 x N (disturbance samples). Column k of ``states``
    is the loop state after step k, column k of ``diags`` the diagnostics of step k
    (``diag_layout``). The work is done by ``chunk``, a CasADi ``mapaccum`` of ``loop_step`` over
    at most ``CHUNK`` samples, called repeatedly: building one mapaccum over all N samples costs
    superlinear time in N (about 8 s for N = 20000 on the pendulum, 0.3 s for 1000).

    Parameters
    ----------
    design : Design
    steps : int
        Number of samples N (>= 1).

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

    def __init__(self, design, steps: int):
        if int(steps) != steps or steps < 1:
            raise ValueError(f"steps = {steps!r}: need an integer >= 1")
        self.steps = int(steps)
        self.size = min(self.CHUNK, self.steps)
        self.chunk = _cached("mapaccum", design, lambda: loop_step(design).mapaccum("ncs_rollout", self.size),
                             self.size)
        self._tail = None
        rest = self.steps % self.size
        if rest:
            self._tail = _cached("mapaccum", design, lambda: loop_step(design).mapaccum("ncs_rollout", rest), rest)

    def __call__(self, state0, R, D):
        """Run the loop from ``state0``.

        Parameters
        ----------
        state0 : array_like
            Loop state before the first sample (``loop_layout``).
        R : (n+1, N) array
            Reference vectors, one column per sample.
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


def loop_rollout(design, steps: int) -> LoopRollout:
    """The loop over ``steps`` samples via ``mapaccum``.

    Parameters
    ----------
    design : Design
    steps : int
        Number of samples.

    Returns
    -------
    LoopRollout

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> loop_rollout(pendulum_design(), 2500).size
    1000
    """
    return LoopRollout(design, steps)


def initial_controller_state(design, xhat0=None, W0=None) -> np.ndarray:
    """The controller at rest: xi_hat = xhat0, zero filters, W = W0, empty buffers, the predictor's initial state.

    Parameters
    ----------
    design : Design
    xhat0 : array_like, optional
        Initial estimate (default the scenario's).
    W0 : array_like, optional
        Initial weights (default the prior).

    Returns
    -------
    numpy.ndarray
        In ``controller_layout(design)``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(predictor={"kind": "smith", "blocks": 4}, timing={"T": 0.002})
    >>> controller_layout(d).get(initial_controller_state(d, xhat0=[0.1, 0.0]), "zbuf").tolist()
    [0.1, 0.0, 0.1, 0.0, 0.1, 0.0, 0.1, 0.0, 0.1, 0.0]
    """
    lay = controller_layout(design)
    n, p, m = design.n, design.regressor_size, design.timing.m
    xhat0 = design.xhat0 if xhat0 is None else np.asarray(xhat0, dtype=float)
    W0 = design.prior if W0 is None else np.asarray(W0, dtype=float)
    own = predictor_kind(design.predictor.kind).initial(design, xhat0)
    return lay.pack(xi_hat=xhat0, zeta=np.zeros((n - 1) * p), W=W0, ubuf=np.zeros(2 * m), **own)


def estimate_copies(design) -> np.ndarray:
    """Where the controller state at rest copies the initial estimate: the entries ``xhat0`` sets.

    ``initial_controller_state(design, xhat0)`` is ``initial_controller_state(design, 0)`` with entry j
    replaced by ``xhat0[index[j]]`` wherever ``index[j] >= 0`` (``xi_hat``, and a predictor's fields
    that start at the estimate, e.g. the Smith ``zbuf``). Generated C sets a state from a run-time
    estimate with this table instead of knowing the predictor kind.

    Parameters
    ----------
    design : Design

    Returns
    -------
    numpy.ndarray of int
        One index per controller-state entry, -1 where the entry does not depend on xhat0.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(predictor={"kind": "smith", "blocks": 2}, timing={"T": 0.001})
    >>> index = estimate_copies(d)
    >>> index[:2].tolist(), index[controller_layout(d).slice("zbuf")].tolist()
    ([0, 1], [0, 1, 0, 1, 0, 1])
    """
    n = design.n
    base = initial_controller_state(design, np.zeros(n))
    index = np.full(base.size, -1)
    for i in range(n):
        changed = initial_controller_state(design, np.eye(n)[i]) != base
        if np.any(changed & (index >= 0)):
            raise ValueError(f"predictor.kind = {design.predictor.kind!r}: a state entry at rest depends on more "
                             "than one entry of xhat0, so it is not a copy of the estimate")
        index[changed] = i
    probe = np.linspace(0.3, 0.7, n) + np.pi  # any estimate: the table must reproduce it exactly
    rebuilt = np.where(index >= 0, probe[np.maximum(index, 0)], base)
    if not np.array_equal(rebuilt, initial_controller_state(design, probe)):
        raise ValueError(f"predictor.kind = {design.predictor.kind!r}: its state at rest is not a copy of xhat0 "
                         "entry by entry")
    return index


def initial_loop_state(design, x0=None, xhat0=None, W0=None) -> np.ndarray:
    """The loop at t = 0: plant at x0, controller at rest, sensor line filled with y(0), actuator line with 0.

    Parameters
    ----------
    design : Design
    x0 : array_like, optional
        The plant's state at t = 0; its first entry fills the sensor line (default ``design.x0``).
    xhat0, W0 : array_like, optional
        The controller's initial estimate and weights, as in ``initial_controller_state``.

    Returns
    -------
    numpy.ndarray
        In ``loop_layout(design)``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> loop_layout(d).get(initial_loop_state(d, x0=[0.2, 0.0]), "yline")[:3].tolist()
    [0.2, 0.2, 0.2]
    """
    x0 = design.x0 if x0 is None else np.asarray(x0, dtype=float)
    m = design.timing.m
    return loop_layout(design).pack(
        x=x0, ctrl=initial_controller_state(design, xhat0, W0), yline=np.full(m, x0[0]), uline=np.zeros(m)
    )
