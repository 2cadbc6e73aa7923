"""Monte Carlo over initial states and disturbances: batches of runs in lockstep, as tasks of an ``Engine``.

Each run r draws its plant initial state uniformly from the certified initial ball
``||x0 - x0_design|| <= scenario.initial_radius`` and its disturbance from the given profile
(default: the bounded band-limited random multisine with ``|d| <= b_d``) with its own seed
``SeedSequence(seed).spawn(runs)[r]``, so the whole ensemble is reproducible from ``seed``.

The runs are cut into tasks of ``batch`` runs, which an ``Engine`` evaluates (this process, forked
local processes, or a Dask cluster: ``client=``). A task advances its runs ``per_call`` samples
(``chunk``, at most the horizon) per call through ``simulation.compiled.BatchedLoop``, which steps
``BATCH_LANES`` runs in lockstep per thread (with ``backend="vm"``: the mapaccum
``rollout_function`` mapped with CasADi threads). Each run keeps its initial state and seed, and the
batched loop computes every run exactly as the serial loop does, so the ensemble does not depend on
the engine, the threads or the batch. A tqdm bar counts tasks. Memory stays bounded: per task
the three certified error norms are computed at full resolution and kept only as their maximum
over windows of ``stride`` samples (an envelope that never under-reports an error: a diverged,
non-finite sample counts as inf).
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ncskit.design.budget import check_monte_carlo
from ncskit.design.closed_loop import initial_loop_state
from ncskit.design.layout import diag_layout
from ncskit.verification.certificate import ERROR_RADII

from .engine import Engine
from .networked import error_norms
from .scenario import Disturbance, sample_initial_states
from .validation import check_radius

__all__ = ["MonteCarloResult", "monte_carlo", "validate_monte_carlo", "MonteCarloRadius", "network_seed"]


@dataclass(frozen=True)
class MonteCarloResult:
    """Windowed error envelopes of every run.

    ``t[w]`` is the start time of window w (``stride`` samples). ``envelopes[name][r, w]`` is the
    maximum of error ``name`` (observer, prediction, tracking) of run r over window w (NaN where
    the error is undefined, inf once the run diverged).

    Parameters
    ----------
    design_hash : str
        ``Design.hash`` of the simulated design.
    t : (W,) array
        Start time of every window.
    stride : int
        Window length in samples.
    h : float
        Sampling period.
    x0 : (runs, n) array
        Initial plant state of every run.
    seeds : (runs,) array
        Disturbance seed of every run.
    envelopes : dict
        Error name -> (runs, W) window maxima.
    diverged : (runs,) bool array
        Runs whose state went non-finite.
    wall_time : float
        Seconds the simulation took.
    threads : int
        Threads of the map.
    backend : str
        ``"compiled"`` or ``"vm"``.
    disturbance : dict
        The profile (``Disturbance.to_dict``).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> mc = monte_carlo(pendulum_design(), 2, t_final=0.1, backend="vm", progress=False)
    >>> mc.runs, mc.envelope("tracking").shape
    (2, (10,))
    """

    design_hash: str
    t: np.ndarray
    stride: int
    h: float
    x0: np.ndarray
    seeds: np.ndarray
    envelopes: dict
    diverged: np.ndarray
    wall_time: float
    threads: int
    backend: str
    disturbance: dict

    @property
    def runs(self) -> int:
        """Number of runs."""
        return int(self.x0.shape[0])

    def envelope(self, name: str) -> np.ndarray:
        """The ensemble envelope of one error: the maximum over runs of the window maxima.

        Parameters
        ----------
        name : str
            ``"observer"``, ``"prediction"`` or ``"tracking"``.

        Returns
        -------
        (W,) array
            NaN where no run defines the error.
        """
        env = self.envelopes[name]
        out = np.full(env.shape[1], np.nan)
        ok = ~np.all(np.isnan(env), axis=0)
        out[ok] = np.nanmax(env[:, ok], axis=0)
        return out


def monte_carlo(design, runs: int, t_final: float | None = None, seed: int = 0, disturbance: Disturbance | None = None,
                x0_radius: float | None = None, threads: int = 2, batch: int = 50, chunk: int = 1000, stride: int = 10,
                progress: bool = True, backend: str = "compiled", processes: int = 1, client=None,
                engine: Engine | None = None) -> MonteCarloResult:
    """Simulate ``runs`` trajectories with random initial states and disturbances.

    Parameters
    ----------
    design : Design
    runs : int
        Number of runs (>= 1).
    t_final : float, optional
        Horizon (default ``design.scenario.t_final``).
    seed : int
        Seed of the initial states and of every run's disturbance.
    disturbance : Disturbance, optional
        Profile (its random draws use each run's seed); default random band-limited, amplitude b_d,
        cut-off 5 rad/s.
    x0_radius : float, optional
        Radius of the initial ball (default ``design.scenario.initial_radius``).
    threads : int
        Threads per task: the compiled backend splits each batch of runs over this many threads
        (each calling the batched C loop), the VM backend passes it to CasADi's
        ``map(..., "thread", threads)``.
    batch : int
        Runs per task (each task simulates them together, ``chunk`` samples per call).
    chunk : int
        Samples per call (a multiple of ``stride``).
    stride : int
        Window length of the stored envelopes, in samples.
    progress : bool
        tqdm bar on stderr.
    backend : {"compiled", "vm"}
        Batched compiled C loop (``BatchedLoop``), or the mapaccum on CasADi's VM.
    processes : int
        Forked local worker processes (``Engine(workers=processes)``), when neither ``client`` nor
        ``engine`` is given. They also parallelise the numpy post-processing (envelopes,
        disturbance draws).
    client : distributed.Client, optional
        Run the tasks on this Dask cluster (``Engine(client=client)``). Each worker rebuilds the
        design from its TOML text and compiles or loads the loop library from its own cache.
    engine : Engine, optional
        Where the tasks run (overrides ``processes`` and ``client``).

    Returns
    -------
    MonteCarloResult
        Every run keeps its initial state and seed, and the batched loop computes each run as the
        serial loop does: the result is the same, run for run and bit for bit, for any engine,
        ``threads``, ``processes`` and ``batch``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> mc = monte_carlo(pendulum_design(), 3, t_final=0.2, seed=5, backend="vm", progress=False)
    >>> mc.x0.shape, bool(mc.diverged.any())
    ((3, 2), False)
    """
    if int(runs) != runs or runs < 1:
        raise ValueError(f"runs = {runs!r}: need an integer >= 1")
    if chunk % stride:
        raise ValueError(f"chunk = {chunk} must be a multiple of stride = {stride}")
    if int(processes) != processes or processes < 1:
        raise ValueError(f"processes = {processes!r}: need an integer >= 1")
    if int(batch) != batch or batch < 1:
        raise ValueError(f"batch = {batch!r}: need an integer >= 1")
    if int(threads) != threads or threads < 1:
        raise ValueError(f"threads = {threads!r}: need an integer >= 1")
    if backend not in ("compiled", "vm"):
        raise ValueError(f"backend = {backend!r}: must be 'compiled' or 'vm'")
    if engine is None:
        engine = Engine(client=client) if client is not None else Engine(workers=int(processes))
    runs, batch = int(runs), int(batch)
    h, n = design.timing.h, design.n
    t_final = design.scenario.t_final if t_final is None else float(t_final)
    # refuse a campaign that does not fit the memory and time budget before anything is allocated
    check_monte_carlo(design, runs, t_final, int(threads) * int(processes))
    t = design.timing.sample_times(t_final)
    N = t.size
    disturbance = Disturbance("random", design.plant.b_d, 5.0) if disturbance is None else disturbance
    if disturbance.amplitude > design.plant.b_d * (1 + 1e-12):
        raise ValueError(f"monte_carlo: disturbance amplitude {disturbance.amplitude:g} exceeds b_d = {design.plant.b_d:g}")
    children = np.random.SeedSequence(seed).spawn(runs + 1)
    x0s = sample_initial_states(design, runs, x0_radius, seed=int(children[0].generate_state(1)[0]))
    seeds = np.array([int(c.generate_state(1)[0]) for c in children[1:]], dtype=np.int64)
    per_call = min(chunk, -(-N // stride) * stride)
    total = -(-N // per_call) * per_call
    R = np.zeros((n + 1, total))
    R[:, :N] = design.reference.vector(t, n)
    xd = design.reference.vector(t - design.timing.actuator_delay, n)[:n].T  # (N, n)
    W = -(-N // stride)
    network = None
    if design.network is not None:
        from .network import NetworkModel

        network = NetworkModel.from_design(design)
    job = _Job(design, N, per_call, total, stride, W, design.timing.m_sc, design.timing.m_ca, R, xd, disturbance,
               int(threads), backend, network)
    if engine.client is None and (engine.workers > 1 and not engine.threads):
        # compile or load once here, so that forked workers inherit the loaded library
        if network is None:
            _loop_of(job)
        elif backend == "compiled":
            from .networked import _rollout

            _rollout(design, 1, "compiled", False, False, True)
    blocks = [(x0s[b0:b0 + batch], seeds[b0:b0 + batch]) for b0 in range(0, runs, batch)]
    start = time.perf_counter()
    parts = engine.map(_run_block, blocks, shared=job, desc=f"monte carlo ({batch} runs per task)",
                       progress=progress, unit="task")
    wall = time.perf_counter() - start
    env = {name: np.concatenate([p[0][name] for p in parts]) for name in ERROR_RADII}
    diverged = np.concatenate([p[1] for p in parts])
    return MonteCarloResult(design_hash=design.hash, t=np.arange(W) * stride * h, stride=stride, h=h, x0=x0s,
                            seeds=seeds, envelopes=env, diverged=diverged, wall_time=wall, threads=int(threads),
                            backend=backend, disturbance=disturbance.to_dict())


@dataclass(frozen=True)
class _Job:
    """What every block of runs shares (sent once per worker).

    It pickles the design as its TOML text (a design holds CasADi callables that do not pickle);
    a worker rebuilds it once per design hash.
    """

    design: object
    N: int
    per_call: int
    total: int
    stride: int
    W: int
    m_sc: int
    m_ca: int
    R: np.ndarray
    xd: np.ndarray
    disturbance: Disturbance
    threads: int
    backend: str
    network: object = None

    def __getstate__(self):
        state = {f: getattr(self, f) for f in self.__dataclass_fields__}
        state["design"] = (self.design.hash, self.design.to_toml())
        return state

    def __setstate__(self, state):
        key, text = state["design"]
        state = dict(state, design=_design_from_toml(key, text))
        for name, value in state.items():
            object.__setattr__(self, name, value)


_DESIGNS: dict = {}


def _design_from_toml(key: str, text: str):
    """The design of a pickled job, built once per process and design hash."""
    if key not in _DESIGNS:
        from ncskit.design import Design

        design = Design.from_toml(text, source="monte carlo task")
        if design.hash != key:
            raise RuntimeError(f"monte carlo task: the design rebuilt from TOML has hash {design.hash[:12]}, "
                               f"not {key[:12]}")
        _DESIGNS[key] = design
    return _DESIGNS[key]


_LOOPS: dict = {}


def _loop_of(job: _Job):
    """The batched compiled loop (compiled backend) or the loop Function (VM), once per process and design."""
    key = (job.design.hash, job.backend, job.per_call)
    if key not in _LOOPS:
        if job.backend == "compiled":
            from .compiled import BatchedLoop

            try:
                _LOOPS[key] = BatchedLoop(job.design)
            except ValueError as exc:
                if "lane_step_source" not in str(exc):
                    raise
                _LOOPS[key] = _SerialLoops(job.design)  # a step without a lane-wise form: one run at a time
        else:
            from .compiled import rollout_function

            _LOOPS[key] = rollout_function(job.design, job.per_call, with_states=False)
    return _LOOPS[key]


class _SerialLoops:
    """``BatchedLoop.run`` for a step that has no lane-wise form: the serial compiled loop, run after run."""

    def __init__(self, design):
        from .compiled import compiled_loop

        self.loop = compiled_loop(design)
        self.size = self.loop.size

    def run(self, states0, R, D):
        parts = [self.loop.run(s, R, d) for s, d in zip(states0, D)]
        return np.stack([p[0][:, 0] for p in parts]), np.stack([p[1].T for p in parts])


def _batched_advance(job: _Job, B: int):
    """``advance(S, R, D) -> (S_next (B, size), G (B, per_call, n_diag))`` through the batched C loop.

    With ``job.threads`` > 1 the runs are split into contiguous slices advanced on threads (the
    ctypes call releases the GIL); each run's result does not depend on the split.
    """
    loop = _loop_of(job)
    slices = [s for s in np.array_split(np.arange(B), min(job.threads, B)) if s.size]
    if len(slices) == 1:
        return loop.size, loop.run
    pool = _thread_pool(len(slices))

    def advance(S, R, D):
        parts = list(pool.map(lambda s: loop.run(S[s[0]:s[-1] + 1], R, D[s[0]:s[-1] + 1]), slices))
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    return loop.size, advance


_POOLS: dict = {}


def _thread_pool(threads: int):
    """One pool of ``threads`` threads per process, reused by every task.

    Keyed by process id too: a forked worker inherits the parent's pools but not their threads.
    """
    import os

    key = (os.getpid(), threads)
    if key not in _POOLS:
        from concurrent.futures import ThreadPoolExecutor

        _POOLS[key] = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="ncskit-mc")
    return _POOLS[key]


def _mapped_advance(job: _Job, B: int):
    """The same through ``rollout_function(...).map(B, "thread", threads)`` on CasADi's VM."""
    base = _loop_of(job)
    size, n_ref, n_diag, per_call = base.size1_in(0), base.size1_in(1), base.size1_out(1), job.per_call
    par = base.map(B, "thread", job.threads)
    S_sym = ca.MX.sym("state0", size, B)
    R_sym = ca.MX.sym("R", n_ref, per_call)
    D_sym = ca.MX.sym("D", 1, B * per_call)
    # the reference (input 1) is the same for every run: passed once, repeated inside CasADi
    mapped = ca.Function(f"mc_{B}", [S_sym, R_sym, D_sym], par(S_sym, ca.repmat(R_sym, 1, B), D_sym))

    def advance(S, R, D):
        S_next, G = mapped(S.T, R, D.reshape(1, -1))
        return np.asarray(S_next).T.copy(), np.asarray(G).T.reshape(B, per_call, n_diag)

    return size, advance


def network_seed(seed: int) -> int:
    """The seed of a run's network realisation, drawn from the run's own seed (apart from its disturbance's).

    Parameters
    ----------
    seed : int
        The run's seed (``MonteCarloResult.seeds``).

    Returns
    -------
    int

    Examples
    --------
    >>> network_seed(7) == network_seed(7) != network_seed(8)
    True
    """
    return int(np.random.SeedSequence([int(seed), 1]).generate_state(1)[0])


def _network_block(job: _Job, x0s, seeds):
    """The runs of a design with a ``[network]`` table, one by one through ``simulate``: each run draws its own
    realisation (``network_seed``), so the runs cannot share one reference row as the batched loop does."""
    from .networked import simulate

    design, N, n = job.design, job.N, job.design.n
    t = design.timing.sample_times(N * design.timing.h)
    B = len(seeds)
    X, XI, XP = (np.empty((B, N, n)) for _ in range(3))
    backend = "compiled" if job.backend == "compiled" else "vm"
    for j in range(B):
        traj = simulate(design, N * design.timing.h, x0=x0s[j], disturbance=job.disturbance.samples(t, int(seeds[j])),
                        network=job.network.realise(N, network_seed(int(seeds[j]))), backend=backend)
        X[j], XI[j], XP[j] = traj.x, traj.xi_hat, traj.x_p
    return _envelopes(job, X, XI, XP)


def _envelopes(job: _Job, X, XI, XP):
    """The windowed envelopes of the three errors and the divergence flags of runs X, XI, XP (B x N x n)."""
    N, m_sc, m_ca = job.N, job.m_sc, job.m_ca
    diverged = ~np.all(np.isfinite(X), axis=(1, 2))
    # NaN where an error is undefined, inf where the run diverged (error_norms)
    B = X.shape[0]
    obs = np.full((B, N), np.nan)
    obs[:, m_sc:] = error_norms(X[:, : N - m_sc] - XI[:, m_sc:])
    pred = np.full((B, N), np.nan)
    pred[:, : N - m_ca] = error_norms(X[:, m_ca:] - XP[:, : N - m_ca])
    track = error_norms(X - job.xd[None])
    env = {name: _window_max(e, job.stride, job.W) for name, e in (("observer", obs), ("prediction", pred),
                                                                    ("tracking", track))}
    return env, diverged


def _run_block(job: _Job, block):
    """Simulate the runs of ``block = (x0s, seeds)``: their windowed envelopes and divergence flags."""
    x0s, seeds = block
    if job.network is not None:
        return _network_block(job, x0s, seeds)
    design, N, per_call, total = job.design, job.N, job.per_call, job.total
    R, disturbance = job.R, job.disturbance
    n = design.n
    t = design.timing.sample_times(N * design.timing.h)
    lay = diag_layout(n)
    # the diagnostics' x, xi_hat and x_p, gathered in one copy per chunk
    fields = np.concatenate([np.arange(lay.size)[lay.slice(name)] for name in ("x", "xi_hat", "x_p")])
    B = len(seeds)
    size, advance = (_batched_advance if job.backend == "compiled" else _mapped_advance)(job, B)
    S = np.stack([initial_loop_state(design, x0s[j]) for j in range(B)])
    D = np.zeros((B, total))
    for j in range(B):
        D[j, :N] = disturbance.samples(t, int(seeds[j]))
    XX = np.empty((B, total, 3 * n))
    for k in range(0, total, per_call):
        S, G = advance(S, R[:, k:k + per_call], D[:, k:k + per_call])
        XX[:, k:k + per_call] = G[:, :, fields]
    return _envelopes(job, XX[:, :N, :n], XX[:, :N, n:2 * n], XX[:, :N, 2 * n:])


def _window_max(e: np.ndarray, stride: int, W: int) -> np.ndarray:
    B, N = e.shape
    pad = np.full((B, W * stride), np.nan)
    pad[:, :N] = e
    blocks = pad.reshape(B, W, stride)
    out = np.full((B, W), np.nan)
    ok = ~np.all(np.isnan(blocks), axis=2)
    with np.errstate(invalid="ignore"):
        out[ok] = np.nanmax(blocks[ok], axis=1)
    return out


@dataclass(frozen=True)
class MonteCarloRadius:
    """One certified radius over the ensemble (``validate_monte_carlo``).

    Parameters
    ----------
    name : str
        The radius (``"observer"``, ``"prediction"``, ``"tracking"``).
    radius : float
        Its certified value (may be inf).
    runs : int
        Runs checked.
    runs_violating : int
        Runs that never entered the ball or left it again.
    worst_entry_time : float or None
        The latest entry time over the runs (None: some run never entered).
    worst_ultimate_bound : float
        The largest empirical ultimate bound over the runs.
    conservatism : float
        radius / worst_ultimate_bound.

    Examples
    --------
    >>> MonteCarloRadius("tracking", 0.4, 10, 0, 1.5, 0.01, 40.0).line().split(",")[0]
    'tracking   radius 0.4'
    """

    name: str
    radius: float
    runs: int
    runs_violating: int
    worst_entry_time: float | None
    worst_ultimate_bound: float
    conservatism: float

    def line(self) -> str:
        """One line with the figures and the verdict.

        Returns
        -------
        str
        """
        ratio = "n/a (radius inf)" if not math.isfinite(self.radius) else f"{self.conservatism:.4g}"
        entry = "never (some run)" if self.worst_entry_time is None else f"{self.worst_entry_time:.4g} s"
        verdict = ("vacuous" if not math.isfinite(self.radius) else
                   ("holds on every run" if self.runs_violating == 0 else f"VIOLATED on {self.runs_violating} runs"))
        return (f"{self.name:10s} radius {self.radius:.4g}, worst empirical ultimate bound over {self.runs} runs "
                f"{self.worst_ultimate_bound:.4g}, conservatism ratio certified/empirical = {ratio}, latest entry "
                f"{entry}: {verdict}")

    def to_dict(self) -> dict:
        """The fields by name.

        Returns
        -------
        dict
        """
        return dict(self.__dict__)


def validate_monte_carlo(mc: MonteCarloResult, certificate, t_ultimate: float | None = None) -> dict:
    """Per certified radius: runs that never enter or leave the ball, worst bound, conservatism.

    Uses the windowed envelopes (entry times at window resolution ``stride * h``). The empirical
    ultimate bound is taken over windows starting at ``t_ultimate`` (default half the horizon).

    Parameters
    ----------
    mc : MonteCarloResult
    certificate : Certificate
        Anything with ``design_hash`` and ``radii`` (the same design as ``mc``).
    t_ultimate : float, optional
        Start of the windows of the empirical ultimate bound.

    Returns
    -------
    dict
        Radius name -> MonteCarloRadius.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> mc = monte_carlo(d, 2, t_final=0.2, backend="vm", progress=False)
    >>> cert = SimpleNamespace(design_hash=d.hash, radii={"observer": 1.0, "prediction": 1.0, "tracking": 1.0})
    >>> validate_monte_carlo(mc, cert)["tracking"].runs_violating
    0
    """
    if certificate.design_hash != mc.design_hash:
        raise ValueError("validate_monte_carlo: certificate is for another design (hash differs)")
    if t_ultimate is None:
        t_ultimate = mc.t.size * mc.stride * mc.h / 2  # half the horizon, as for single runs
    out = {}
    for name in ERROR_RADII:
        r = float(certificate.radii[name])
        checks = [check_radius(name, mc.t, mc.envelopes[name][i], r, t_ultimate) for i in range(mc.runs)]
        worst = max(c.ultimate_bound for c in checks)
        entries = [c.entry_time for c in checks]
        latest = None if any(e is None for e in entries) else max(entries)
        ratio = math.inf if (not math.isfinite(r) or worst == 0) else r / worst
        out[name] = MonteCarloRadius(name=name, radius=r, runs=mc.runs, runs_violating=sum(c.violated for c in checks),
                                     worst_entry_time=latest, worst_ultimate_bound=worst, conservatism=ratio)
    return out
