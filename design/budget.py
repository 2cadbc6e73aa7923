"""Size estimates checked before any allocation or code generation: memory and time budgets.

A design or a request can ask for far more than a machine holds: ``timing.rk4_substeps = 1e9``
unrolls a billion RK4 stages into the controller's expression graph, ``h = 1e-9`` makes the delay
line 10^8 samples long, ``basis.points = [1000, 1000]`` a million basis functions, ``--mc 10^9``
a billion runs. Each of these is estimated here from the settings alone (no graph is built) and
refused with one ``ValueError`` line naming the parameter, the estimate and the budget, before any
work starts.

The estimates are deliberately on the large side (measured on the pendulum: about 0.25 ms and well
under 1 kB per expression node to build, generate and compile, 8 bytes per stored number); they
only need the right order of magnitude. The budget is ``DEFAULT_MAX_MEMORY`` bytes and
``DEFAULT_MAX_SECONDS`` seconds, or what ``memory_budget`` sets (the command line's
``--max-memory`` and ``--max-time``).

A run too long to hold in memory is streamed instead (``stream_estimate``): its saved fields go to files
on disk, the loop is evaluated ``STREAM_CHUNK`` samples at a time, and only a few numbers per sample stay in
memory (the time axis, the disturbance, the Lyapunov function and the error norms a validation computes).
"""
from __future__ import annotations

import contextlib
import contextvars
import math
import re
from dataclasses import dataclass

from .predictors import rollout_blocks

__all__ = ["Budget", "SizeEstimate", "DEFAULT_MAX_MEMORY", "DEFAULT_MAX_SECONDS", "DEFAULT_MAX_MEMORY_TEXT",
           "current_budget", "memory_budget", "parse_size", "design_size", "code_estimate",
           "simulation_estimate", "monte_carlo_estimate", "check_estimate", "check_code", "check_simulation",
           "check_monte_carlo", "STREAM_CHUNK", "stream_estimate", "should_stream", "check_stream", "check_disk"]

DEFAULT_MAX_MEMORY = 2**30
"""Default memory budget: 1 GiB."""

DEFAULT_MAX_MEMORY_TEXT = "1G"
"""``DEFAULT_MAX_MEMORY`` as the command line writes it."""

DEFAULT_MAX_SECONDS = 3600.0
"""Default time budget of one piece of planned work: one hour."""

BYTES_PER_NODE = 1024
"""Memory per expression node while the graph is built, generated as C and compiled (an upper estimate)."""

SECONDS_PER_NODE = 3e-4
"""Time per expression node to build it and generate its C (measured 0.17-0.26 ms on the pendulum)."""

SECONDS_PER_SAMPLE_STATE = 2e-9
"""Time per sample and per loop-state entry of a compiled run (1.3 us per sample of the pendulum's 344)."""

STREAM_CHUNK = 10_000
"""Samples per call of the loop when a run is streamed to disk (a multiple of the rollout's own chunk of 1000,
so that a streamed run is the same computation as a held one). Its loop states take about 28 MB on the
pendulum."""

FIELDS_PER_SAMPLE_STATE = 4
"""Saved numbers per sample and plant coordinate (x, xi_hat, x_p, x_d(t - T_ca))."""

FIELDS_PER_SAMPLE = 5
"""Saved scalars per sample (u, u_applied, y_m, y_tilde, ||W||)."""

COPIES_PER_SIMULATION = 6
"""Runs a simulation report holds at once (the design's predictor, the baselines and the ideal loop); one of
them, the validation run, keeps every loop state."""


@dataclass(frozen=True)
class Budget:
    """How much memory and time planned work may take.

    Parameters
    ----------
    max_memory : int
        Bytes.
    max_seconds : float
        Seconds.

    Examples
    --------
    >>> Budget().max_memory == DEFAULT_MAX_MEMORY
    True
    """

    max_memory: int = DEFAULT_MAX_MEMORY
    max_seconds: float = DEFAULT_MAX_SECONDS


