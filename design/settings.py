"""Frozen, validated settings dataclasses: one per part of the design (do-mpc style).

Every constructor validates its own values and raises ``ValueError`` naming the parameter, the
value and the reason. Cross-part checks (dimensions, T = m h, ...) live in ``Design``.
"""
from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields

import numpy as np

from .file_format import renamed_hint
from .plant_source import check_plant_keys
from .polynomials import companion, poly_from_roots, require_finite, require_hurwitz
from .predictors import predictor_kind
from .signals import Disturbance, sine

__all__ = [
    "PlantSettings",
    "TimingSettings",
    "CompanionSettings",
    "BasisSettings",
    "ObserverSettings",
    "AdaptationSettings",
    "PredictorSettings",
    "ControllerSettings",
    "ReferenceSettings",
    "ScenarioSettings",
    "LEARN_MODES",
    "PROJECTIONS",
    "STARTUPS",
    "DISTURBANCE_MODES",
    "ADAPTATION_LAWS",
]

LEARN_MODES = ("f_and_g", "f_only")
PROJECTIONS = ("box", "ball")
STARTUPS = ("hold", "fill")
DISTURBANCE_MODES = ("none", "estimate")
ADAPTATION_LAWS = ("observer_error", "disturbance")


# [plant] keys of a user plant -> their unset value (left out of the table, so registered plants' files and
# hashes do not change)
_USER_PLANT_KEYS = {"source": "", "f": "", "g": "", "g_d": "", "g_sign": 1, "g0": None, "positive": [],
                    "nonnegative": []}


def _tuple(name: str, value, length: int | None = None) -> tuple[float, ...]:
    arr = np.atleast_1d(require_finite(name, value))
    if arr.ndim != 1:
        raise ValueError(f"{name} = {np.asarray(value).tolist()!r}: must be a flat list of numbers")
    if length is not None and arr.size != length:
        raise ValueError(f"{name} = {arr.tolist()!r}: need {length} values, got {arr.size}")
    return tuple(float(v) for v in arr)


def _scalar(name: str, value, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} = {value!r}: must be a number")
    try:
        v = float(value)
    except OverflowError:
        raise ValueError(f"{name} = a number of {len(str(value))} digits: too large (must be a finite float)") \
            from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r}: must be finite (no NaN or inf)")
    if positive and v <= 0:
        raise ValueError(f"{name} = {value!r}: must be > 0")
    if nonneg and v < 0:
        raise ValueError(f"{name} = {value!r}: must be >= 0")
    return v


def _limit(name: str, value) -> float:
    """A bound that may be absent: a number > 0, or inf (no bound)."""
    if isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) \
            and float(value) == math.inf:
        return math.inf
    return _scalar(name, value, positive=True)


def _poles(name: str, value) -> tuple:
    """Poles with Re < 0: real ones as floats, complex ones as complex numbers in conjugate pairs.

    A design file writes a complex pole as the pair ``[re, im]``.
    """
    items = [value] if np.isscalar(value) else list(value)
    out = []
    for v in items:
        if isinstance(v, (list, tuple)):
            if len(v) != 2:
                raise ValueError(f"{name} = {items!r}: a complex pole is the pair [re, im], got {list(v)!r}")
            v = complex(_scalar(name, v[0]), _scalar(name, v[1]))
        elif isinstance(v, (complex, np.complexfloating)):
            v = complex(v)
            if not (math.isfinite(v.real) and math.isfinite(v.imag)):
                raise ValueError(f"{name} = {items!r}: must be finite (no NaN or inf)")
        else:
            v = _scalar(name, v)
        if isinstance(v, complex) and v.imag == 0.0:
            v = v.real
        out.append(v)
    if any((p.real if isinstance(p, complex) else p) >= 0 for p in out):
        raise ValueError(f"{name} = {_toml_value(tuple(out))!r}: not Hurwitz (need Re < 0 for every pole)")
    poly_from_roots(np.array(out, dtype=complex)) if out else None  # conjugate pairs, or ValueError
    return tuple(out)


def _toml_value(value):
    """A settings value as TOML can hold it: tuples as lists, a complex number as the pair [re, im]."""
    if isinstance(value, tuple):
        return [_toml_value(v) for v in value]
    if isinstance(value, complex):
        return [value.real, value.imag]
    if isinstance(value, dict):
        return dict(sorted(value.items()))
    return value


def _int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} = {value!r}: must be an integer")
    if value < minimum:
        raise ValueError(f"{name} = {value!r}: must be >= {minimum}")
    return int(value)


def _default(f):
    """The default value of a dataclass field (``MISSING`` when it has none)."""
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return MISSING


