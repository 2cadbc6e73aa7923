"""Simulation scenarios: initial state, reference and a seeded disturbance profile.

A ``Scenario`` fixes everything a run needs besides the design: the horizon, the plant and
observer initial states, the reference y_d(t) and the disturbance samples d_k (held over each
period h by the zero-order hold). Every random choice is drawn from a ``numpy`` generator
seeded by ``Scenario.seed``, so a scenario reproduces its samples exactly.

Disturbance profiles (``Disturbance.kind``):

- ``sine``: ``d(t) = a sin(omega t + phase)``;
- ``step``: ``d(t) = a`` for ``t >= t_step``, else 0;
- ``random``: bounded band-limited random, a random-phase multisine
  ``d(t) = sum_i a_i sin(omega_i t + phi_i)`` with ``omega_i`` uniform in ``(0, omega_c]``,
  ``a_i >= 0`` and ``sum_i a_i = a``, so ``|d(t)| <= a`` holds for every t (not only in
  probability) and the spectrum is exactly limited to ``omega_c``;
- ``none``: d = 0.

The amplitude must not exceed the design's bound b_d unless ``allow_exceeding_bd`` is set:
a certificate is only claimed for ``|d| <= b_d``.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ncskit.design.settings import ReferenceSettings

__all__ = ["Disturbance", "Scenario", "scenario_from_design", "named_scenario", "SCENARIO_NAMES",
           "sample_initial_states"]

DISTURBANCE_KINDS = ("sine", "step", "random", "none")
SCENARIO_NAMES = ("default", "sine", "step", "random", "none")


@dataclass(frozen=True)
class Disturbance:
    """A disturbance profile; ``samples(t, seed)`` gives d at the sample times.

    Parameters
    ----------
    kind : {"sine", "step", "random", "none"}
    amplitude : float
        ``a >= 0``; ``max |d| <= a`` for every kind.
    omega : float
        Angular frequency of ``sine``; cut-off ``omega_c`` of ``random``.
    phase : float
        Phase of ``sine``.
    t_step : float
        Switch-on time of ``step``.
    components : int
        Number of sinusoids in ``random``.
    """

    kind: str = "sine"
    amplitude: float = 0.0
    omega: float = 1.0
    phase: float = 0.0
    t_step: float = 0.0
    components: int = 16

    def __post_init__(self):
        if self.kind not in DISTURBANCE_KINDS:
            raise ValueError(f"disturbance kind = {self.kind!r}: must be one of {DISTURBANCE_KINDS}")
        for name in ("amplitude", "omega", "phase", "t_step"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"disturbance {name} = {v!r}: must be finite")
        if self.amplitude < 0:
            raise ValueError(f"disturbance amplitude = {self.amplitude!r}: must be >= 0")
        if self.kind == "random" and (self.omega <= 0 or self.components < 1):
            raise ValueError(f"random disturbance: need omega (cut-off) > 0 and components >= 1, got "
                             f"omega = {self.omega!r}, components = {self.components!r}")

    def samples(self, t, seed: int = 0) -> np.ndarray:
        """d at the times ``t`` (1-D), reproducible from ``seed``."""
        t = np.asarray(t, dtype=float)
        a = self.amplitude
        if self.kind == "none" or a == 0:
            return np.zeros_like(t)
        if self.kind == "sine":
            return a * np.sin(self.omega * t + self.phase)
        if self.kind == "step":
            return np.where(t >= self.t_step, a, 0.0)
        rng = np.random.default_rng(seed)
        k = self.components
        omegas = rng.uniform(0.0, self.omega, k)
        omegas[omegas == 0] = self.omega  # uniform on (0, omega_c]
        weights = rng.uniform(0.0, 1.0, k)
        amps = a * weights / weights.sum()
        phases = rng.uniform(0.0, 2 * np.pi, k)
        return (amps[:, None] * np.sin(omegas[:, None] * t[None, :] + phases[:, None])).sum(axis=0)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "amplitude": self.amplitude, "omega": self.omega, "phase": self.phase,
                "t_step": self.t_step, "components": self.components}


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the design.

    Parameters
    ----------
    name : str
    t_final : float
        Horizon in seconds (N = round(t_final / h) samples).
    x0, xhat0 : tuple of float
        Plant and observer initial states.
    reference : ReferenceSettings
        y_d(t) = offset + amplitude sin(omega t).
    disturbance : Disturbance
    seed : int
        Seed of every random draw of this scenario.
    allow_exceeding_bd : bool
        Permit ``disturbance.amplitude > b_d`` (outside the certified assumptions).
    """

    name: str
    t_final: float
    x0: tuple
    xhat0: tuple
    reference: ReferenceSettings
    disturbance: Disturbance = field(default_factory=Disturbance)
    seed: int = 0
    allow_exceeding_bd: bool = False

    def __post_init__(self):
        if not np.isfinite(self.t_final) or self.t_final <= 0:
            raise ValueError(f"scenario t_final = {self.t_final!r}: must be a positive finite time")
        object.__setattr__(self, "x0", tuple(float(v) for v in np.ravel(self.x0)))
        object.__setattr__(self, "xhat0", tuple(float(v) for v in np.ravel(self.xhat0)))
        if not all(np.isfinite(self.x0)) or not all(np.isfinite(self.xhat0)):
            raise ValueError("scenario x0/xhat0: must be finite")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"scenario seed = {self.seed!r}: must be an integer >= 0")

    def check(self, design) -> None:
        """Raise ``ValueError`` when the scenario does not fit ``design``."""
        n = design.n
        if len(self.x0) != n or len(self.xhat0) != n:
            raise ValueError(f"scenario {self.name!r}: x0/xhat0 need n = {n} values, got {len(self.x0)}/{len(self.xhat0)}")
        b_d = design.plant.b_d
        if self.disturbance.amplitude > b_d * (1 + 1e-12) and not self.allow_exceeding_bd:
            raise ValueError(f"scenario {self.name!r}: disturbance amplitude {self.disturbance.amplitude:g} exceeds "
                             f"the design's bound b_d = {b_d:g} (set allow_exceeding_bd to run it anyway)")

    def times(self, design) -> np.ndarray:
        N = int(round(self.t_final / design.timing.h))
        return np.arange(N) * design.timing.h

    def disturbance_samples(self, design) -> np.ndarray:
        return self.disturbance.samples(self.times(design), self.seed)

    def with_(self, **changes) -> "Scenario":
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return {"name": self.name, "t_final": self.t_final, "x0": list(self.x0), "xhat0": list(self.xhat0),
                "reference": self.reference.to_dict(), "disturbance": self.disturbance.to_dict(),
                "seed": int(self.seed)}