@dataclass(frozen=True)
class SizeEstimate:
    """The estimated cost of one piece of work.

    Parameters
    ----------
    what : str
        The work ("the controller's code", "the simulation", ...).
    memory : float
        Bytes.
    seconds : float
        Seconds.
    cause : str
        The settings that make it this large, as ``name = value`` (for the message).

    Examples
    --------
    >>> SizeEstimate("the simulation", 8e9, 10.0, "--t-final = 600").memory > DEFAULT_MAX_MEMORY
    True
    """

    what: str
    memory: float
    seconds: float
    cause: str


_BUDGET: contextvars.ContextVar[Budget] = contextvars.ContextVar("ncskit_budget", default=Budget())


def current_budget() -> Budget:
    """The budget in force (``memory_budget`` changes it).

    Returns
    -------
    Budget

    Examples
    --------
    >>> current_budget().max_seconds
    3600.0
    """
    return _BUDGET.get()


@contextlib.contextmanager
def memory_budget(max_memory: int | None = None, max_seconds: float | None = None):
    """Run a block with another budget (``None`` keeps the current value).

    Parameters
    ----------
    max_memory : int, optional
        Bytes.
    max_seconds : float, optional
        Seconds.

    Yields
    ------
    Budget
        The budget in force inside the block.

    Examples
    --------
    >>> with memory_budget(8 * 2**30):
    ...     current_budget().max_memory // 2**30
    8
    """
    old = _BUDGET.get()
    for name, value in (("max_memory", max_memory), ("max_seconds", max_seconds)):
        if value is not None and (not math.isfinite(value) or value <= 0):
            raise ValueError(f"{name} = {value!r}: the budget must be a finite number > 0")
    token = _BUDGET.set(Budget(int(max_memory) if max_memory is not None else old.max_memory,
                               float(max_seconds) if max_seconds is not None else old.max_seconds))
    try:
        yield _BUDGET.get()
    finally:
        _BUDGET.reset(token)


_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def parse_size(text: str, name: str = "size") -> int:
    """Bytes of a size such as ``"512M"``, ``"4G"`` or ``"1000000"``.

    Parameters
    ----------
    text : str
    name : str
        The option, for the message.

    Returns
    -------
    int

    Examples
    --------
    >>> parse_size("4G")
    4294967296
    """
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?)\s*([KMGT]?)i?B?\s*", str(text), re.IGNORECASE)
    if not m:
        raise ValueError(f"{name} {text!r}: need a size such as 512M, 4G or a number of bytes")
    value = float(m.group(1)) * _UNITS[m.group(2).upper()]
    if not math.isfinite(value) or value < 2**20:
        raise ValueError(f"{name} {text!r}: need at least 1M")
    return int(value)


def _text(nbytes: float) -> str:
    for unit, size in (("TB", 2**40), ("GB", 2**30), ("MB", 2**20), ("kB", 2**10)):
        if nbytes >= size:
            return f"{nbytes / size:.3g} {unit}"
    return f"{nbytes:.0f} B"


def _seconds(s: float) -> str:
    return f"{s:.3g} s" if s < 3600 else f"{s / 3600:.3g} h"


@dataclass(frozen=True)
class DesignSize:
    """The sizes a design's settings imply, computed without building anything.

    Parameters
    ----------
    n : int
        Plant order.
    M : int
        Prediction horizon in samples, (T_sc + T_ca) / h.
    basis : int
        RBF functions l (product of ``basis.points``).
    weights : int
        Regressor size p.
    state : int
        Loop-state entries (plant, controller, both delay lines), about 2n + n p + 2M.
    nodes : float
        Estimated expression nodes of the loop step.

    Examples
    --------
    >>> DesignSize(2, 100, 35, 70, 344, 8000.0).state
    344
    """

    n: int
    M: int
    basis: int
    weights: int
    state: int
    nodes: float