class _Settings:
    """Shared dict conversion for the TOML round trip.

    A field named in ``omit_default`` is left out of ``to_dict`` while it holds its default (an optional
    setting that is not used), so a design file lists only the options it uses; ``None`` is always left out.
    """

    omit_default: frozenset = frozenset()

    def to_dict(self) -> dict:
        """The section as a TOML-ready table (tuples as lists, dicts sorted by key, complex poles as [re, im]).

        Returns
        -------
        dict
        """
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None or (f.name in self.omit_default and v == _default(f)):
                continue
            out[f.name] = _toml_value(v)
        return out

    @classmethod
    def merged(cls, current: dict, change: dict) -> dict:
        """The table of this section after ``Design.with_`` changes some of its keys.

        Parameters
        ----------
        current : dict
            The section's table now (``to_dict``).
        change : dict
            The keys to replace.

        Returns
        -------
        dict
            ``{**current, **change}`` (a section may override this, e.g. when a key spells the whole section).
        """
        return {**current, **change}

    @classmethod
    def from_dict(cls, data: dict):
        """The section from its TOML table; an unknown key raises ``ValueError``.

        Parameters
        ----------
        data : dict
            The table, key -> value.

        Returns
        -------
        The settings object.
        """
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"[{cls.section}] unknown key(s) {sorted(unknown)!r}; known: {sorted(known)!r}"
                             + renamed_hint(sorted(unknown), cls.section))
        missing = [f.name for f in fields(cls) if f.name not in data and f.default is MISSING
                   and f.default_factory is MISSING]
        if missing:
            raise ValueError(f"[{cls.section}] missing key(s) {missing!r}: "
                             + ", ".join(f"{cls.section}.{name}" for name in missing) + " must be given")
        return cls(**data)


@dataclass(frozen=True)
class PlantSettings(_Settings):
    """Which plant (registered, a builder, or expressions), its parameters, and the bounds the design relies on.

    Parameters
    ----------
    name : str
        A registered plant (``register_plant``), or the label of a plant given by ``source`` or ``f``.
    u_max : float
        Actuator saturation |u| <= u_max (> 0).
    b_d : float
        Disturbance bound |d| <= b_d (>= 0).
    omega_lo, omega_hi : tuple of float
        The region Omega where the NN approximation is claimed; their length is the plant order n.
    params : dict
        Physical parameters, overriding the plant's defaults.
    source : str
        ``"file.py:name"`` or ``"package.module:name"``: a plant builder (``ncskit.design.plant_source``).
    f, g, g_d : str
        The plant as expressions over x1..xn and ``params`` (``ncskit.design.expression``).
    g_sign : int
        The known sign of g, with expressions (+1 or -1).
    g0 : float, optional
        Lower bound of |g| on Omega, with expressions.
    positive, nonnegative : tuple of str
        Parameters that must be > 0 and >= 0 (a length, a mass, a friction): a design that gives one of them
        another value is refused by name before f and g are built (``plant_source.plant_from_settings``).

    Examples
    --------
    >>> PlantSettings("pendulum", 15.0, 0.1, (-0.6, -1.5), (0.6, 1.5)).omega_hi
    (0.6, 1.5)
    """

    section = "plant"
    name: str
    u_max: float
    b_d: float
    omega_lo: tuple[float, ...]
    omega_hi: tuple[float, ...]
    params: dict = field(default_factory=dict)
    source: str = ""
    f: str = ""
    g: str = ""
    g_d: str = ""
    g_sign: int = 1
    g0: float | None = None
    positive: tuple[str, ...] = ()
    nonnegative: tuple[str, ...] = ()

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"plant.name = {self.name!r}: must be a registered plant name")
        if self.g0 is not None:
            object.__setattr__(self, "g0", _scalar("plant.g0", self.g0, positive=True))
        for key in ("f", "g", "g_d"):  # a constant may be written as a number
            value = getattr(self, key)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                object.__setattr__(self, key, repr(float(value)))
        check_plant_keys(self)
        object.__setattr__(self, "u_max", _scalar("plant.u_max", self.u_max, positive=True))
        object.__setattr__(self, "b_d", _scalar("plant.b_d", self.b_d, nonneg=True))
        lo = _tuple("plant.omega_lo", self.omega_lo)
        hi = _tuple("plant.omega_hi", self.omega_hi, len(lo))
        if any(h <= l for l, h in zip(lo, hi)):
            raise ValueError(f"plant.omega = [{list(lo)}, {list(hi)}]: empty region (need lo < hi in every coordinate)")
        object.__setattr__(self, "omega_lo", lo)
        object.__setattr__(self, "omega_hi", hi)
        if not isinstance(self.params, dict):
            raise ValueError(f"plant.params = {self.params!r}: must be a table of name = number")
        object.__setattr__(self, "params", {k: _scalar(f"plant.params.{k}", v) for k, v in dict(self.params).items()})
        for key in ("positive", "nonnegative"):
            names = getattr(self, key)
            if isinstance(names, str) or not isinstance(names, (list, tuple)) \
                    or not all(isinstance(v, str) and v for v in names):
                raise ValueError(f"plant.{key} = {names!r}: must be a list of parameter names")
            object.__setattr__(self, key, tuple(names))

    def to_dict(self) -> dict:
        """The section as a TOML table; the keys of a user plant appear only when set.

        Returns
        -------
        dict
        """
        return {k: v for k, v in super().to_dict().items() if not (k in _USER_PLANT_KEYS and v == _USER_PLANT_KEYS[k])}


