"""Simulation scenarios: initial state, reference and a seeded disturbance profile.

A ``Scenario`` fixes everything a run needs besides the design: the horizon, the plant and
observer initial states, the reference y_d(t) and the disturbance samples d_k (held over each
period h by the zero-order hold), drawn from a ``Disturbance`` profile (``ncskit.design.signals``)
with the scenario's ``seed``, so a scenario reproduces its samples exactly. A design's own
``[scenario]`` section (``ScenarioSettings``) is the source of its default scenario
(``scenario_from_design``); ``named_scenario`` varies it.

The amplitude must not exceed the design's bound b_d unless ``allow_exceeding_bd`` is set:
a certificate is only claimed for ``|d| <= b_d``.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ncskit.design.settings import ReferenceSettings
from ncskit.design.signals import DISTURBANCE_KINDS, Disturbance

__all__ = ["Disturbance", "DISTURBANCE_KINDS", "Scenario", "scenario_from_design", "named_scenario",
           "SCENARIO_NAMES", "sample_initial_states"]

SCENARIO_NAMES = ("default", "sine", "step", "random", "none")
"""The scenarios ``named_scenario`` builds around a design (``ncskit simulate --scenario``)."""


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the design.

    Parameters
    ----------
    name : str
        Shown in tables and summaries.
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

    Examples
    --------
    >>> from ncskit.design import ReferenceSettings
    >>> sc = Scenario("test", 1.0, (0.0, 0.0), (0.0, 0.0), ReferenceSettings(0.1, 1.0), Disturbance("step", 0.1))
    >>> sc.with_(seed=3).seed, sc.disturbance.kind
    (3, 'step')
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
        """Raise ``ValueError`` when the scenario does not fit ``design``.

        Parameters
        ----------
        design : Design
            Its order must match x0 and xhat0, and its bound b_d the disturbance's amplitude (unless
            ``allow_exceeding_bd``).

        Returns
        -------
        None
        """
        n = design.n
        if len(self.x0) != n or len(self.xhat0) != n:
            raise ValueError(f"scenario {self.name!r}: x0/xhat0 need n = {n} values, got {len(self.x0)}/{len(self.xhat0)}")
        for key in ("x0", "xhat0"):
            design.plant.omega.require_near(f"scenario.{key}", getattr(self, key))
        b_d = design.plant.b_d
        if self.disturbance.amplitude > b_d * (1 + 1e-12) and not self.allow_exceeding_bd:
            raise ValueError(f"scenario {self.name!r}: disturbance amplitude {self.disturbance.amplitude:g} exceeds "
                             f"the design's bound b_d = {b_d:g} (set allow_exceeding_bd to run it anyway)")

    def times(self, design) -> np.ndarray:
        """The sample times of a run of this scenario.

        Parameters
        ----------
        design : Design
            Its period h sets the samples.

        Returns
        -------
        numpy.ndarray
            ``design.timing.sample_times(t_final)``.
        """
        return design.timing.sample_times(self.t_final)

    def disturbance_samples(self, design) -> np.ndarray:
        """The disturbance at the sample times, drawn with the scenario's seed.

        Parameters
        ----------
        design : Design
            The design to run (its h gives the times, ``times``).

        Returns
        -------
        numpy.ndarray
            d_k, one per sample.
        """
        return self.disturbance.samples(self.times(design), self.seed)

    def with_(self, **changes) -> "Scenario":
        """A copy with some fields replaced (validated again).

        Parameters
        ----------
        **changes
            Field name -> new value.

        Returns
        -------
        Scenario
        """
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """The scenario by name, for summaries and JSON.

        Returns
        -------
        dict
        """
        return {"name": self.name, "t_final": self.t_final, "x0": list(self.x0), "xhat0": list(self.xhat0),
                "reference": self.reference.to_dict(), "disturbance": self.disturbance.to_dict(),
                "seed": int(self.seed)}


def scenario_from_design(design, t_final: float | None = None) -> Scenario:
    """The design's own ``[scenario]`` section as a ``Scenario`` (sine or no disturbance).

    Parameters
    ----------
    design : Design
    t_final : float, optional
        Horizon override.

    Returns
    -------
    Scenario
        Named ``"default"``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> scenario_from_design(pendulum_design()).disturbance.to_dict()["omega"]
    2.0
    """
    sc = design.scenario
    return Scenario(
        name="default",
        t_final=sc.t_final if t_final is None else float(t_final),
        x0=tuple(design.x0),
        xhat0=tuple(design.xhat0),
        reference=design.reference,
        disturbance=sc.disturbance_profile(),
        seed=sc.seed,
    )


def named_scenario(design, name: str = "default", t_final: float | None = None, seed: int | None = None) -> Scenario:
    """One of ``SCENARIO_NAMES`` built around the design's scenario, with amplitude b_d.

    ``default`` is the design's own scenario; ``sine`` is ``b_d sin(2 t)``; ``step`` switches
    ``b_d`` on at a quarter of the horizon; ``random`` is the band-limited multisine with cut-off
    5 rad/s and ``|d| <= b_d``; ``none`` has d = 0.

    Parameters
    ----------
    design : Design
    name : str
        One of ``SCENARIO_NAMES``.
    t_final : float, optional
        Horizon override.
    seed : int, optional
        Seed override.

    Returns
    -------
    Scenario

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> named_scenario(pendulum_design(), "random", seed=4).disturbance.kind
    'random'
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

    Parameters
    ----------
    design : Design
    count : int
        Number of states.
    radius : float, optional
        Ball radius (default ``scenario.initial_radius``, the certified initial set).
    seed : int
        Seed of the draws.
    center : array_like, optional
        Ball centre (default the design's x0).

    Returns
    -------
    (count, n) array
        Reproducible from ``seed``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> x0 = sample_initial_states(d, 100, seed=1)
    >>> x0.shape, bool(np.all(np.linalg.norm(x0 - d.x0, axis=1) <= d.scenario.initial_radius))
    ((100, 2), True)
    """
    n = design.n
    center = design.x0 if center is None else np.asarray(center, dtype=float)
    radius = design.scenario.initial_radius if radius is None else float(radius)
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(count, n))
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-300)
    r = radius * rng.uniform(0.0, 1.0, count) ** (1.0 / n)
    return center[None, :] + direction * r[:, None]
