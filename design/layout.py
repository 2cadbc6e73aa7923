"""The state layouts of the controller and of the whole loop, each field defined once, by name.

Controller state (``controller_state_layout``), in this order; a field marked (option) is there only when the
design uses that option:

============  =====================  ==================================================
name          length                 meaning at the start of step k
============  =====================  ==================================================
``xi_hat``    n                      observer estimate of xi(t_k) = x(t_k - T_sc)
``d_hat``     1 (option)             disturbance estimate (``observer.disturbance =
                                     "estimate"``)
``zeta``      (n-1) p (option)       filter states of N(s)^-1 [psi]; column j (length
                                     n-1, column-major) belongs to regressor entry j
                                     (``adaptation.law = "observer_error"``)
``W``         p                      NN weights W_hat = [W_f; W_g] (``weight_layout``)
``ubuf``      M                      past controls [u_{k-1}, u_{k-2}, ..., u_{k-M}],
                                     M = m_sc + m_ca
``started``   1 (option)             1 once a valid measurement has arrived
                                     (``timing.startup = "hold"``)
``age``       1 (option)             steps since the first valid measurement,
                                     saturating at settle/h + 1 (``timing.settle > 0``)
``offset``    n (option)             the shaped reference's offset o
                                     (``controller.shaping_poles``)
``uold``      A_sc - m_sc (option)   older controls [u_{k-M-1}, ..., u_{k-A_sc-m_ca}]
                                     (time-varying sensor delay, bound A_sc samples)
``lag``       1 (option)             age of xi_hat in samples: it estimates
                                     x(t_k - lag h) (with ``uold``)
(predictor)   (its own)              the fields the predictor kind declares
                                     (``design.predictors``), e.g. the classic Smith
                                     predictor's ``zbuf`` = [z_k, z_{k-1}, ..., z_{k-M}],
                                     (M+1) n values
============  =====================  ==================================================

Weights (``weight_layout``): ``W_f`` (l, the weights of f0_hat = W_f^T Phi) and, when g is learned
too, ``W_g`` (l, g_hat = g_c + W_g^T Phi); l is the number of RBF centres.

Loop state (``loop_state_layout``): ``x`` (plant, n), ``ctrl`` (the controller state above),
``yline`` (m_sc, sensor-to-controller line [y_{k-1}, ..., y_{k-m_sc}]), ``uline`` (m_ca,
controller-to-actuator line [u_{k-1}, ..., u_{k-m_ca}]) and, with ``timing.startup = "hold"`` and m_sc > 0,
``yfilled`` (1: how many samples the sensor line holds, saturating at m_sc; the line starts empty). The
time-stamped loop (``networked=True``) sizes the lines by the delay bounds and keeps ``uheld`` (1: the input
the actuator applies until a newer control arrives).

Extra output of one controller step (``aux_layout``) and diagnostics of one loop step
(``diag_layout``): what the step reports besides its next state.

A ``Layout`` packs numbers (``pack``), CasADi expressions (``pack_sx``) and renders the offsets of
its fields for C (``c_offsets``), so that the CasADi step, the simulations, the
certificate and the exported C all take their indices from here.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = [
    "Layout",
    "controller_state_layout",
    "loop_state_layout",
    "weight_layout",
    "aux_layout",
    "diag_layout",
]


@dataclass(frozen=True)
class Layout:
    """Named, contiguous slices of one flat vector.

    Parameters
    ----------
    names : tuple of str
        Field names, in storage order (unique).
    sizes : tuple of int
        Length of every field (>= 0; a field may be empty, e.g. ``ubuf`` when m = 0).

    Examples
    --------
    >>> lay = Layout(("a", "b"), (2, 1))
    >>> lay.size, lay.slice("b")
    (3, slice(2, 3, None))
    >>> lay.pack(a=[1.0, 2.0], b=3.0).tolist()
    [1.0, 2.0, 3.0]
    """

    names: tuple[str, ...]
    sizes: tuple[int, ...]

    def __post_init__(self):
        names, sizes = tuple(self.names), tuple(int(s) for s in self.sizes)
        if len(names) != len(sizes):
            raise ValueError(f"layout: {len(names)} names but {len(sizes)} sizes")
        if len(set(names)) != len(names):
            raise ValueError(f"layout: field names {names!r} are not unique")
        if any(s < 0 for s in sizes):
            raise ValueError(f"layout: sizes {sizes!r} must be >= 0")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "sizes", sizes)

    @property
    def size(self) -> int:
        """Total length of the vector."""
        return int(sum(self.sizes))

    def slice(self, name: str) -> slice:
        """The slice of field ``name``.

        Parameters
        ----------
        name : str
            A field of this layout.

        Returns
        -------
        slice
            ``slice(start, stop)`` into the flat vector.

        Examples
        --------
        >>> Layout(("a", "b"), (2, 1)).slice("a")
        slice(0, 2, None)
        """
        if name not in self.names:
            raise KeyError(f"layout has no field {name!r}; fields: {self.names!r}")
        i = self.names.index(name)
        start = int(sum(self.sizes[:i]))
        return slice(start, start + self.sizes[i])

    def get(self, vec, name: str):
        """Field ``name`` of a vector (numpy: last axis; CasADi: rows).

        Parameters
        ----------
        vec : numpy array or CasADi SX/MX/DM column
            A vector (numpy: any array whose last axis has length ``size``).
        name : str
            A field of this layout.

        Returns
        -------
        numpy array or CasADi expression
            The field's entries.

        Examples
        --------
        >>> Layout(("a", "b"), (2, 1)).get(np.arange(3.0), "b").tolist()
        [2.0]
        """
        sl = self.slice(name)
        if isinstance(vec, np.ndarray):
            return vec[..., sl]
        return vec[sl.start:sl.stop]

    def unpack(self, vec) -> dict:
        """Every field of ``vec``.

        Parameters
        ----------
        vec : numpy array or CasADi column
            A vector of this layout.

        Returns
        -------
        dict
            Field name -> ``get(vec, name)``.

        Examples
        --------
        >>> sorted(Layout(("a", "b"), (2, 1)).unpack(np.arange(3.0)))
        ['a', 'b']
        """
        return {name: self.get(vec, name) for name in self.names}

    def _check_fields(self, values: dict, what: str) -> None:
        missing = [name for name in self.names if name not in values]
        unknown = sorted(set(values) - set(self.names))
        if missing or unknown:
            raise ValueError(f"{what}: missing field(s) {missing!r}, unknown field(s) {unknown!r}; "
                             f"fields: {self.names!r}")

    def pack(self, **values) -> np.ndarray:
        """The flat numpy vector of the given fields (every field, each of its size).

        Parameters
        ----------
        **values : array_like
            One value per field name; each is flattened (C order) and must have the field's size.

        Returns
        -------
        numpy.ndarray
            The vector, length ``size``.

        Examples
        --------
        >>> Layout(("a", "b"), (2, 0)).pack(a=[1, 2], b=[]).tolist()
        [1.0, 2.0]
        """
        self._check_fields(values, "pack")
        parts = []
        for name, size in zip(self.names, self.sizes):
            v = np.ravel(np.asarray(values[name], dtype=float))
            if v.size != size:
                raise ValueError(f"pack: field {name!r} needs {size} values, got {v.size}")
            parts.append(v)
        return np.concatenate(parts) if parts else np.zeros(0)

    def pack_sx(self, **values):
        """The CasADi column of the given fields (every field, each of its size).

        Parameters
        ----------
        **values : CasADi SX/MX/DM
            One expression per field name. A matrix is taken column by column (``casadi.vec``); an
            empty field takes any expression with no entries (e.g. ``casadi.SX(0, 1)``).

        Returns
        -------
        CasADi column
            ``vertcat`` of the fields in storage order, length ``size``.

        Examples
        --------
        >>> x = ca.SX.sym("x", 2)
        >>> Layout(("a", "b"), (2, 1)).pack_sx(a=x, b=x[0] * x[1]).shape
        (3, 1)
        """
        self._check_fields(values, "pack_sx")
        parts = []
        for name, size in zip(self.names, self.sizes):
            v = ca.vec(values[name])
            if v.numel() != size:
                raise ValueError(f"pack_sx: field {name!r} needs {size} entries, got {v.numel()}")
            parts.append(v)
        return ca.vertcat(*parts)

    def c_offsets(self, prefix: str) -> list[tuple[str, int, int]]:
        """The C names, offsets and lengths of every field, for a header of ``#define`` lines.

        Parameters
        ----------
        prefix : str
            Prefix of the C names, e.g. ``"NCS_STATE"``.

        Returns
        -------
        list of (str, int, int)
            ``(PREFIX_FIELD, offset, length)`` per field in storage order; ``FIELD`` is the field
            name in upper case.

        Examples
        --------
        >>> Layout(("xi_hat", "W"), (2, 70)).c_offsets("NCS_STATE")
        [('NCS_STATE_XI_HAT', 0, 2), ('NCS_STATE_W', 2, 70)]
        """
        return [(f"{prefix}_{name.upper()}", self.slice(name).start, size)
                for name, size in zip(self.names, self.sizes)]



def controller_state_layout(n: int, p: int, M: int, predictor_fields=(), *, filter_states: bool = True,
                            disturbance: bool = False, started: bool = False, age: bool = False,
                            offset: bool = False, older_inputs: int = 0) -> Layout:
    """The controller state of the module docstring.

    Parameters
    ----------
    n : int
        Plant order.
    p : int
        Regressor size (number of weights).
    M : int
        The prediction horizon in samples, m_sc + m_ca (the length of ``ubuf``).
    predictor_fields : sequence of (str, int), optional
        The predictor kind's own fields, stored last.
    filter_states : bool
        Keep the filter states ``zeta`` (the adaptation law ``"observer_error"``).
    disturbance, started, age, offset : bool
        Keep the fields ``d_hat``, ``started``, ``age`` and ``offset``.
    older_inputs : int
        With time-varying sensor delays (bound A_sc > m_sc samples): A_sc - m_sc, the length of ``uold`` (the
        controls before the horizon, [u_{k-M-1}, ..., u_{k-A_sc-m_ca}]), kept with ``lag``, the age of the
        observer's estimate in samples. 0: neither field.

    Returns
    -------
    Layout

    Examples
    --------
    >>> controller_state_layout(2, 70, 100).sizes
    (2, 70, 70, 100)
    >>> controller_state_layout(2, 70, 100, filter_states=False, disturbance=True, started=True).names
    ('xi_hat', 'd_hat', 'W', 'ubuf', 'started')
    """
    fields = [("xi_hat", n), ("d_hat", 1 if disturbance else None), ("zeta", (n - 1) * p if filter_states else None),
              ("W", p), ("ubuf", M), ("started", 1 if started else None), ("age", 1 if age else None),
              ("offset", n if offset else None), ("uold", older_inputs or None), ("lag", 1 if older_inputs else None),
              *predictor_fields]
    fields = [(name, size) for name, size in fields if size is not None]
    return Layout(tuple(name for name, _ in fields), tuple(size for _, size in fields))


def loop_state_layout(n: int, controller: Layout, m_sc: int, m_ca: int, filled_count: bool = False,
                      held_input: bool = False) -> Layout:
    """The loop state: plant ``x``, controller ``ctrl``, sensor line ``yline``, actuator line ``uline``.

    Parameters
    ----------
    n : int
        Plant order.
    controller : Layout
        The controller state's layout.
    m_sc, m_ca : int
        The sensor-to-controller and controller-to-actuator delays in samples (the lengths of the lines; with a
        time-varying network, their bounds).
    filled_count : bool
        Keep ``yfilled``, the number of samples in the sensor line (it starts empty).
    held_input : bool
        Keep ``uheld``, the input the actuator applies until a newer control arrives (time-stamped network).

    Returns
    -------
    Layout

    Examples
    --------
    >>> loop_state_layout(2, controller_state_layout(2, 4, 2), 1, 1).names
    ('x', 'ctrl', 'yline', 'uline')
    """
    names, sizes = ["x", "ctrl", "yline", "uline"], [n, controller.size, m_sc, m_ca]
    if filled_count:
        names.append("yfilled")
        sizes.append(1)
    if held_input:
        names.append("uheld")
        sizes.append(1)
    return Layout(tuple(names), tuple(sizes))


def weight_layout(design) -> Layout:
    """The split W = [W_f; W_g] of the NN weights (``W_f`` only when only f is learned).

    Parameters
    ----------
    design : Design

    Returns
    -------
    Layout
        Fields ``W_f`` (l) and, for ``adaptation.learn = "f_and_g"``, ``W_g`` (l).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> weight_layout(pendulum_design()).sizes
    (35, 35)
    """
    l = int(np.prod(design.basis_settings.points))
    if design.adaptation.learn == "f_only":
        return Layout(("W_f",), (l,))
    return Layout(("W_f", "W_g"), (l, l))


def aux_layout(n: int) -> Layout:
    """Extra output of ``controller_step``: prediction, innovation and the control law's pieces.

    Parameters
    ----------
    n : int
        Length of the prediction x_p (the plant order).

    Returns
    -------
    Layout
        ``x_p`` (n), then one entry each: ``y_tilde``, ``u_raw``, ``g_hat`` (clipped), ``f_hat``, ``s``.

    Examples
    --------
    >>> aux_layout(2).size
    7
    """
    return Layout(("x_p", "y_tilde", "u_raw", "g_hat", "f_hat", "s"), (n, 1, 1, 1, 1, 1))


def diag_layout(n: int) -> Layout:
    """Second output of ``loop_step``, one column per step (state before the step).

    Parameters
    ----------
    n : int
        The plant order, length of the diagnostics ``x``, ``xi_hat`` and ``x_p``.

    Returns
    -------
    Layout
        ``u``, ``u_applied``, ``y_m`` (1 each), ``x``, ``xi_hat``, ``x_p`` (n each), ``y_tilde``,
        ``u_raw``, ``g_hat``, ``s``, ``W_norm`` (1 each).

    Examples
    --------
    >>> diag_layout(2).slice("x")
    slice(3, 5, None)
    """
    return Layout(
        ("u", "u_applied", "y_m", "x", "xi_hat", "x_p", "y_tilde", "u_raw", "g_hat", "s", "W_norm"),
        (1, 1, 1, n, n, n, 1, 1, 1, 1, 1),
    )