def design_size(design) -> DesignSize:
    """The sizes of ``design`` (from the settings alone).

    Parameters
    ----------
    design : Design

    Returns
    -------
    DesignSize

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> s = design_size(pendulum_design())
    >>> s.M, s.basis, s.weights
    (100, 35, 70)
    """
    n = design.n
    M = design.timing.M  # the prediction horizon T_sc/h + T_ca/h (2m for equal delays)
    basis = math.prod(int(p) for p in design.basis_settings.points)
    weights = basis if design.adaptation.learn == "f_only" else 2 * basis
    state = 2 * n + n * weights + 2 * M
    substeps = design.timing.rk4_substeps
    blocks = rollout_blocks(design)
    # each RK4 stage of the observer and of every rollout block evaluates the basis (about 12 nodes
    # per function and coordinate); the delay lines add a few nodes per sample; the observer n p
    nodes = 2000.0 + 12.0 * substeps * (blocks + 1) * basis * n + 4.0 * M + 4.0 * n * weights
    return DesignSize(n, M, basis, weights, state, nodes)


def _cause(design) -> str:
    return (f"timing.rk4_substeps = {design.timing.rk4_substeps}, (T_sc + T_ca)/h = {design.timing.M} samples, "
            f"basis.points = {list(design.basis_settings.points)}, predictor.block = {design.predictor.block}")


def code_estimate(design) -> SizeEstimate:
    """The cost of building the loop step's expression graph and generating (and compiling) its C.

    Parameters
    ----------
    design : Design

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> code_estimate(pendulum_design()).memory < 2**24
    True
    """
    size = design_size(design)
    return SizeEstimate("the controller's expression graph and its C code", size.nodes * BYTES_PER_NODE,
                        size.nodes * SECONDS_PER_NODE, _cause(design))


def simulation_estimate(design, t_final: float, runs: int = 1, with_states: int = 0) -> SizeEstimate:
    """The cost of holding ``runs`` simulated trajectories of ``t_final`` seconds.

    Parameters
    ----------
    design : Design
    t_final : float
        Horizon in seconds.
    runs : int
        Trajectories held at once (their diagnostics and saved fields).
    with_states : int
        How many of them also keep every loop state (a certificate's validation needs them).

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> simulation_estimate(pendulum_design(), 20.0, runs=6, with_states=1).memory < 2**27
    True
    """
    size = design_size(design)
    samples = float(t_final) / design.timing.h
    per_sample = runs * (2 * (6 * size.n + 10)) + with_states * size.state  # diagnostics, saved fields, states
    return SizeEstimate("the simulation", samples * per_sample * 8.0,
                        runs * samples * size.state * SECONDS_PER_SAMPLE_STATE,
                        f"t_final = {t_final:g} s at timing.h = {design.timing.h:g} s: {samples:.4g} samples, "
                        f"{runs} run(s), {with_states} with every state ({size.state} entries)")


def monte_carlo_estimate(design, runs: int, t_final: float, threads: int = 1) -> SizeEstimate:
    """The cost of a Monte Carlo of ``runs`` trajectories of ``t_final`` seconds.

    Parameters
    ----------
    design : Design
    runs : int
    t_final : float
    threads : int
        Runs in parallel (each holds one loop state and its work space).

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> monte_carlo_estimate(pendulum_design(), 1000, 20.0).seconds < 3600
    True
    """
    size = design_size(design)
    samples = float(t_final) / design.timing.h
    per_run = samples / 10 * 3 * 8.0  # what is kept of every run: 3 error envelopes, one value per 10 samples
    # what each thread holds while a batch of 50 runs goes through a call of 1000 samples
    per_thread = 50 * (1000 * (6 * size.n + 10) + 2 * size.state) * 8.0
    return SizeEstimate("the Monte Carlo", runs * per_run + threads * per_thread,
                        runs * samples * size.state * SECONDS_PER_SAMPLE_STATE / max(1, threads),
                        f"--mc {runs} runs of {samples:.4g} samples")