@dataclass(frozen=True)
class TimingSettings(_Settings):
    """Sampling period h, the network delays, RK4 sub-steps per sample and the start-up of the controller.

    The sensor-to-controller delay is T_sc = m_sc h and the controller-to-actuator delay T_ca = m_ca h; each
    defaults to T (the same delay both ways). The controller predicts over M = m_sc + m_ca samples.

    Parameters
    ----------
    h : float
        Sampling period [s] (> 0).
    T : float, optional
        One-way network delay [s], an integer multiple of h (>= 0): the default of T_sc and T_ca. May be
        omitted when both are given.
    rk4_substeps : int
        RK4 steps per period, in the plant and the observer (>= 1).
    T_sc, T_ca : float, optional
        Sensor-to-controller and controller-to-actuator delay [s], integer multiples of h (>= 0).
    startup : {"hold", "fill"}
        ``"hold"``: the controller sends u = 0 and keeps its state until the first measurement arrives, whose
        value becomes the estimate's first coordinate. ``"fill"``: the controller runs from the first step on
        (the sensor line of the loop starts filled with y(0)); the behaviour of ncskit-design/1.
    settle : float
        With ``"hold"``: seconds (an integer multiple of h, >= 0) after the first measurement during which the
        observer runs while the controller still sends u = 0.

    Examples
    --------
    >>> TimingSettings(h=0.001, T=0.05).m
    50
    >>> t = TimingSettings(h=0.001, T_sc=0.02, T_ca=0.03)
    >>> t.m_sc, t.m_ca, t.M
    (20, 30, 50)
    """

    section = "timing"
    omit_default = frozenset({"settle"})
    h: float
    T: float | None = None
    rk4_substeps: int = 1
    T_sc: float | None = None
    T_ca: float | None = None
    startup: str = "hold"
    settle: float = 0.0

    def __post_init__(self):
        h = _scalar("timing.h", self.h, positive=True)
        object.__setattr__(self, "h", h)
        T, T_sc, T_ca = (self._samples(name, getattr(self, name)) for name in ("T", "T_sc", "T_ca"))
        if T is None and (T_sc is None or T_ca is None):
            raise ValueError("timing.T: required unless both T_sc and T_ca are given")
        sc = T_sc if T_sc is not None else T
        ca_ = T_ca if T_ca is not None else T
        if T is not None and T_sc is not None and T_ca is not None and not T[1] == T_sc[1] == T_ca[1]:
            raise ValueError(f"timing.T = {T[0]!r}: T_sc = {T_sc[0]!r} and T_ca = {T_ca[0]!r} are both given, so T "
                             "sets neither; give T_sc and T_ca alone")
        # one spelling per design: equal delays are T alone, unequal ones T_sc and T_ca alone
        if sc[1] == ca_[1]:
            object.__setattr__(self, "T", sc[0])
            object.__setattr__(self, "T_sc", None)
            object.__setattr__(self, "T_ca", None)
        else:
            object.__setattr__(self, "T", None)
            object.__setattr__(self, "T_sc", sc[0])
            object.__setattr__(self, "T_ca", ca_[0])
        object.__setattr__(self, "rk4_substeps", _int("timing.rk4_substeps", self.rk4_substeps, 1))
        if self.startup not in STARTUPS:
            raise ValueError(f"timing.startup = {self.startup!r}: must be one of {STARTUPS}")
        settle = self._samples("settle", self.settle)
        object.__setattr__(self, "settle", settle[0])
        if settle[1] > 0 and self.startup != "hold":
            raise ValueError(f"timing.settle = {settle[0]!r}: only with startup = 'hold' (startup is {self.startup!r})")

    @classmethod
    def merged(cls, current: dict, change: dict) -> dict:
        """The timing table after ``Design.with_``: a new T alone sets both delays (dropping T_sc and T_ca), new
        T_sc and T_ca together replace T.

        Parameters
        ----------
        current : dict
            The section's table now.
        change : dict
            The keys to replace.

        Returns
        -------
        dict
        """
        given = {key for key in ("T", "T_sc", "T_ca") if key in change}
        if given == {"T"}:
            current = {k: v for k, v in current.items() if k not in ("T_sc", "T_ca")}
        elif given == {"T_sc", "T_ca"}:
            current = {k: v for k, v in current.items() if k != "T"}
        return {**current, **change}

    def _samples(self, name: str, value):
        """(seconds, samples) of a time that must be an integer multiple of h, or None when not given."""
        if value is None:
            return None
        v = _scalar(f"timing.{name}", value, nonneg=True)
        ratio = v / self.h
        # a positive time shorter than half a period (T = 0.05 with h = 1e308) is no multiple of h either
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or (v > 0 and round(ratio) < 1):
            raise ValueError(f"timing.{name} = {v!r}: not an integer multiple of h = {self.h!r} "
                             f"({name}/h = {ratio:.12g})")
        return v, int(round(ratio))

    @property
    def sensor_delay(self) -> float:
        """T_sc [s], the delay from the sensor to the controller."""
        return self.T if self.T_sc is None else self.T_sc

    @property
    def actuator_delay(self) -> float:
        """T_ca [s], the delay from the controller to the actuator."""
        return self.T if self.T_ca is None else self.T_ca

    @property
    def m_sc(self) -> int:
        """Sensor-to-controller delay in samples, T_sc = m_sc h."""
        return int(round(self.sensor_delay / self.h))

    @property
    def m_ca(self) -> int:
        """Controller-to-actuator delay in samples, T_ca = m_ca h."""
        return int(round(self.actuator_delay / self.h))

    @property
    def M(self) -> int:
        """The prediction horizon in samples, M = m_sc + m_ca (2m for equal delays)."""
        return self.m_sc + self.m_ca

    @property
    def horizon(self) -> float:
        """The prediction horizon in seconds, M h = T_sc + T_ca (2T for equal delays)."""
        return self.M * self.h

    @property
    def delays_text(self) -> str:
        """The delays as the command line prints them.

        Returns
        -------
        str

        Examples
        --------
        >>> TimingSettings(h=0.001, T=0.05).delays_text, TimingSettings(h=0.001, T_sc=0.02, T_ca=0.06).delays_text
        ('T = 50 ms each way', 'T_sc = 20 ms, T_ca = 60 ms')
        """
        if self.m_sc == self.m_ca:
            return f"T = {self.sensor_delay * 1e3:g} ms each way"
        return f"T_sc = {self.sensor_delay * 1e3:g} ms, T_ca = {self.actuator_delay * 1e3:g} ms"

    @property
    def m(self) -> int:
        """The one-way delay in samples, T = m h (only for equal delays; see ``m_sc``, ``m_ca``)."""
        if self.m_sc != self.m_ca:
            raise ValueError(f"timing: T_sc = {self.sensor_delay!r} and T_ca = {self.actuator_delay!r} differ, so there "
                             "is no single one-way delay m; use m_sc, m_ca or M")
        return self.m_sc

    @property
    def settle_steps(self) -> int:
        """The settling time in samples, settle / h."""
        return int(round(self.settle / self.h))

    def sample_times(self, t_final: float) -> np.ndarray:
        """The sample times t_k = k h of a run of ``t_final`` seconds, N = round(t_final / h) of them.

        Parameters
        ----------
        t_final : float
            Horizon [s].

        Returns
        -------
        numpy.ndarray
            Shape (N,).

        Examples
        --------
        >>> TimingSettings(h=0.5, T=0.0).sample_times(2.0).tolist()
        [0.0, 0.5, 1.0, 1.5]
        """
        return np.arange(int(round(t_final / self.h))) * self.h


