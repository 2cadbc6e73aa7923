"""``synthesize(design)``: search the gains for designs that pass every check, with differential evolution.

The search space (``SearchSpace``) holds the observer (``observer.alpha0``, ``observer.filter_roots``), the
sliding surface and its gain (``controller.lam``, ``controller.k``), the actuator bound ``plant.u_max``, the
basis (``basis.points``, ``basis.widths``) and the learning law (``adaptation.gamma``, ``adaptation.sigma``,
``adaptation.rho``). Each name has bounds derived from the design's own value (``SearchSpace.default``); the
``[synthesize]`` table of a design file changes them (``SearchSpace.narrowed``):

.. code-block:: toml

    [synthesize]
    controller.k = [2.0, 40.0]        # [lo, hi]; lo = hi fixes the value
    observer.filter_roots = [-80.0, -10.0]
    basis.points = [4, 6]             # every entry of a list setting gets the same bounds

``plant.u_max`` is searched on ``U_MAX_LEVELS`` levels (the plant's interval bounds depend on it, and are
cached per level); its default range is [u_max / 2, u_max]: the actuator you have is the upper end. With a
prior W0 (``adaptation.prior``) the basis is fixed by default: the prior's weights belong to its basis.

Every candidate is evaluated by ``evaluate_candidate``: ``certify``, then, when every check passes, the
design's own scenario (``simulate``, steady-state ``tracking_metrics`` after half the horizon). Its score,
which ``scipy.optimize.differential_evolution`` minimises, orders every certified candidate before every
failing one: a failing candidate scores ``1 + (failed checks) + (mean normalised violation)`` (so that the
search is guided towards feasibility), a certified one ``-1 < score <= 0`` from the objective
(``OBJECTIVES``). The population is evaluated through one ``Engine`` (this process, forked local processes or
a Dask cluster), a generation at a time, so the same ``seed`` gives the same candidates, scores and front
whatever runs them.

The Pareto front is taken over the certified candidates: the certified tracking radius (smaller), the simulated
tracking error (smaller) and the controller step's cost (``step_instructions``, smaller), and with the
objective ``delay-margin`` also the certified delay margin (larger), which costs a bisection of certifies per
certified candidate; otherwise the delay margin is computed for the members of the front only.
"""
from __future__ import annotations

import math
import sys
import time
import tomllib
from dataclasses import dataclass

import numpy as np

from .engine import Engine

__all__ = ["OBJECTIVES", "SEARCH_NAMES", "U_MAX_LEVELS", "SearchBound", "SearchSpace", "Candidate", "Synthesis",
           "search_table", "evaluate_candidate", "pareto_front", "synthesize", "front_table", "step_instructions"]

OBJECTIVES = ("delay-margin", "tracking-radius", "tracking")
"""What ``synthesize`` optimises among certified designs: the certified delay margin (larger), the certified
tracking radius (smaller), the simulated steady-state tracking error (smaller)."""

# name -> (kind, default bounds from the design's value v): "log" positive, searched on log10; "neg_log" negative
# (roots), log10 of the magnitude; "int" integer; "level" one of U_MAX_LEVELS levels
SEARCH_NAMES = {
    "observer.alpha0": "log",
    "observer.filter_roots": "neg_log",
    "controller.lam": "log",
    "controller.k": "log",
    "plant.u_max": "level",
    "basis.points": "int",
    "basis.widths": "log",
    "adaptation.gamma": "log",
    "adaptation.sigma": "log",
    "adaptation.rho": "log",
}
"""The settings ``synthesize`` searches, each with how it is searched."""

U_MAX_LEVELS = 5
"""Levels of ``plant.u_max`` between its bounds (the plant's interval bounds are computed once per level)."""

_DEFAULT_FACTOR = {"observer.alpha0": 4.0, "observer.filter_roots": 4.0, "controller.lam": 4.0,
                   "controller.k": 4.0, "basis.widths": 2.0, "adaptation.gamma": 10.0, "adaptation.sigma": 100.0,
                   "adaptation.rho": 10.0}