def check_estimate(estimate: SizeEstimate, budget: Budget | None = None) -> SizeEstimate:
    """``estimate`` when it fits the budget, else ``ValueError`` naming its cause, the estimate and the budget.

    Parameters
    ----------
    estimate : SizeEstimate
    budget : Budget, optional
        Default ``current_budget()``.

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> check_estimate(SizeEstimate("x", 2.0**40, 1.0, "--mc = 1e9"))
    Traceback (most recent call last):
    ...
    ValueError: --mc = 1e9: x would need about 1 TB of memory, more than the budget of 1 GB (raise it with --max-memory)
    """
    budget = budget or current_budget()
    if not math.isfinite(estimate.memory) or estimate.memory > budget.max_memory:
        raise ValueError(f"{estimate.cause}: {estimate.what} would need about {_text(estimate.memory)} of memory, "
                         f"more than the budget of {_text(budget.max_memory)} (raise it with --max-memory)")
    if not math.isfinite(estimate.seconds) or estimate.seconds > budget.max_seconds:
        raise ValueError(f"{estimate.cause}: {estimate.what} would take about {_seconds(estimate.seconds)}, more "
                         f"than the budget of {_seconds(budget.max_seconds)} (raise it with --max-time)")
    return estimate


def check_code(design, budget: Budget | None = None) -> SizeEstimate:
    """``check_estimate(code_estimate(design))``: call before building or generating a design's step.

    Parameters
    ----------
    design : Design
    budget : Budget, optional

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> check_code(pendulum_design()).what
    "the controller's expression graph and its C code"
    """
    return check_estimate(code_estimate(design), budget)


def check_simulation(design, t_final: float, runs: int = 1, with_states: int = 0,
                     budget: Budget | None = None) -> SizeEstimate:
    """``check_code`` and ``check_estimate(simulation_estimate(...))``: call before a simulation allocates.

    Parameters
    ----------
    design : Design
    t_final : float
    runs, with_states : int
        As in ``simulation_estimate``.
    budget : Budget, optional

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> check_simulation(pendulum_design(), 5000.0, with_states=1)
    Traceback (most recent call last):
    ...
    ValueError: t_final = 5000 s at timing.h = 0.001 s: 5e+06 samples, 1 run(s), 1 with every state (344 entries): the simulation would need about 14.5 GB of memory, more than the budget of 1 GB (raise it with --max-memory)
    """
    check_code(design, budget)
    return check_estimate(simulation_estimate(design, t_final, runs, with_states), budget)


def check_monte_carlo(design, runs: int, t_final: float, threads: int = 1,
                      budget: Budget | None = None) -> SizeEstimate:
    """``check_estimate(monte_carlo_estimate(...))``: call before a Monte Carlo allocates.

    Parameters
    ----------
    design : Design
    runs, threads : int
    t_final : float
    budget : Budget, optional

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> check_monte_carlo(pendulum_design(), 10**9, 20.0).memory
    Traceback (most recent call last):
    ...
    ValueError: --mc 1000000000 runs of 2e+04 samples: the Monte Carlo would need about 43.7 TB of memory, more than the budget of 1 GB (raise it with --max-memory)
    """
    return check_estimate(monte_carlo_estimate(design, runs, t_final, threads), budget)


def _saved_bytes(design, samples: float) -> float:
    """The bytes of one run's saved fields (``FIELDS_PER_SAMPLE_STATE`` n + ``FIELDS_PER_SAMPLE`` per sample)."""
    return samples * (FIELDS_PER_SAMPLE_STATE * design.n + FIELDS_PER_SAMPLE) * 8.0