@dataclass(frozen=True)
class CompanionSettings(_Settings):
    """Poles of the companion matrix A_s (eq. 3): the roots of its Hurwitz polynomial s^n + a1 s^(n-1) + ... + an.

    The plant is written as x' = A_s x + b [f0(x) + g(x) u + d] with f0 = f - [A_s x]_n; A_s is the
    design's choice of the known linear part, not a model of the plant.

    Parameters
    ----------
    poles : tuple of float
        The n roots (Re < 0; complex ones in conjugate pairs).

    Examples
    --------
    >>> CompanionSettings(poles=(-0.1, -0.1)).poly.tolist()
    [1.0, 0.2, 0.010000000000000002]
    """

    section = "companion"
    poles: tuple[float, ...]

    def __post_init__(self):
        object.__setattr__(self, "poles", _tuple("companion.poles", self.poles))
        require_hurwitz("companion.poles", poly_from_roots(self.poles))

    @property
    def poly(self) -> np.ndarray:
        """Monic coefficients [1, a1, ..., an] of the polynomial with these roots."""
        return poly_from_roots(self.poles)

    @property
    def matrix(self) -> np.ndarray:
        """The companion matrix A_s of ``poly`` (``polynomials.companion``)."""
        return companion(self.poly)


@dataclass(frozen=True)
class BasisSettings(_Settings):
    """RBF centres on a grid over ``[lo, hi]`` with per-coordinate widths.

    Parameters
    ----------
    lo, hi : tuple of float
        Corners of the grid box (length n).
    points : tuple of int
        Centres per coordinate; l = prod(points) centres in all.
    widths : tuple of float
        Gaussian width per coordinate (> 0).
    normalized : bool
        Use the normalized basis Phi_i(x) / sum_j Phi_j(x) (the values sum to 1 at every x).

    Examples
    --------
    >>> BasisSettings(lo=(-1.0,), hi=(1.0,), points=(5,), widths=(0.5,)).points
    (5,)
    """

    section = "basis"
    omit_default = frozenset({"normalized"})
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    points: tuple[int, ...]
    widths: tuple[float, ...]
    normalized: bool = False

    def __post_init__(self):
        lo = _tuple("basis.lo", self.lo)
        hi = _tuple("basis.hi", self.hi, len(lo))
        if any(h <= l for l, h in zip(lo, hi)):
            raise ValueError(f"basis box [{list(lo)}, {list(hi)}]: empty region (need lo < hi)")
        pts = tuple(_int("basis.points", p, 1) for p in np.atleast_1d(self.points).tolist())
        if len(pts) != len(lo):
            raise ValueError(f"basis.points = {list(pts)!r}: need {len(lo)} values, one per coordinate")
        w = _tuple("basis.widths", self.widths, len(lo))
        if any(v <= 0 for v in w):
            raise ValueError(f"basis.widths = {list(w)!r}: widths must be > 0")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "widths", w)
        if not isinstance(self.normalized, (bool, np.bool_)):
            raise ValueError(f"basis.normalized = {self.normalized!r}: must be true or false")
        object.__setattr__(self, "normalized", bool(self.normalized))