_INVALID_SCORE = 100.0  # a candidate the design refuses (e.g. a non-Hurwitz surface): worse than any check failure


@dataclass(frozen=True)
class SearchBound:
    """The bounds of one searched setting; a list setting has one pair per entry.

    Parameters
    ----------
    name : str
        One of ``SEARCH_NAMES`` ("section.key").
    lo, hi : tuple of float
        Bounds of every entry (``lo[i] <= hi[i]``; equal: the entry is fixed).

    Examples
    --------
    >>> SearchBound("controller.k", (2.0,), (20.0,)).free
    1
    """

    name: str
    lo: tuple
    hi: tuple

    @property
    def kind(self) -> str:
        """How the setting is searched (``SEARCH_NAMES``)."""
        return SEARCH_NAMES[self.name]

    @property
    def free(self) -> int:
        """How many entries vary (lo < hi)."""
        return sum(1 for a, b in zip(self.lo, self.hi) if a < b)


def _finite_pair(key: str, value) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError(f"synthesize.{key} = {value!r}: need the pair [lo, hi]")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"synthesize.{key} = {list(value)!r}: bounds must be numbers")
        if not math.isfinite(float(v)):
            raise ValueError(f"synthesize.{key} = {list(value)!r}: bounds must be finite (no NaN or inf)")
        out.append(float(v))
    if out[0] > out[1]:
        raise ValueError(f"synthesize.{key} = {list(value)!r}: lo > hi")
    return out[0], out[1]


def _flatten(table: dict, prefix: str = "") -> dict:
    """``{"controller": {"k": [..]}}`` (TOML dotted keys) and ``{"controller.k": [..]}`` alike as flat names."""
    out = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def _setting(design, name: str):
    section, key = name.split(".")
    part = {"plant": design.plant_settings, "basis": design.basis_settings}.get(section) or getattr(design, section)
    return getattr(part, key)