def scenario_from_design(design, t_final: float | None = None) -> Scenario:
    """The design's own ``[scenario]`` section as a ``Scenario`` (sine or no disturbance)."""
    sc = design.scenario
    kind = "sine" if sc.disturbance == "sine" else "none"
    return Scenario(
        name="default",
        t_final=sc.t_final if t_final is None else float(t_final),
        x0=tuple(design.x0),
        xhat0=tuple(design.xhat0),
        reference=design.reference,
        disturbance=Disturbance(kind=kind, amplitude=sc.d_amplitude, omega=sc.d_omega if sc.d_omega > 0 else 1.0),
        seed=sc.seed,
    )


def named_scenario(design, name: str = "default", t_final: float | None = None, seed: int | None = None) -> Scenario:
    """One of ``SCENARIO_NAMES`` built around the design's scenario, with amplitude b_d.

    ``default`` is the design's own scenario; ``sine`` is ``b_d sin(2 t)``; ``step`` switches
    ``b_d`` on at a quarter of the horizon; ``random`` is the band-limited multisine with cut-off
    5 rad/s and ``|d| <= b_d``; ``none`` has d = 0.
    """
    base = scenario_from_design(design, t_final)
    if seed is not None:
        base = base.with_(seed=int(seed))
    b_d = design.plant.b_d
    if name == "default":
        return base
    if name == "sine":
        return base.with_(name=name, disturbance=Disturbance("sine", b_d, 2.0))
    if name == "step":
        return base.with_(name=name, disturbance=Disturbance("step", b_d, t_step=base.t_final / 4))
    if name == "random":
        return base.with_(name=name, disturbance=Disturbance("random", b_d, 5.0))
    if name == "none":
        return base.with_(name=name, disturbance=Disturbance("none"))
    raise ValueError(f"scenario {name!r}: must be one of {SCENARIO_NAMES}")


def sample_initial_states(design, count: int, radius: float | None = None, seed: int = 0,
                          center=None) -> np.ndarray:
    """``count`` plant initial states, uniform in the ball ``||x0 - center|| <= radius``.

    Defaults: ``center`` the design's x0, ``radius`` its ``scenario.initial_radius`` (the
    certified initial set). Returns a (count, n) array, reproducible from ``seed``.
    """
    n = design.n
    center = design.x0 if center is None else np.asarray(center, dtype=float)
    radius = design.scenario.initial_radius if radius is None else float(radius)
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(count, n))
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-300)
    r = radius * rng.uniform(0.0, 1.0, count) ** (1.0 / n)
    return center[None, :] + direction * r[:, None]