@dataclass(frozen=True)
class ObserverSettings(_Settings):
    """The observer: the paper's (det(sI - A_o) = N(s)(s + alpha0)) or the extended observer with a disturbance state.

    ``disturbance = "none"`` (the paper's observer): N has the given n-1 roots. A design file may give
    ``poles = [...]`` (the n observer poles) instead: the fastest real pole becomes -alpha0 and the others the
    roots of N (see ``from_poles``).

    ``disturbance = "estimate"``: the observer also estimates a lumped disturbance d_hat; ``poles`` are the n+1
    poles of its error matrix (``design.extended_observer``). ``filter_roots`` and ``alpha0`` are then needed
    only by the adaptation law ``"observer_error"`` (its filter N(s)^-1).

    Parameters
    ----------
    filter_roots : tuple of float
        The n-1 roots of N(s) (Re < 0).
    alpha0 : float, optional
        The remaining observer pole is -alpha0 (alpha0 > 0).
    disturbance : {"none", "estimate"}
        Whether the observer estimates a disturbance state.
    poles : tuple
        With ``"estimate"``: the n+1 poles of the extended observer (Re < 0; a complex pole as a complex
        number, or in a design file as the pair [re, im], in conjugate pairs).
    d_max : float
        With ``"estimate"``: the rollout and the control law use clip(d_hat, -d_max, d_max) (> 0; inf: no
        clip).

    Examples
    --------
    >>> ObserverSettings.from_poles([-100.0, -200.0])
    ObserverSettings(filter_roots=(-100.0,), alpha0=200.0, disturbance='none', poles=(), d_max=inf)
    >>> ObserverSettings(disturbance="estimate", poles=(-140.0, -161.0, -182.0)).alpha0 is None
    True
    """

    section = "observer"
    omit_default = frozenset({"filter_roots", "disturbance", "poles", "d_max"})
    filter_roots: tuple[float, ...] = ()
    alpha0: float | None = None
    disturbance: str = "none"
    poles: tuple = ()
    d_max: float = math.inf

    @classmethod
    def from_poles(cls, poles) -> "ObserverSettings":
        """The settings for given observer poles: -alpha0 is the real pole of largest magnitude, the rest are N's roots.

        Parameters
        ----------
        poles : array_like
            The n observer poles (Re < 0, at least one real).

        Returns
        -------
        ObserverSettings
        """
        p = np.atleast_1d(np.asarray(poles, dtype=complex))
        if not np.all(np.isfinite(p)):
            raise ValueError(f"observer.poles = {np.real_if_close(p).tolist()!r}: must be finite (no NaN or inf)")
        if np.any(p.real >= 0):
            raise ValueError(f"observer.poles = {np.real_if_close(p).tolist()!r}: not Hurwitz (need Re < 0 for every pole)")
        real = [i for i in range(p.size) if abs(p[i].imag) < 1e-12]
        if not real:
            raise ValueError(f"observer.poles = {p.tolist()!r}: need at least one real pole for -alpha0")
        i = max(real, key=lambda j: abs(p[j].real))
        rest = np.delete(p, i)
        if np.any(np.abs(rest.imag) > 0):
            raise ValueError(f"observer.poles = {p.tolist()!r}: complex filter roots are not supported in a design file")
        return cls(filter_roots=tuple(float(r.real) for r in rest), alpha0=float(-p[i].real))

    @classmethod
    def from_dict(cls, data: dict):
        """The section from its TOML table: ``filter_roots`` and ``alpha0``, or ``poles`` alone, or the extended observer.

        Parameters
        ----------
        data : dict
            The ``[observer]`` table.

        Returns
        -------
        ObserverSettings
        """
        if "poles" in data and data.get("disturbance", "none") == "none":
            extra = set(data) - {"poles", "disturbance"}
            if extra:
                raise ValueError(f"[observer] give either poles or filter_roots/alpha0, not both (also got {sorted(extra)!r})")
            return cls.from_poles(data["poles"])
        return super().from_dict(data)

    @classmethod
    def merged(cls, current: dict, change: dict) -> dict:
        """The observer table after ``Design.with_``: with ``disturbance = "none"``, ``poles`` (the n observer poles)
        replaces the whole section, and switching the disturbance estimate off drops its poles and d_max.

        Parameters
        ----------
        current : dict
            The section's table now.
        change : dict
            The keys to replace.

        Returns
        -------
        dict
        """
        disturbance = change.get("disturbance", current.get("disturbance", "none"))
        if disturbance == "none":
            if "poles" in change:
                return dict(change)
            if current.get("disturbance", "none") != "none":
                current = {k: v for k, v in current.items() if k not in ("poles", "d_max")}
        return {**current, **change}

    @property
    def estimates_disturbance(self) -> bool:
        """The observer has the disturbance state d_hat (``disturbance = "estimate"``)."""
        return self.disturbance == "estimate"

    @property
    def has_filter(self) -> bool:
        """``filter_roots`` and ``alpha0`` are given, so the paper's observer gains and the filter N(s)^-1 exist."""
        return self.alpha0 is not None

    def __post_init__(self):
        if self.disturbance not in DISTURBANCE_MODES:
            raise ValueError(f"observer.disturbance = {self.disturbance!r}: must be one of {DISTURBANCE_MODES}")
        roots = _tuple("observer.filter_roots", self.filter_roots) if len(self.filter_roots) else ()
        object.__setattr__(self, "filter_roots", roots)
        require_hurwitz("observer.filter_roots", poly_from_roots(roots))
        if self.alpha0 is not None:
            object.__setattr__(self, "alpha0", _scalar("observer.alpha0", self.alpha0, positive=True))
        elif self.disturbance == "none":
            raise ValueError("observer.alpha0: required (or give observer.poles)")
        elif roots:
            raise ValueError(f"observer.filter_roots = {list(roots)!r}: given without alpha0 (the filter's observer "
                             "needs both)")
        object.__setattr__(self, "poles", _poles("observer.poles", self.poles) if len(self.poles) else ())
        object.__setattr__(self, "d_max", _limit("observer.d_max", self.d_max))
        if self.disturbance == "estimate":
            if not self.poles:
                raise ValueError("observer.poles: required with disturbance = 'estimate' (the n+1 poles of the "
                                 "extended observer)")
        else:
            if self.poles:
                raise ValueError(f"observer.poles = {_toml_value(self.poles)!r}: with disturbance = 'none' the poles "
                                 "are read as filter_roots/alpha0 (give them alone)")
            if self.d_max != math.inf:
                raise ValueError(f"observer.d_max = {self.d_max!r}: only with disturbance = 'estimate'")