@dataclass(frozen=True)
class SearchSpace:
    """The bounds of every searched setting (``SEARCH_NAMES``), and the map from a search vector to a design.

    Parameters
    ----------
    bounds : tuple of SearchBound
        In ``SEARCH_NAMES`` order.

    Examples
    --------
    >>> from pathlib import Path
    >>> import ncskit
    >>> from ncskit.design import load_design
    >>> duffing = Path(ncskit.__file__).parents[1] / "examples" / "duffing.toml"  # the repository's example
    >>> space = SearchSpace.default(load_design(duffing))
    >>> space.bound("controller.k").lo, space.bound("controller.k").hi
    ((1.25,), (20.0,))
    >>> space.names()[:3]
    ['observer.alpha0', 'observer.filter_roots[0]', 'controller.lam[0]']
    """

    bounds: tuple

    @classmethod
    def default(cls, design) -> "SearchSpace":
        """Bounds derived from ``design``: a factor around each value (4 for the observer, Lambda and k, 2 for
        the widths, 10 for gamma and rho, 100 for sigma), points +- 2 (at least 2), u_max in [u_max / 2, u_max].

        A value of 0 (gamma, sigma) stays fixed; with a prior the basis stays fixed.

        Parameters
        ----------
        design : Design

        Returns
        -------
        SearchSpace
        """
        if not design.observer.has_filter or design.observer.estimates_disturbance:
            raise ValueError("synthesize: the design's observer is the extended-state observer, which no theorem "
                             "covers yet; synthesize searches the paper's observer (filter_roots, alpha0)")
        out = []
        fixed_basis = bool(design.adaptation.prior)
        for name, kind in SEARCH_NAMES.items():
            value = _setting(design, name)
            values = list(value) if isinstance(value, tuple) else [value]
            lo, hi = [], []
            for v in values:
                if kind == "int":
                    a, b = (v, v) if fixed_basis else (max(2, v - 2), v + 2)
                elif kind == "level":
                    a, b = v / 2, v
                elif name.startswith("basis.") and fixed_basis or v == 0:
                    a, b = v, v
                else:
                    f = _DEFAULT_FACTOR[name]
                    a, b = sorted((v / f, v * f))
                lo.append(float(a) if kind != "int" else int(a))
                hi.append(float(b) if kind != "int" else int(b))
            out.append(SearchBound(name, tuple(lo), tuple(hi)))
        return cls(tuple(out))

    def narrowed(self, table: dict) -> "SearchSpace":
        """These bounds with the ``[synthesize]`` table's ``name = [lo, hi]`` replacing those it names.

        Parameters
        ----------
        table : dict
            The ``[synthesize]`` table (dotted keys as nested tables or as names "section.key").

        Returns
        -------
        SearchSpace

        Raises
        ------
        ValueError
            One line naming the key: an unknown name, not a pair of finite numbers, lo > hi, a bound the
            setting cannot take (<= 0 for a positive setting, >= 0 for a root, a non-integer or < 1 point count).

        Examples
        --------
        >>> from pathlib import Path
        >>> import ncskit
        >>> from ncskit.design import load_design
        >>> duffing = Path(ncskit.__file__).parents[1] / "examples" / "duffing.toml"  # the repository's example
        >>> space = SearchSpace.default(load_design(duffing))
        >>> space.narrowed({"controller": {"k": [3.0, 3.0]}}).bound("controller.k").free
        0
        >>> try:
        ...     space.narrowed({"controller.kk": [1.0, 2.0]})
        ... except ValueError as exc:
        ...     print(str(exc)[:41])
        synthesize.controller.kk: unknown name; k
        """
        if not isinstance(table, dict):
            raise ValueError(f"[synthesize] = {table!r}: must be a table of name = [lo, hi]")
        given = _flatten(table)
        out = []
        for key in given:
            if key not in SEARCH_NAMES:
                raise ValueError(f"synthesize.{key}: unknown name; known: {', '.join(SEARCH_NAMES)}")
        for b in self.bounds:
            if b.name not in given:
                out.append(b)
                continue
            lo, hi = _finite_pair(b.name, given[b.name])
            kind = b.kind
            if kind == "int" and not (lo.is_integer() and hi.is_integer() and lo >= 1):
                raise ValueError(f"synthesize.{b.name} = {[lo, hi]!r}: point counts must be integers >= 1")
            if kind in ("log", "level") and lo <= 0:
                raise ValueError(f"synthesize.{b.name} = {[lo, hi]!r}: bounds must be > 0")
            if kind == "neg_log" and hi >= 0:
                raise ValueError(f"synthesize.{b.name} = {[lo, hi]!r}: roots must be < 0 (Hurwitz)")
            if kind == "int":
                lo, hi = int(lo), int(hi)
            out.append(SearchBound(b.name, (lo,) * len(b.lo), (hi,) * len(b.hi)))
        return SearchSpace(tuple(out))

    def bound(self, name: str) -> SearchBound:
        """The bounds of ``name``.

        Parameters
        ----------
        name : str

        Returns
        -------
        SearchBound
        """
        return next(b for b in self.bounds if b.name == name)

    def _coordinates(self):
        """(bound, entry) of every free entry, in order."""
        return [(b, i) for b in self.bounds for i in range(len(b.lo)) if b.lo[i] < b.hi[i]]

    def names(self) -> list:
        """The name of every coordinate of a search vector (``"name[i]"`` for an entry of a list setting).

        Returns
        -------
        list of str
        """
        return [b.name + (f"[{i}]" if len(b.lo) > 1 or b.name in _LISTS else "") for b, i in self._coordinates()]

    def unit_bounds(self) -> tuple:
        """The bounds of the search vector's coordinates (log10 for log-searched ones, level index for u_max)
        and which coordinates are integers.

        Returns
        -------
        (list of (float, float), numpy.ndarray of bool)
        """
        bounds, integer = [], []
        for b, i in self._coordinates():
            lo, hi = b.lo[i], b.hi[i]
            if b.kind == "log":
                bounds.append((math.log10(lo), math.log10(hi)))
            elif b.kind == "neg_log":
                bounds.append((math.log10(-hi), math.log10(-lo)))
            elif b.kind == "level":
                bounds.append((0.0, float(U_MAX_LEVELS - 1)))
            else:
                bounds.append((float(lo), float(hi)))
            integer.append(b.kind in ("int", "level"))
        return bounds, np.array(integer, dtype=bool)

    def u_max_levels(self) -> list:
        """The values ``plant.u_max`` can take (one when it is fixed).

        Returns
        -------
        list of float
        """
        b = self.bound("plant.u_max")
        if b.lo[0] == b.hi[0]:
            return [b.lo[0]]
        return [float(v) for v in np.linspace(b.lo[0], b.hi[0], U_MAX_LEVELS)]

    def changes(self, x) -> dict:
        """The ``Design.with_`` changes of the search vector ``x``.

        Parameters
        ----------
        x : array_like
            One value per coordinate (``names``).

        Returns
        -------
        dict
            Section -> {key: value}, TOML types.
        """
        x = list(np.asarray(x, dtype=float))
        values = {b.name: list(b.lo) for b in self.bounds}
        levels = self.u_max_levels()
        for (b, i), v in zip(self._coordinates(), x):
            if b.kind == "log":
                values[b.name][i] = float(10.0 ** v)
            elif b.kind == "neg_log":
                values[b.name][i] = -float(10.0 ** v)
            elif b.kind == "level":
                values[b.name][i] = levels[int(round(v))]
            else:
                values[b.name][i] = int(round(v))
        out: dict = {}
        for name, vals in values.items():
            section, key = name.split(".")
            out.setdefault(section, {})[key] = vals if name in _LISTS else vals[0]
        return out

    def design(self, base, x):
        """The design of the search vector ``x`` (``ValueError`` when the design refuses it).

        Parameters
        ----------
        base : Design
            What is not searched comes from it.
        x : array_like

        Returns
        -------
        Design
        """
        return base.with_(**self.changes(x))

    def vector(self, design) -> np.ndarray:
        """The search vector of ``design``'s own settings, clipped into the bounds.

        Parameters
        ----------
        design : Design

        Returns
        -------
        numpy.ndarray
        """
        bounds, _ = self.unit_bounds()
        out = []
        levels = self.u_max_levels()
        for (b, i), (lo, hi) in zip(self._coordinates(), bounds):
            value = _setting(design, b.name)
            v = (list(value) if isinstance(value, tuple) else [value])[i]
            if b.kind == "log":
                u = math.log10(v) if v > 0 else lo
            elif b.kind == "neg_log":
                u = math.log10(-v)
            elif b.kind == "level":
                u = int(np.argmin([abs(v - level) for level in levels]))
            else:
                u = v
            out.append(min(max(u, lo), hi))
        return np.array(out, dtype=float)


