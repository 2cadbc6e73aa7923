"""Monte Carlo over initial states and disturbances, through CasADi ``map`` with threads.

Each run r draws its plant initial state uniformly from the certified initial ball
``||x0 - x0_design|| <= scenario.initial_radius`` and its disturbance from the given profile
(default: the bounded band-limited random multisine with ``|d| <= b_d``) with its own seed
``SeedSequence(seed).spawn(runs)[r]``, so the whole ensemble is reproducible from ``seed``.

Work is done by ``loop_function(design, per_call).map(B, "thread", threads)`` (the compiled C loop of
``simulation.compiled``; with ``backend="vm"`` the mapaccum ``rollout_function``): B runs advance
``per_call`` samples (``chunk``, at most the horizon) per call, in parallel on ``threads`` native threads, with inputs and outputs in numpy
arrays through CasADi's buffer interface. A tqdm bar counts runs. Memory stays bounded: per batch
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

from ncskit.design.closed_loop import initial_loop_state
from ncskit.design.layout import diag_layout
from ncskit.verification.certificate import ERROR_RADII

from .networked import error_norms
from .scenario import Disturbance, sample_initial_states
from .validation import check_radius

__all__ = ["MonteCarloResult", "monte_carlo", "validate_monte_carlo", "MonteCarloRadius"]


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


def _run_function(design, per_call, backend):
    from .compiled import loop_function, rollout_function

    if backend == "compiled":
        return loop_function(design, per_call, with_states=False)
    if backend == "vm":
        return rollout_function(design, per_call, with_states=False)
    raise ValueError(f"backend = {backend!r}: must be 'compiled' or 'vm'")


def monte_carlo(design, runs: int, t_final: float | None = None, seed: int = 0, disturbance: Disturbance | None = None,
                x0_radius: float | None = None, threads: int = 2, batch: int = 50, chunk: int = 1000, stride: int = 10,
                progress: bool = True, backend: str = "compiled", processes: int = 1) -> MonteCarloResult:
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
        Native threads of CasADi's ``map(..., "thread", threads)``.
    batch : int
        Runs per mapped call.
    chunk : int
        Samples per call (a multiple of ``stride``).
    stride : int
        Window length of the stored envelopes, in samples.
    progress : bool
        tqdm bar on stderr.
    backend : {"compiled", "vm"}
        Compiled C loop, or the mapaccum on CasADi's VM.
    processes : int
        Forked worker processes, each simulating a contiguous block of runs with its own thread map.
        They also parallelise the numpy post-processing (envelopes, disturbance draws), which the
        thread map leaves serial. Every run keeps its initial state and seed: the result is the same
        for any number of processes and threads.

    Returns
    -------
    MonteCarloResult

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
    processes = int(processes)
    runs = int(runs)
    h, T, n, m = design.timing.h, design.timing.T, design.n, design.timing.m
    t_final = design.scenario.t_final if t_final is None else float(t_final)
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
    xd = design.reference.vector(t - T, n)[:n].T  # (N, n)
    W = -(-N // stride)
    job = _Job(design, N, per_call, total, stride, W, m, R, xd, disturbance, threads, batch, backend)
    bar = None
    if progress:
        from tqdm import tqdm

        procs = f"{processes} process" + ("es" if processes != 1 else "")
        bar = tqdm(total=runs, desc=f"monte carlo ({threads} threads, {procs})", unit="run",
                   file=sys.stderr)
    start = time.perf_counter()
    if processes == 1 or runs < 2:
        env, diverged = _run_block(job, x0s, seeds, bar)
    else:
        env, diverged = _run_in_processes(job, x0s, seeds, processes, bar)
    wall = time.perf_counter() - start
    if bar is not None:
        bar.close()
    return MonteCarloResult(design_hash=design.hash, t=np.arange(W) * stride * h, stride=stride, h=h, x0=x0s,
                            seeds=seeds, envelopes=env, diverged=diverged, wall_time=wall, threads=threads,
                            backend=backend, disturbance=disturbance.to_dict())


@dataclass(frozen=True)
class _Job:
    """What every block of runs shares (built once in the parent; inherited by forked workers)."""

    design: object
    N: int
    per_call: int
    total: int
    stride: int
    W: int
    m: int
    R: np.ndarray
    xd: np.ndarray
    disturbance: Disturbance
    threads: int
    batch: int
    backend: str


def _run_block(job: _Job, x0s: np.ndarray, seeds: np.ndarray, bar=None):
    """Simulate the runs with initial states ``x0s`` and disturbance seeds ``seeds``: windowed envelopes, divergence."""
    design, N, per_call, total, stride, W, m = job.design, job.N, job.per_call, job.total, job.stride, job.W, job.m
    R, xd, disturbance, threads, batch = job.R, job.xd, job.disturbance, job.threads, job.batch
    n = design.n
    t = design.timing.sample_times(N * design.timing.h)
    lay = diag_layout(n)
    # the diagnostics' x, xi_hat and x_p, gathered in one copy per chunk
    fields = np.concatenate([np.arange(lay.size)[lay.slice(name)] for name in ("x", "xi_hat", "x_p")])
    runs = len(seeds)
    env = {name: np.full((runs, W), np.nan) for name in ERROR_RADII}
    diverged = np.zeros(runs, dtype=bool)
    base = _run_function(design, per_call, job.backend)
    size, n_ref, n_diag = base.size1_in(0), base.size1_in(1), base.size1_out(1)
    mapped = {}
    for b0 in range(0, runs, batch):
        B = min(batch, runs - b0)
        if B not in mapped:
            # the reference (input 1) is the same for every run: passed once, repeated inside CasADi
            par = base.map(B, "thread", threads)
            S_sym = ca.MX.sym("state0", size, B)
            R_sym = ca.MX.sym("R", n_ref, per_call)
            D_sym = ca.MX.sym("D", 1, B * per_call)
            mapped[B] = ca.Function(f"mc_{B}", [S_sym, R_sym, D_sym], par(S_sym, ca.repmat(R_sym, 1, B), D_sym))
        # CasADi's buffer interface: inputs and outputs live in these numpy arrays (column-major,
        # run j's columns side by side), so no conversion to and from DM per call
        buf, evaluate = mapped[B].buffer()
        S_in = np.concatenate([initial_loop_state(design, x0s[b0 + j]) for j in range(B)])
        S_out = np.empty(size * B)
        R_in = np.empty(n_ref * per_call)
        D_in = np.empty(per_call * B)
        G_out = np.empty(n_diag * per_call * B)
        buf.set_arg(0, memoryview(S_in))
        buf.set_arg(1, memoryview(R_in))
        buf.set_arg(2, memoryview(D_in))
        buf.set_res(0, memoryview(S_out))
        buf.set_res(1, memoryview(G_out))
        D = np.zeros((B, total))
        for j in range(B):
            D[j, :N] = disturbance.samples(t, int(seeds[b0 + j]))
        XX = np.empty((B, total, 3 * n))
        G = G_out.reshape(B, per_call, n_diag)
        for k in range(0, total, per_call):
            R_in[:] = R[:, k:k + per_call].T.ravel()
            D_in[:] = D[:, k:k + per_call].ravel()
            evaluate()
            if buf.ret():
                raise RuntimeError(f"monte_carlo: the loop evaluation failed (status {buf.ret()})")
            XX[:, k:k + per_call] = G[:, :, fields]
            S_in[:] = S_out
            if bar is not None:
                bar.update(B * per_call / total)
        X, XI, XP = XX[:, :N, :n], XX[:, :N, n:2 * n], XX[:, :N, 2 * n:]
        bad = ~np.all(np.isfinite(X), axis=(1, 2))
        diverged[b0:b0 + B] = bad
        # NaN where an error is undefined, inf where the run diverged (error_norms)
        obs = np.full((B, N), np.nan)
        obs[:, m:] = error_norms(X[:, : N - m] - XI[:, m:])
        pred = np.full((B, N), np.nan)
        pred[:, : N - m] = error_norms(X[:, m:] - XP[:, : N - m])
        track = error_norms(X - xd[None])
        for name, e in (("observer", obs), ("prediction", pred), ("tracking", track)):
            env[name][b0:b0 + B] = _window_max(e, stride, W)
    return env, diverged


_FORKED: dict = {}


def _block_worker(index: int):
    job, blocks = _FORKED["job"], _FORKED["blocks"]
    x0s, seeds = blocks[index]
    return index, _run_block(job, x0s, seeds)


def _run_in_processes(job: _Job, x0s, seeds, processes: int, bar=None):
    """The same blocks in ``processes`` forked workers (each with its own thread map).

    Each run keeps its own initial state and seed, so the result equals the serial one run for run.
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    # compile or load once in the parent, so that the workers find the library in the cache
    _run_function(job.design, job.per_call, job.backend)
    parts = np.array_split(np.arange(len(seeds)), min(processes, len(seeds)))
    _FORKED["job"] = job
    _FORKED["blocks"] = [(x0s[p], seeds[p]) for p in parts]
    env = {name: np.full((len(seeds), job.W), np.nan) for name in ERROR_RADII}
    diverged = np.zeros(len(seeds), dtype=bool)
    try:
        with ProcessPoolExecutor(max_workers=len(parts), mp_context=mp.get_context("fork")) as pool:
            for index, (e, dv) in pool.map(_block_worker, range(len(parts))):
                rows = parts[index]
                for name in ERROR_RADII:
                    env[name][rows] = e[name]
                diverged[rows] = dv
                if bar is not None:
                    bar.update(len(rows))
    finally:
        _FORKED.clear()
    return env, diverged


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