@dataclass(frozen=True)
class AdaptationSettings(_Settings):
    """The adaptive law of the weights W, with its projection around the prior W0.

    ``law = "observer_error"`` (the paper's): W' = Proj(Gamma [psi_f y~ - sigma (W - W0)]), Gamma = gamma I,
    psi_f the regressor filtered by N(s)^-1. ``law = "disturbance"`` (needs ``observer.disturbance =
    "estimate"``): each step W <- Proj(W + s - h gamma sigma (W - W0)) with the learning step
    s = h gamma psi d_hat_c / (1 + ||psi||^2), scaled down so that |psi^T s| <= h rate_limit.

    ``projection = "box"`` keeps ``|W_i - W0_i| <= rho``; ``"ball"`` keeps ``||W - W0|| <= rho`` (rho, the
    projection radius). An empty ``prior`` means W0 = 0.

    Parameters
    ----------
    learn : {"f_and_g", "f_only"}
        Learn W = [W_f; W_g] (f and g) or W_f only (g_hat = g_c).
    g_c : float
        The constant part of g_hat.
    gamma : float
        Learning rate (>= 0).
    sigma : float
        Leakage towards W0 (>= 0).
    projection : {"box", "ball"}
        Shape of the projection set around W0.
    rho : float
        Its radius (> 0).
    prior : tuple of float
        W0, one value per weight (empty: zeros).
    law : {"observer_error", "disturbance"}
        What drives the learning: the filtered observer error, or the disturbance estimate d_hat.
    rate_limit : float
        With ``law = "disturbance"``: the most the model may change at the current point per second (> 0; inf:
        no limit).

    Examples
    --------
    >>> AdaptationSettings(projection="ball", rho=0.005).rho
    0.005
    """

    section = "adaptation"
    omit_default = frozenset({"law", "rate_limit"})
    learn: str = "f_and_g"
    g_c: float = 1.0
    gamma: float = 2e4
    sigma: float = 1e-4
    projection: str = "box"
    rho: float = 50.0
    prior: tuple[float, ...] = ()
    law: str = "observer_error"
    rate_limit: float = math.inf

    def __post_init__(self):
        if self.learn not in LEARN_MODES:
            raise ValueError(f"adaptation.learn = {self.learn!r}: must be one of {LEARN_MODES}")
        if self.projection not in PROJECTIONS:
            raise ValueError(f"adaptation.projection = {self.projection!r}: must be one of {PROJECTIONS}")
        object.__setattr__(self, "g_c", _scalar("adaptation.g_c", self.g_c))
        object.__setattr__(self, "gamma", _scalar("adaptation.gamma", self.gamma, nonneg=True))
        object.__setattr__(self, "sigma", _scalar("adaptation.sigma", self.sigma, nonneg=True))
        object.__setattr__(self, "rho", _scalar("adaptation.rho", self.rho, positive=True))
        object.__setattr__(self, "prior", _tuple("adaptation.prior", self.prior) if len(self.prior) else ())
        if self.law not in ADAPTATION_LAWS:
            raise ValueError(f"adaptation.law = {self.law!r}: must be one of {ADAPTATION_LAWS}")
        object.__setattr__(self, "rate_limit", _limit("adaptation.rate_limit", self.rate_limit))
        if self.rate_limit != math.inf and self.law != "disturbance":
            raise ValueError(f"adaptation.rate_limit = {self.rate_limit!r}: only with law = 'disturbance'")