_LISTS = ("observer.filter_roots", "controller.lam", "basis.points", "basis.widths")


def search_table(path) -> dict:
    """The ``[synthesize]`` table of a design file (empty when it has none).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    dict

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> path = Path(tempfile.mkdtemp()) / "d.toml"
    >>> _ = path.write_text('[plant]\\nname = "x"\\n[synthesize]\\ncontroller.k = [1.0, 4.0]\\n')
    >>> search_table(path)
    {'controller': {'k': [1.0, 4.0]}}
    """
    from ncskit.design.input_file import read_input_text

    try:
        data = tomllib.loads(read_input_text(path, "design file"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML ({exc})") from None
    table = data.get("synthesize", {})
    if not isinstance(table, dict):
        raise ValueError(f"{path}: [synthesize] must be a table of name = [lo, hi], got {table!r}")
    return table


def step_instructions(design) -> int:
    """The cost of one controller step: the instructions of its CasADi SX Function (``controller_step``).

    Every arithmetic operation, comparison and library call of the generated C step is one instruction, and so
    is each input, output and constant load: the count follows the header's ``NCS_STEP_FLOPS`` (which leaves the
    loads out) and is cheap to read without generating the C.

    Parameters
    ----------
    design : Design

    Returns
    -------
    int

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> step_instructions(pendulum_design()) > 1000
    True
    """
    from ncskit.design.closed_loop import controller_step

    return int(controller_step(design).n_instructions())


@dataclass(frozen=True)
class Candidate:
    """One evaluated point of the search.

    Parameters
    ----------
    index : int
        Evaluation number (0 first).
    changes : dict
        The ``Design.with_`` changes of the point (``SearchSpace.changes``).
    passed : bool
        Every check passes.
    failed : tuple of str
        The checks that fail (or ``("invalid design",)``).
    score : float
        What the optimizer minimises (module docstring).
    tracking_radius : float
        The certified tracking radius (inf when a theorem step fails).
    tracking_error : float
        The simulated steady-state max |y - y_d| (nan: not simulated, the candidate fails a check).
    instructions : int
        ``step_instructions`` (0 for an invalid design).
    delay_margin : float
        The certified delay margin [s] (nan: not computed).
    note : str
        Why the design is invalid, if it is.

    Examples
    --------
    >>> Candidate(0, {}, False, ("gain_condition",), 2.5).certified
    False
    """

    index: int
    changes: dict
    passed: bool
    failed: tuple
    score: float
    tracking_radius: float = math.inf
    tracking_error: float = math.nan
    instructions: int = 0
    delay_margin: float = math.nan
    note: str = ""

    @property
    def certified(self) -> bool:
        """Every check passed (the only candidates the front and the chosen design are taken from)."""
        return bool(self.passed)


def _violation(check) -> float:
    """How far a failed check is from passing, in [0, 1]."""
    v, t = float(check.value), float(check.threshold)
    if not (math.isfinite(v) and math.isfinite(t)):
        return 1.0
    return min(1.0, abs(v - t) / (abs(v) + abs(t) + 1e-300))


def _objective_score(objective: str, radius: float, error: float, margin: float, scale: float) -> float:
    """A certified candidate's score in (-1, 0]: smaller is better."""
    if objective == "delay-margin":
        return -margin / (margin + scale)
    value = radius if objective == "tracking-radius" else error
    if not math.isfinite(value):
        return 0.0
    return -scale / (value + scale)


@dataclass(frozen=True)
class _Context:
    """What every evaluation needs (sent once to each worker)."""

    base: object
    space: SearchSpace
    objective: str
    starts: int
    scale: float


def evaluate_candidate(context: _Context, item) -> Candidate:
    """Certify the candidate ``item = (index, x)``, and simulate it when it passes (module docstring).

    Parameters
    ----------
    context : _Context
        The base design, the space, the objective, the IPOPT starts and the score scale.
    item : (int, array_like)

    Returns
    -------
    Candidate

    Examples
    --------
    >>> from pathlib import Path
    >>> import ncskit
    >>> from ncskit.design import load_design
    >>> d = load_design(Path(ncskit.__file__).parents[1] / "examples" / "duffing.toml")
    >>> space = SearchSpace.default(d)
    >>> c = evaluate_candidate(_Context(d, space, "tracking", 2, 0.01), (0, space.vector(d)))  # doctest: +SKIP
    >>> c.passed, c.failed[0]  # doctest: +SKIP
    (False, 'learning_rate_swap')
    """
    from ncskit.verification import certify, certified_delay_margin

    from .networked import simulate, tracking_metrics

    index, x = item
    space = context.space
    changes = space.changes(x)
    try:
        design = context.base.with_(**changes)
    except ValueError as exc:
        return Candidate(index, changes, False, ("invalid design",), _INVALID_SCORE, note=str(exc).splitlines()[0])
    try:
        cert = certify(design, starts=context.starts)
    except ValueError as exc:  # a numerical overflow in a bound of an extreme candidate
        return Candidate(index, changes, False, ("invalid design",), _INVALID_SCORE, note=str(exc).splitlines()[0])
    instructions = step_instructions(design)
    radius = float(cert.radii["tracking"])
    if not cert.passed:
        failed = cert.failed()
        score = 1.0 + len(failed) + float(np.mean([_violation(c) for c in failed]))
        return Candidate(index, changes, False, tuple(c.name for c in failed), score, radius,
                         instructions=instructions)
    t_final = design.scenario.t_final
    error = float(tracking_metrics(simulate(design), after=t_final / 2)["max_tracking"])
    margin = certified_delay_margin(design) if context.objective == "delay-margin" else math.nan
    score = _objective_score(context.objective, radius, error, margin, context.scale)
    return Candidate(index, changes, True, (), score, radius, error, instructions, margin)


def pareto_front(candidates, with_margin: bool = False) -> list:
    """The certified candidates that no other certified candidate dominates.

    Criteria: tracking radius, tracking error and instructions (smaller is better), and with ``with_margin`` the
    delay margin (larger is better). Equal criteria keep the first candidate.

    Parameters
    ----------
    candidates : iterable of Candidate
    with_margin : bool

    Returns
    -------
    list of Candidate
        Sorted by tracking error.

    Examples
    --------
    >>> a = Candidate(0, {}, True, (), -0.5, 0.3, 0.01, 100)
    >>> b = Candidate(1, {}, True, (), -0.4, 0.4, 0.02, 100)
    >>> c = Candidate(2, {}, False, ("gain_condition",), 2.0, 0.1, math.nan, 50)
    >>> [m.index for m in pareto_front([a, b, c])]
    [0]
    """
    def key(c):
        k = (c.tracking_radius, c.tracking_error, float(c.instructions))
        return k + ((-c.delay_margin,) if with_margin else ())

    certified = [c for c in candidates if c.certified]
    front, seen = [], set()
    for c in certified:
        kc = key(c)
        if kc in seen:
            continue
        dominated = any(all(a <= b for a, b in zip(key(o), kc)) and key(o) != kc for o in certified)
        if not dominated:
            front.append(c)
            seen.add(kc)
    return sorted(front, key=lambda c: (c.tracking_error, c.index))


@dataclass(frozen=True)
class Synthesis:
    """The result of ``synthesize``.

    Parameters
    ----------
    objective : str
    candidates : tuple of Candidate
        Every evaluation, in order.
    front : tuple of Candidate
        ``pareto_front`` of the certified candidates, each with its delay margin.
    best : Candidate or None
        The certified candidate of best objective (None when none passed every check).
    design : Design or None
        ``best``'s design.
    certificate : Certificate or None
        A fresh ``certify`` of ``design`` (independent of the search's evaluation).
    seed : int
    wall_time : float
        Seconds of the search (evaluations and front).
    engine : str
        Where the candidates ran (``Engine.describe``).

    Examples
    --------
    >>> Synthesis("tracking", (), (), None, None, None, 0, 0.0, "this process").found
    False
    """

    objective: str
    candidates: tuple
    front: tuple
    best: Candidate | None
    design: object
    certificate: object
    seed: int
    wall_time: float
    engine: str = ""

    @property
    def found(self) -> bool:
        """A certified design was found (and re-certified)."""
        return self.design is not None and self.certificate is not None and bool(self.certificate.passed)

    def fingerprint(self) -> list:
        """The front as plain numbers (index, radius, error, instructions, margin; None for a margin not
        computed): equal for equal searches.

        Returns
        -------
        list of tuple
        """
        return [(c.index, c.tracking_radius, c.tracking_error, c.instructions,
                 c.delay_margin if math.isfinite(c.delay_margin) else None) for c in self.front]


def _population_size(budget: int, dim: int) -> int:
    """Members of a generation: at least 5 (scipy's minimum), about a quarter of the budget, at most 3 per
    coordinate."""
    return max(5, min(3 * dim, budget // 4))


def synthesize(design, objective: str = "tracking", budget: int = 60, seed: int = 0, space: SearchSpace | None = None,
               engine: Engine | None = None, starts: int = 10, progress: bool = True,
               delay_margins: bool = True) -> Synthesis:
    """Search ``space`` for certified designs with ``scipy.optimize.differential_evolution``.

    The first member of the initial population is ``design`` itself (its settings clipped into the bounds),
    the others a Latin hypercube of the seed. Each generation is one ``engine.map`` of ``evaluate_candidate``;
    the search stops after ``budget`` evaluations (rounded down to whole generations). Before the search the
    plant's interval bounds are computed here for every level of u_max, so forked workers inherit them.

    Parameters
    ----------
    design : Design
        The starting design; what is not searched is kept.
    objective : {"delay-margin", "tracking-radius", "tracking"}
    budget : int
        Evaluations (>= 5).
    seed : int
        Seed of the optimizer (same seed, same candidates on every engine).
    space : SearchSpace, optional
        Default: ``SearchSpace.default(design)``.
    engine : Engine, optional
        Default: this process.
    starts : int
        IPOPT starts per counterexample search of each certify (as ``certify``).
    progress : bool
        One tqdm bar over the evaluations, on stderr.
    delay_margins : bool
        Compute the certified delay margin of the front's members (a bisection of about log2(4 T / h)
        certifies each); with ``objective = "delay-margin"`` every certified candidate has it anyway.

    Returns
    -------
    Synthesis

    Examples
    --------
    >>> from pathlib import Path
    >>> import ncskit
    >>> from ncskit.design import load_design
    >>> d = load_design(Path(ncskit.__file__).parents[1] / "examples" / "duffing.toml")
    >>> result = synthesize(d, budget=6, seed=1, progress=False)  # doctest: +SKIP
    >>> result.found, len(result.candidates)  # doctest: +SKIP
    (True, 5)
    """
    from scipy.optimize import differential_evolution

    from ncskit.verification import certify
    from ncskit.verification.plant_bounds import plant_bounds

    if objective not in OBJECTIVES:
        raise ValueError(f"objective = {objective!r}: must be one of {', '.join(OBJECTIVES)}")
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 5:
        raise ValueError(f"budget = {budget!r}: need an integer >= 5 evaluations (the smallest population of "
                         "differential evolution)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r}: need an integer >= 0")
    space = SearchSpace.default(design) if space is None else space
    engine = Engine() if engine is None else engine
    t0 = time.perf_counter()
    bounds, integer = space.unit_bounds()
    if not bounds:
        raise ValueError("synthesize: every searched setting is fixed ([synthesize] gives lo = hi everywhere)")
    for level in space.u_max_levels():  # forked workers inherit these (they depend on the plant and u_max only)
        plant_bounds(design.with_(plant={"u_max": level}))
    scale = {"tracking": _baseline_error(design), "tracking-radius": 0.1, "delay-margin": design.timing.T or 0.05}
    context = _Context(design, space, objective, int(starts), float(scale[objective]))
    size = _population_size(int(budget), len(bounds))
    generations = max(0, int(budget) // size - 1)
    rng = np.random.default_rng(seed)
    init = _latin_hypercube(rng, size, bounds)
    init[0] = space.vector(design)
    candidates: list = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=size * (generations + 1), desc=f"synthesize ({engine.describe()})", unit="design",
                   file=sys.stderr)

    def evaluate_all(_func, xs):
        xs = [np.asarray(x, dtype=float) for x in xs]
        items = [(len(candidates) + i, x) for i, x in enumerate(xs)]
        found = engine.map(evaluate_candidate, items, shared=context, progress=False)
        candidates.extend(found)
        if bar is not None:
            bar.update(len(found))
            best = [c for c in candidates if c.certified]
            bar.set_postfix(certified=len(best))
        return [c.score for c in found]

    try:
        differential_evolution(_unused_objective, bounds, maxiter=generations, popsize=1, init=init, seed=seed,
                               polish=False, updating="deferred", workers=evaluate_all, integrality=integer, tol=0.0,
                               atol=0.0)
    finally:
        if bar is not None:
            bar.close()
    with_margin = objective == "delay-margin"
    front = pareto_front(candidates, with_margin)
    if delay_margins and not with_margin and front:  # the delay margin of the front's members only (a bisection of certifies each)
        margins = engine.map(_delay_margin, [c.changes for c in front], shared=design, desc="delay margin",
                             progress=progress)
        front = [_with_margin(c, m) for c, m in zip(front, margins)]
    certified = [c for c in candidates if c.certified]
    best = min(certified, key=lambda c: (c.score, c.index)) if certified else None
    chosen, cert = None, None
    if best is not None:
        chosen = design.with_(**best.changes)
        cert = certify(chosen, starts=int(starts))
    return Synthesis(objective, tuple(candidates), tuple(front), best, chosen, cert, int(seed),
                     time.perf_counter() - t0, engine.describe())


def _with_margin(c: Candidate, margin: float) -> Candidate:
    from dataclasses import replace

    return replace(c, delay_margin=float(margin))


def _delay_margin(design, changes) -> float:
    from ncskit.verification import certified_delay_margin

    return float(certified_delay_margin(design.with_(**changes)))


def _unused_objective(x):  # differential_evolution needs a callable; every evaluation goes through ``workers``
    raise AssertionError("evaluated through the engine")


def _latin_hypercube(rng, size: int, bounds) -> np.ndarray:
    """``size`` points of a Latin hypercube in ``bounds``, drawn from ``rng``."""
    dim = len(bounds)
    u = (np.argsort(rng.random((dim, size)), axis=1).T + rng.random((size, dim))) / size
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    return lo + u * (hi - lo)


def _baseline_error(design) -> float:
    """The scale of the tracking score: the reference amplitude / 100 (a tracking error of 1 % scores -1/2)."""
    return max(design.reference.amplitude, 1e-6) / 100.0


def front_table(result: Synthesis) -> str:
    """The Pareto front as one fixed-width table, the chosen design marked ``*``.

    Columns: the candidate, the certified delay margin [ms], the certified tracking radius, the simulated
    steady-state tracking error, the controller step's instructions (``step_instructions``), then the searched
    settings that differ between the members.

    Parameters
    ----------
    result : Synthesis

    Returns
    -------
    str

    Examples
    --------
    >>> c = Candidate(3, {"controller": {"k": 7.5}}, True, (), -0.6, 0.31, 0.0042, 7846, 0.072)
    >>> r = Synthesis("tracking", (c,), (c,), c, None, None, 0, 1.0)
    >>> print(front_table(r).splitlines()[2])
    *    3         72.0     0.31      0.0042      7846  controller.k=7.5
    """
    head = f"{'':1s} {'#':>4s} {'margin [ms]':>12s} {'radius':>8s} {'max|e|':>11s} {'instr.':>9s}  settings"
    lines = [head, "-" * len(head)]
    differing = _differing_keys(result.front)
    for c in result.front:
        mark = "*" if result.best is not None and c.index == result.best.index else " "
        settings = " ".join(f"{name}={_short(value)}" for name, value in _flat_changes(c.changes).items()
                            if name in differing or len(result.front) == 1)
        margin = f"{c.delay_margin * 1e3:12.1f}" if math.isfinite(c.delay_margin) else f"{'-':>12s}"
        lines.append(f"{mark:1s} {c.index:4d} {margin} {c.tracking_radius:8.3g} {c.tracking_error:11.4g} "
                     f"{c.instructions:9d}  {settings}")
    if not result.front:
        lines.append("(no candidate passed every check)")
    return "\n".join(lines)


def _flat_changes(changes: dict) -> dict:
    return {f"{section}.{key}": value for section, table in changes.items() for key, value in table.items()}


def _differing_keys(front) -> set:
    flats = [_flat_changes(c.changes) for c in front]
    if not flats:
        return set()
    return {k for k in flats[0] if any(f.get(k) != flats[0].get(k) for f in flats[1:])}


def _short(value) -> str:
    if isinstance(value, list):
        return "[" + ",".join(_short(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
