"""The whole design as one frozen object: settings, the parts derived from them, hash and TOML I/O."""
from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path

import numpy as np
import tomli_w

from .basis import RBFBasis
from .extended_observer import ExtendedObserverGains, design_extended_observer
from .file_format import COMMAND_SECTIONS, DESIGN_FORMAT, renamed_hint, upgrade_design_dict
from .input_file import read_input_text
from .layout import weight_layout
from .network_settings import NetworkSettings
from .observer import ObserverGains, design_observer
from .plant import Box, Plant
from .plant_source import is_file_source, plant_from_settings, relative_source, resolve_source
from .settings import (
    AdaptationSettings,
    BasisSettings,
    CompanionSettings,
    ControllerSettings,
    ObserverSettings,
    PlantSettings,
    PredictorSettings,
    ReferenceSettings,
    ScenarioSettings,
    TimingSettings,
)
from .shaping import ReferenceShaping, reference_shaping

__all__ = ["Design", "load_design", "save_design"]

_SECTIONS = {
    "plant": PlantSettings,
    "timing": TimingSettings,
    "companion": CompanionSettings,
    "basis": BasisSettings,
    "observer": ObserverSettings,
    "adaptation": AdaptationSettings,
    "predictor": PredictorSettings,
    "controller": ControllerSettings,
    "reference": ReferenceSettings,
    "scenario": ScenarioSettings,
    "network": NetworkSettings,
}
_OPTIONAL = ("scenario", "network")
"""Sections a design may leave out; ``[network]`` left out is absent (``Design.network`` None), not defaulted."""


