"""Frozen, validated settings dataclasses: one per part of the design (do-mpc style).

Every constructor validates its own values and raises ``ValueError`` naming the parameter, the
value and the reason. Cross-part checks (dimensions, T = m h, ...) live in ``Design``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from .file_format import renamed_hint
from .plant_source import check_plant_keys
from .polynomials import poly_from_roots, require_finite, require_hurwitz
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
]

LEARN_MODES = ("f_and_g", "f_only")
PROJECTIONS = ("box", "ball")


# [plant] keys of a user plant -> their unset value (left out of the table, so registered plants' files and
# hashes do not change)
_USER_PLANT_KEYS = {"source": "", "f": "", "g": "", "g_d": "", "g_sign": 1, "g0": None}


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
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r}: must be finite (no NaN or inf)")
    if positive and v <= 0:
        raise ValueError(f"{name} = {value!r}: must be > 0")
    if nonneg and v < 0:
        raise ValueError(f"{name} = {value!r}: must be >= 0")
    return v


def _int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} = {value!r}: must be an integer")
    if value < minimum:
        raise ValueError(f"{name} = {value!r}: must be >= {minimum}")
    return int(value)


class _Settings:
    """Shared dict conversion for the TOML round trip."""

    def to_dict(self) -> dict:
        """The section as a TOML-ready table (tuples as lists, dicts sorted by key).

        Returns
        -------
        dict
        """
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, tuple):
                v = list(v)
            elif isinstance(v, dict):
                v = dict(sorted(v.items()))
            out[f.name] = v
        return out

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
        object.__setattr__(self, "params", {k: _scalar(f"plant.params.{k}", v) for k, v in dict(self.params).items()})

    def to_dict(self) -> dict:
        """The section as a TOML table; the keys of a user plant appear only when set.

        Returns
        -------
        dict
        """
        return {k: v for k, v in super().to_dict().items() if not (k in _USER_PLANT_KEYS and v == _USER_PLANT_KEYS[k])}


@dataclass(frozen=True)
class TimingSettings(_Settings):
    """Sampling period h, one-way delay T = m h, and RK4 sub-steps per sample.

    Parameters
    ----------
    h : float
        Sampling period [s] (> 0).
    T : float
        One-way network delay [s], an integer multiple of h (>= 0).
    rk4_substeps : int
        RK4 steps per period, in the plant and the observer (>= 1).

    Examples
    --------
    >>> TimingSettings(h=0.001, T=0.05).m
    50
    """

    section = "timing"
    h: float
    T: float
    rk4_substeps: int = 1

    def __post_init__(self):
        h = _scalar("timing.h", self.h, positive=True)
        T = _scalar("timing.T", self.T, nonneg=True)
        ratio = T / h
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            raise ValueError(f"timing.T = {T!r}: not an integer multiple of h = {h!r} (T/h = {ratio:.12g})")
        object.__setattr__(self, "h", h)
        object.__setattr__(self, "T", T)
        object.__setattr__(self, "rk4_substeps", _int("timing.rk4_substeps", self.rk4_substeps, 1))

    @property
    def m(self) -> int:
        """Delay in samples, T = m h."""
        return int(round(self.T / self.h))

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

    Examples
    --------
    >>> BasisSettings(lo=(-1.0,), hi=(1.0,), points=(5,), widths=(0.5,)).points
    (5,)
    """

    section = "basis"
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    points: tuple[int, ...]
    widths: tuple[float, ...]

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


@dataclass(frozen=True)
class ObserverSettings(_Settings):
    """det(sI - A_o) = N(s)(s + alpha0); N has the given n-1 roots.

    A design file may give ``poles = [...]`` (the n observer poles) instead: the fastest real pole
    becomes -alpha0 and the others the roots of N (see ``from_poles``).

    Parameters
    ----------
    filter_roots : tuple of float
        The n-1 roots of N(s) (Re < 0).
    alpha0 : float
        The remaining observer pole is -alpha0 (alpha0 > 0).

    Examples
    --------
    >>> ObserverSettings.from_poles([-100.0, -200.0])
    ObserverSettings(filter_roots=(-100.0,), alpha0=200.0)
    """

    section = "observer"
    whole_section_keys = {"poles"}
    filter_roots: tuple[float, ...]
    alpha0: float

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
        """The section from its TOML table: ``filter_roots`` and ``alpha0``, or ``poles`` alone.

        Parameters
        ----------
        data : dict
            The ``[observer]`` table.

        Returns
        -------
        ObserverSettings
        """
        if "poles" in data:
            extra = set(data) - {"poles"}
            if extra:
                raise ValueError(f"[observer] give either poles or filter_roots/alpha0, not both (also got {sorted(extra)!r})")
            return cls.from_poles(data["poles"])
        return super().from_dict(data)

    def __post_init__(self):
        object.__setattr__(self, "filter_roots", _tuple("observer.filter_roots", self.filter_roots))
        require_hurwitz("observer.filter_roots", poly_from_roots(self.filter_roots))
        object.__setattr__(self, "alpha0", _scalar("observer.alpha0", self.alpha0, positive=True))


@dataclass(frozen=True)
class AdaptationSettings(_Settings):
    """Adaptive law W' = Proj(Gamma [psi_f y~ - sigma (W - W0)]), Gamma = gamma I.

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

    Examples
    --------
    >>> AdaptationSettings(projection="ball", rho=0.005).rho
    0.005
    """

    section = "adaptation"
    learn: str = "f_and_g"
    g_c: float = 1.0
    gamma: float = 2e4
    sigma: float = 1e-4
    projection: str = "box"
    rho: float = 50.0
    prior: tuple[float, ...] = ()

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


@dataclass(frozen=True)
class PredictorSettings(_Settings):
    """Which predictor, and in how many input blocks the 2T rollout integrates.

    Parameters
    ----------
    kind : str
        A registered predictor kind (``ncskit.design.predictors``).
    blocks : int
        Rollout blocks over the horizon of 2m samples (must divide 2m); each block holds the mean of its
        inputs over ``timing.rk4_substeps`` RK4 steps.

    Examples
    --------
    >>> PredictorSettings(kind="smith").blocks
    20
    """

    section = "predictor"
    kind: str = "rollout"
    blocks: int = 20

    def __post_init__(self):
        predictor_kind(self.kind)  # ValueError naming the registered kinds
        object.__setattr__(self, "blocks", _int("predictor.blocks", self.blocks, 1))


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

    Examples
    --------
    >>> ControllerSettings(lam=(10.0,), k=10.0, g_lo=0.5).Lambda.tolist()
    [10.0, 1.0]
    """

    section = "controller"
    lam: tuple[float, ...]
    k: float
    g_lo: float

    def __post_init__(self):
        lam = _tuple("controller.lam", self.lam) if len(self.lam) else ()
        object.__setattr__(self, "lam", lam)
        poly = np.concatenate([[1.0], lam[::-1]])
        require_hurwitz("controller.lam (s^(n-1) + lam_{n-1} s^(n-2) + ... + lam_1)", poly)
        object.__setattr__(self, "k", _scalar("controller.k", self.k, positive=True))
        object.__setattr__(self, "g_lo", _scalar("controller.g_lo", self.g_lo, positive=True))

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