@dataclass(frozen=True)
class PredictorSettings(_Settings):
    """Which predictor, and the length of the input blocks of the rollout over the horizon of M samples.

    Parameters
    ----------
    kind : str
        A registered predictor kind (``ncskit.design.predictors``).
    block : int
        Samples per rollout block (must divide the horizon M = m_sc + m_ca); each block holds the mean of its
        inputs over ``timing.rk4_substeps`` RK4 steps over block h.

    Examples
    --------
    >>> PredictorSettings(kind="smith").block
    1
    """

    section = "predictor"
    kind: str = "rollout"
    block: int = 1

    def __post_init__(self):
        predictor_kind(self.kind)  # ValueError naming the registered kinds
        object.__setattr__(self, "block", _int("predictor.block", self.block, 1))


@dataclass(frozen=True)
class ControllerSettings(_Settings):
    """The sliding-surface law: s = Lambda^T e_c with Lambda = [lam_1 .. lam_{n-1}, 1]; gain k; g_hat clipped to [g_lo, g_d].

    Parameters
    ----------
    lam : tuple of float
        lam_1 .. lam_{n-1}; s^(n-1) + lam_{n-1} s^(n-2) + ... + lam_1 must be Hurwitz.
    k : float
        Sliding gain (> 0).
    g_lo : float
        Lower end of the clip of g_hat (> 0).
    shaping_poles : tuple
        Optional n poles (Re < 0; complex ones in conjugate pairs, in a design file as [re, im]): with
        ``timing.startup = "hold"`` the controller tracks x_d + o from the step its control starts, o the
        error at that step decaying with these poles (``design.shaping``). Empty: no shaping.

    Examples
    --------
    >>> ControllerSettings(lam=(10.0,), k=10.0, g_lo=0.5).Lambda.tolist()
    [10.0, 1.0]
    """

    section = "controller"
    omit_default = frozenset({"shaping_poles"})
    lam: tuple[float, ...]
    k: float
    g_lo: float
    shaping_poles: tuple = ()

    def __post_init__(self):
        lam = _tuple("controller.lam", self.lam) if len(self.lam) else ()
        object.__setattr__(self, "lam", lam)
        poly = np.concatenate([[1.0], lam[::-1]])
        require_hurwitz("controller.lam (s^(n-1) + lam_{n-1} s^(n-2) + ... + lam_1)", poly)
        object.__setattr__(self, "k", _scalar("controller.k", self.k, positive=True))
        object.__setattr__(self, "g_lo", _scalar("controller.g_lo", self.g_lo, positive=True))
        shaping = _poles("controller.shaping_poles", self.shaping_poles) if len(self.shaping_poles) else ()
        object.__setattr__(self, "shaping_poles", shaping)

    @property
    def Lambda(self) -> np.ndarray:
        """The surface vector [lam_1, ..., lam_{n-1}, 1]."""
        return np.array(list(self.lam) + [1.0])