def stream_estimate(design, t_final: float, runs: int = 1, with_states: int = 0) -> SizeEstimate:
    """The memory and time of ``runs`` trajectories of ``t_final`` seconds streamed to disk.

    What stays in memory: per run the time axis and the disturbance samples; for the validation run its
    Lyapunov function; while an error norm is computed, a few n-vectors per sample; and per call of the
    loop the states and diagnostics of ``STREAM_CHUNK`` samples. The saved fields go to disk (``check_disk``).

    Parameters
    ----------
    design : Design
    t_final : float
        Horizon in seconds.
    runs : int
        Trajectories of the report.
    with_states : int
        Runs whose loop states are evaluated (the validation run's Lyapunov function).

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> held = simulation_estimate(pendulum_design(), 600.0, runs=6, with_states=1)
    >>> streamed = stream_estimate(pendulum_design(), 600.0, runs=6, with_states=1)
    >>> held.memory > DEFAULT_MAX_MEMORY > 5 * streamed.memory
    True
    """
    size = design_size(design)
    samples = float(t_final) / design.timing.h
    per_sample = 2 * runs + with_states + 4 * size.n + 8  # t and d of every run, V, an error norm's temporaries
    chunk = STREAM_CHUNK * (2 * size.state + 2 * (6 * size.n + 10))  # one call's states and diagnostics, twice
    return SizeEstimate("the streamed simulation", (samples * per_sample + chunk) * 8.0,
                        runs * samples * size.state * SECONDS_PER_SAMPLE_STATE,
                        f"t_final = {t_final:g} s at timing.h = {design.timing.h:g} s: {samples:.4g} samples, "
                        f"{runs} run(s) streamed to disk")


def should_stream(design, t_final: float, runs: int = 1, with_states: int = 0,
                  budget: Budget | None = None) -> bool:
    """Whether ``runs`` trajectories of ``t_final`` seconds need more than a quarter of the memory budget.

    Parameters
    ----------
    design : Design
    t_final : float
    runs, with_states : int
        As in ``simulation_estimate``.
    budget : Budget, optional
        Default ``current_budget()``.

    Returns
    -------
    bool

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> should_stream(pendulum_design(), 20.0, 6, 1), should_stream(pendulum_design(), 600.0, 6, 1)
    (False, True)
    """
    budget = budget or current_budget()
    memory = simulation_estimate(design, t_final, runs, with_states).memory
    return not math.isfinite(memory) or memory > budget.max_memory / 4


def check_stream(design, t_final: float, runs: int = 1, with_states: int = 0,
                 budget: Budget | None = None) -> SizeEstimate:
    """``check_code`` and ``check_estimate(stream_estimate(...))``: call before a streamed simulation starts.

    Parameters
    ----------
    design : Design
    t_final : float
    runs, with_states : int
        As in ``stream_estimate``.
    budget : Budget, optional

    Returns
    -------
    SizeEstimate

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> check_stream(pendulum_design(), 600.0, 6, 1).what
    'the streamed simulation'
    """
    check_code(design, budget)
    return check_estimate(stream_estimate(design, t_final, runs, with_states), budget)


def check_disk(design, t_final: float, runs: int, directory) -> float:
    """The bytes ``runs`` streamed trajectories need in ``directory`` (their fields, then the npz written from
    them), or ``ValueError`` when the file system there has less free space.

    Parameters
    ----------
    design : Design
    t_final : float
    runs : int
    directory : str or Path
        Where the fields and the npz are written.

    Returns
    -------
    float
        The bytes needed.

    Examples
    --------
    >>> import tempfile
    >>> from ncskit.design import pendulum_design
    >>> check_disk(pendulum_design(), 20.0, 6, tempfile.gettempdir()) < 2**30
    True
    """
    import shutil

    samples = float(t_final) / design.timing.h
    need = 2.0 * runs * _saved_bytes(design, samples)  # the fields and an uncompressed npz of them
    free = shutil.disk_usage(directory).free
    if need > free:
        raise ValueError(f"t_final = {t_final:g} s: the streamed runs need about {_text(need)} on disk in "
                         f"{directory}, which has {_text(free)} free")
    return need