@dataclass(frozen=True)
class Design:
    """A complete, validated networked-controller design.

    Each attribute is one frozen settings dataclass. Derived parts (``plant``, ``basis``,
    ``gains``) are computed once on demand. Construct with ``Design.from_dict``, ``load_design``,
    or ``dataclasses.replace`` on an existing design (``Design.with_``) to change a part; every
    route re-runs the cross-part validation.

    Parameters
    ----------
    plant_settings : PlantSettings
        Section ``[plant]``.
    timing : TimingSettings
        Section ``[timing]``: h, the delays T (or T_sc, T_ca), RK4 sub-steps, the start-up.
    companion : CompanionSettings
        Section ``[companion]``: the poles of A_s.
    basis_settings : BasisSettings
        Section ``[basis]``: the RBF grid.
    observer : ObserverSettings
        Section ``[observer]``: N(s) and alpha0, or the extended observer's poles.
    adaptation : AdaptationSettings
        Section ``[adaptation]``: the learning law and its projection.
    predictor : PredictorSettings
        Section ``[predictor]``: the kind and its rollout block length.
    controller : ControllerSettings
        Section ``[controller]``: Lambda, k, g_lo, the reference shaping.
    reference : ReferenceSettings
        Section ``[reference]``: y_d(t).
    scenario : ScenarioSettings
        Section ``[scenario]``: the default run and the certified initial ball.
    network : NetworkSettings, optional
        Section ``[network]``: bounded time-varying delays and packet loss (None: constant delays, no loss).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> d.n, d.timing.m, d.regressor_size
    (2, 50, 70)
    >>> d.with_(timing={"T": 0.02}).timing.m
    20
    """

    plant_settings: PlantSettings
    timing: TimingSettings
    companion: CompanionSettings
    basis_settings: BasisSettings
    observer: ObserverSettings
    adaptation: AdaptationSettings
    predictor: PredictorSettings
    controller: ControllerSettings
    reference: ReferenceSettings
    scenario: ScenarioSettings
    network: NetworkSettings | None = None

    def __post_init__(self):
        n = len(self.plant_settings.omega_lo)
        obs, ad = self.observer, self.adaptation
        checks = [
            ("companion.poles", len(self.companion.poles), n),
            ("basis.lo", len(self.basis_settings.lo), n),
            ("controller.lam", len(self.controller.lam), n - 1),
        ]
        if obs.has_filter:
            checks.append(("observer.filter_roots", len(obs.filter_roots), n - 1))
        if obs.estimates_disturbance:
            checks.append(("observer.poles", len(obs.poles), n + 1))
        if self.controller.shaping_poles:
            checks.append(("controller.shaping_poles", len(self.controller.shaping_poles), n))
        for name, got, want in checks:
            if got != want:
                raise ValueError(f"{name} has {got} entries; the plant has order n = {n}, so {want} are needed")
        if ad.law == "disturbance" and not obs.estimates_disturbance:
            raise ValueError("adaptation.law = 'disturbance': needs observer.disturbance = 'estimate' (the law is "
                             "driven by d_hat)")
        if ad.law == "observer_error" and not obs.has_filter:
            raise ValueError("adaptation.law = 'observer_error': needs observer.filter_roots and alpha0 (its filter "
                             "N(s)^-1)")
        if self.controller.shaping_poles and self.timing.startup != "hold":
            raise ValueError(f"controller.shaping_poles = {list(self.controller.to_dict()['shaping_poles'])!r}: only "
                             f"with timing.startup = 'hold' (startup is {self.timing.startup!r})")
        if self.scenario.x0 and len(self.scenario.x0) != n:
            raise ValueError(f"scenario.x0 = {list(self.scenario.x0)!r}: need n = {n} values")
        if self.scenario.xhat0 and len(self.scenario.xhat0) != n:
            raise ValueError(f"scenario.xhat0 = {list(self.scenario.xhat0)!r}: need n = {n} values")
        for key in ("x0", "xhat0"):
            if getattr(self.scenario, key):
                omega = Box(self.plant_settings.omega_lo, self.plant_settings.omega_hi)
                omega.require_near(f"scenario.{key}", getattr(self.scenario, key))
        M = self.timing.M
        if M > 0 and M % self.predictor.block != 0:
            raise ValueError(
                f"predictor.block = {self.predictor.block}: must divide the horizon M = (T_sc + T_ca)/h = {M} samples"
            )
        p = self.regressor_size
        if self.adaptation.prior and len(self.adaptation.prior) != p:
            raise ValueError(f"adaptation.prior has {len(self.adaptation.prior)} entries; the regressor has {p}")
        # Building the plant validates the registry name and parameters.
        plant = self.plant
        g_d_centre = float(plant.g_d_function()(plant.omega.center))
        if not self.controller.g_lo < g_d_centre:
            raise ValueError(
                f"controller.g_lo = {self.controller.g_lo!r}: the clip interval [g_lo, g_d] is empty "
                f"(g_d = {g_d_centre:.6g} at the centre of Omega)"
            )
        if obs.estimates_disturbance:
            self.eso  # the pole placement raises a ValueError naming observer.poles when it fails
        if self.network is not None:
            self.network.bound_samples(self.timing)  # multiples of h, at least the nominal delays
            if self.timing.startup != "fill":
                raise ValueError(f"network: needs timing.startup = 'fill' (startup is {self.timing.startup!r}); the "
                                 "time-stamped loop starts with the sensor line filled")

    # construction ----------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict, source: str = "design", base_dir=None) -> "Design":
        """Build from the TOML-shaped dict ``{"plant": {...}, "timing": {...}, ...}``.

        Parameters
        ----------
        data : dict
            One table per section; ``format`` optional (``file_format.upgrade_design_dict``).
        source : str
            What to call the design in messages.
        base_dir : str or Path, optional
            The directory a relative ``plant.source`` file is in (default: the current directory).

        Returns
        -------
        Design
        """
        data = {k: v for k, v in upgrade_design_dict(data, source).items() if k not in COMMAND_SECTIONS}
        unknown = sorted(set(data) - set(_SECTIONS))
        if unknown:
            raise ValueError(f"{source}: unknown section(s) {unknown!r}; known: {list(_SECTIONS)!r}"
                             + renamed_hint(unknown))
        missing = [s for s in _SECTIONS if s not in data and s not in _OPTIONAL]
        if missing:
            raise ValueError(f"{source}: missing section(s) {missing!r}")
        parts = {}
        for section, klass in _SECTIONS.items():
            if section == "network" and data.get(section) is None:
                parts[section] = None
                continue
            value = data.get(section, {})
            if not isinstance(value, dict):
                raise ValueError(f"{source}: section [{section}] must be a table, got {value!r}")
            if section == "plant" and isinstance(value.get("source"), str) and value["source"]:
                value = {**value, "source": resolve_source(value["source"], base_dir or ".")}
            parts[section] = klass.from_dict(value)
        return cls(
            plant_settings=parts["plant"],
            timing=parts["timing"],
            companion=parts["companion"],
            basis_settings=parts["basis"],
            observer=parts["observer"],
            adaptation=parts["adaptation"],
            predictor=parts["predictor"],
            controller=parts["controller"],
            reference=parts["reference"],
            scenario=parts["scenario"],
            network=parts["network"],
        )

    def to_dict(self) -> dict:
        """The design as the TOML-shaped dict of the current format (``from_dict`` reads it back).

        Returns
        -------
        dict
        """
        out = dict(format=DESIGN_FORMAT)
        for section, attr in zip(_SECTIONS, (f.name for f in fields(self))):
            value = getattr(self, attr)
            if value is not None:  # a design without [network] writes (and hashes) no such table
                out[section] = value.to_dict()
        return out

    def with_(self, **changes) -> "Design":
        """Copy with whole sections or single keys replaced: ``d.with_(timing={"T": 0.08})``.

        Parameters
        ----------
        **changes : dict
            Section name -> the keys to replace (``observer={"poles": [...]}`` replaces the whole section);
            ``network=None`` removes the ``[network]`` table.

        Returns
        -------
        Design
            Validated again; ``self`` is unchanged.
        """
        data = self.to_dict()
        for section, value in changes.items():
            if section not in _SECTIONS:
                raise ValueError(f"design: unknown section {section!r}{renamed_hint([section])}; "
                                 f"known: {list(_SECTIONS)!r}")
            if section == "network" and value is None:
                data.pop(section, None)
                continue
            data[section] = _SECTIONS[section].merged(data.get(section, {}), value)
        return Design.from_dict(data)

    # derived parts ---------------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """The plant order."""
        return len(self.plant_settings.omega_lo)

    @cached_property
    def plant(self) -> Plant:
        """The plant built from ``[plant]`` (registry name, parameters, bounds)."""
        return plant_from_settings(self.plant_settings)

    @cached_property
    def basis(self) -> RBFBasis:
        """The RBF basis of ``[basis]``."""
        bs = self.basis_settings
        return RBFBasis.grid(bs.lo, bs.hi, bs.points, bs.widths, bs.normalized)

    @cached_property
    def gains(self) -> ObserverGains:
        """The paper's observer gains (L, A_o, b0, the filter 1/N(s)) from A_s, N(s) and alpha0."""
        if not self.observer.has_filter:
            raise ValueError("design.gains: the paper's observer needs observer.filter_roots and alpha0 (this design "
                             "uses only the extended observer, design.eso)")
        try:
            return design_observer(self.companion.poly, self.observer.filter_roots, self.observer.alpha0)
        except (np.linalg.LinAlgError, OverflowError, FloatingPointError) as exc:
            raise ValueError(f"observer: alpha0 = {self.observer.alpha0!r}, filter_roots = "
                             f"{list(self.observer.filter_roots)!r}: the observer gains cannot be computed "
                             f"({exc})") from None

    @cached_property
    def eso(self) -> ExtendedObserverGains:
        """The extended observer's gains (L, l_d) with ``observer.disturbance = "estimate"``."""
        return design_extended_observer(self)

    @property
    def output_injection(self) -> np.ndarray:
        """The gain L of the controller's observer: the extended observer's with a disturbance estimate, else
        the paper's."""
        return self.eso.L if self.observer.estimates_disturbance else self.gains.L

    @cached_property
    def shaping(self) -> ReferenceShaping:
        """The reference shaping of ``controller.shaping_poles`` (``design.shaping``)."""
        if not self.controller.shaping_poles:
            raise ValueError("design.shaping: controller.shaping_poles is empty (no reference shaping)")
        return reference_shaping(self.controller.shaping_poles, self.timing.h)

    @property
    def regressor_size(self) -> int:
        """p = l (learn f only) or 2 l (learn f and g): the length of W = [W_f; W_g] (``weight_layout``)."""
        return weight_layout(self).size

    @property
    def prior(self) -> np.ndarray:
        """W0, the centre of the projection set (zeros unless given)."""
        if self.adaptation.prior:
            return np.array(self.adaptation.prior)
        return np.zeros(self.regressor_size)

    @property
    def x0(self) -> np.ndarray:
        """The plant's initial state of the scenario (zeros unless given)."""
        return np.array(self.scenario.x0) if self.scenario.x0 else np.zeros(self.n)

    @property
    def xhat0(self) -> np.ndarray:
        """The observer's initial estimate of the scenario (zeros unless given)."""
        return np.array(self.scenario.xhat0) if self.scenario.xhat0 else np.zeros(self.n)

    @cached_property
    def hash(self) -> str:
        """SHA-256 of the canonical settings and of the plant's symbolic f, g, g_d (and, for a builder, g_sign
        and g0; the builder's file enters by its name only, so a moved design keeps its hash)."""
        x = self.plant.symbols()
        payload = {
            "settings": self.to_dict(),
            "f": str(self.plant.f(x)),
            "g": str(self.plant.g(x)),
            "g_d": str(self.plant.g_d(x)),
        }
        spec = self.plant_settings.source
        if spec:
            if is_file_source(spec):
                payload["settings"]["plant"]["source"] = relative_source(spec, Path(spec.rpartition(":")[0]).parent)
            payload.update(g_sign=self.plant.g_sign, g0=float(self.plant.g0))
        blob = json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()

    def to_toml(self, base_dir=None) -> str:
        """The design as the text of a design file (current format).

        Parameters
        ----------
        base_dir : str or Path, optional
            The directory the file will be in: a ``plant.source`` file is written relative to it.

        Returns
        -------
        str
        """
        data = self.to_dict()
        spec = self.plant_settings.source
        if base_dir is not None and spec and is_file_source(spec):
            data["plant"]["source"] = relative_source(spec, base_dir)
        return tomli_w.dumps(data)

    @classmethod
    def from_toml(cls, text: str, source: str = "design file", base_dir=None) -> "Design":
        """Parse the text of a design file (a file without ``format`` is taken as the current one).

        Parameters
        ----------
        text : str
            TOML text.
        source : str
            What to call the file in messages.
        base_dir : str or Path, optional
            The file's directory (a relative ``plant.source`` is relative to it).

        Returns
        -------
        Design
        """
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{source}: not valid TOML ({exc})") from None
        except RecursionError:
            raise ValueError(f"{source}: not valid TOML (values nested too deeply)") from None
        data.setdefault("format", DESIGN_FORMAT)
        return cls.from_dict(data, source, base_dir)


def load_design(path) -> Design:
    """Read a design TOML file (``ValueError`` with the reason on any problem).

    A file of an older format is converted, with a one-line ``DesignFormatWarning``.

    Parameters
    ----------
    path : str or Path
        The design file.

    Returns
    -------
    Design

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from ncskit.design import pendulum_design
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "pendulum.toml"
    >>> load_design(save_design(pendulum_design(), path)) == pendulum_design()
    True
    """
    return Design.from_toml(read_input_text(path, "design file"), str(path), Path(path).parent)


def save_design(design: Design, path, overwrite: bool = False) -> Path:
    """Write ``design`` as TOML; refuses to replace an existing file unless ``overwrite``.

    Parameters
    ----------
    design : Design
    path : str or Path
        Where to write.
    overwrite : bool
        Replace an existing file (otherwise ``FileExistsError``).

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from ncskit.design import pendulum_design
    >>> path = save_design(pendulum_design(), pathlib.Path(tempfile.mkdtemp()) / "d.toml")
    >>> path.read_text().splitlines()[0]
    'format = "ncskit-design/2"'
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{str(path)!r} exists; pass overwrite=True to replace it")
    path.write_text(design.to_toml(path.parent))
    return path