@dataclass(frozen=True)
class ReferenceSettings(_Settings):
    """The reference y_d(t) = offset + amplitude sin(omega t); x_d = (y_d, y_d', ..., y_d^(n-1)) (eq. 5).

    Parameters
    ----------
    amplitude : float
        Amplitude (>= 0).
    omega : float
        Angular frequency [rad/s] (>= 0).
    offset : float
        Constant offset.

    Examples
    --------
    >>> ReferenceSettings(amplitude=0.1, omega=1.0).derivative_bounds(2).tolist()
    [0.1, 0.1, 0.1]
    """

    section = "reference"
    amplitude: float
    omega: float
    offset: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _scalar("reference.amplitude", self.amplitude, nonneg=True))
        object.__setattr__(self, "omega", _scalar("reference.omega", self.omega, nonneg=True))
        object.__setattr__(self, "offset", _scalar("reference.offset", self.offset))

    def vector(self, t, n: int, libm: bool = False) -> np.ndarray:
        """(y_d, y_d', ..., y_d^(n)) at times t.

        Parameters
        ----------
        t : float or array_like
            Times.
        n : int
            Highest derivative (the plant order).
        libm : bool
            Evaluate the sines with the C library's sin, as exported C code does (``signals.sine``).

        Returns
        -------
        numpy.ndarray
            Shape (n+1,) for a scalar t, else (n+1, len(t)).

        Examples
        --------
        >>> ReferenceSettings(amplitude=1.0, omega=2.0).vector(0.0, 2).round(12).tolist()
        [0.0, 2.0, 0.0]
        """
        t = np.asarray(t, dtype=float)
        amplitudes = self.derivative_amplitudes(n)
        rows = [amplitudes[k] * sine(self.omega * t + k * np.pi / 2, libm) for k in range(n + 1)]
        rows[0] = rows[0] + self.offset
        return np.array(rows)

    def derivative_amplitudes(self, n: int) -> np.ndarray:
        """The amplitudes A omega^k of the sinusoids y_d^(k) - offset [k = 0], k = 0..n.

        Parameters
        ----------
        n : int
            Highest derivative.

        Returns
        -------
        numpy.ndarray
            Length n + 1.

        Examples
        --------
        >>> ReferenceSettings(amplitude=0.5, omega=2.0).derivative_amplitudes(2).tolist()
        [0.5, 1.0, 2.0]
        """
        return np.array([self.amplitude * self.omega**k for k in range(n + 1)])

    def derivative_bounds(self, n: int) -> np.ndarray:
        """sup_t |y_d^(k)| for k = 0..n (the reference tube).

        Parameters
        ----------
        n : int
            Highest derivative.

        Returns
        -------
        numpy.ndarray
            Length n + 1.

        Examples
        --------
        >>> ReferenceSettings(amplitude=0.5, omega=2.0, offset=-1.0).derivative_bounds(1).tolist()
        [1.5, 1.0]
        """
        b = self.derivative_amplitudes(n)
        b[0] += abs(self.offset)
        return b


@dataclass(frozen=True)
class ScenarioSettings(_Settings):
    """The default simulation scenario and the initial set certified around it.

    Parameters
    ----------
    t_final : float
        Horizon [s] (> 0).
    x0, xhat0 : tuple of float
        Plant and observer initial states (empty: zeros).
    disturbance : {"sine", "none"}
        d = d_amplitude sin(d_omega t), or d = 0.
    d_amplitude, d_omega : float
        Amplitude and angular frequency of the sine (>= 0).
    initial_radius : float
        Radius of the certified initial ball around x0 (>= 0).
    seed : int
        Seed of the scenario's random draws.

    Examples
    --------
    >>> ScenarioSettings(t_final=5.0, x0=(0.05, 0.0)).x0
    (0.05, 0.0)
    """

    section = "scenario"
    t_final: float = 20.0
    x0: tuple[float, ...] = ()
    xhat0: tuple[float, ...] = ()
    disturbance: str = "sine"
    d_amplitude: float = 0.0
    d_omega: float = 0.0
    initial_radius: float = 0.0
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "t_final", _scalar("scenario.t_final", self.t_final, positive=True))
        object.__setattr__(self, "x0", _tuple("scenario.x0", self.x0) if len(self.x0) else ())
        object.__setattr__(self, "xhat0", _tuple("scenario.xhat0", self.xhat0) if len(self.xhat0) else ())
        if self.disturbance not in ("sine", "none"):
            raise ValueError(f"scenario.disturbance = {self.disturbance!r}: must be 'sine' or 'none'")
        object.__setattr__(self, "d_amplitude", _scalar("scenario.d_amplitude", self.d_amplitude, nonneg=True))
        object.__setattr__(self, "d_omega", _scalar("scenario.d_omega", self.d_omega, nonneg=True))
        object.__setattr__(self, "initial_radius", _scalar("scenario.initial_radius", self.initial_radius, nonneg=True))
        object.__setattr__(self, "seed", _int("scenario.seed", self.seed, 0))

    def disturbance_profile(self) -> Disturbance:
        """The scenario's disturbance as a profile: ``d_amplitude sin(d_omega t)``, or none.

        Returns
        -------
        Disturbance

        Examples
        --------
        >>> ScenarioSettings(disturbance="sine", d_amplitude=0.1, d_omega=2.0).disturbance_profile().kind
        'sine'
        """
        kind = "sine" if self.disturbance == "sine" else "none"
        return Disturbance(kind=kind, amplitude=self.d_amplitude, omega=self.d_omega)
