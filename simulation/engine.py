"""One way to evaluate many independent tasks: in this process, in local processes or threads, or on Dask.

``Engine(...).map(fn, items)`` calls ``fn`` on every item and returns the results in the order of
the items, with a tqdm bar that counts finished tasks. Where the tasks run is the engine's only
choice, never what they compute:

- ``Engine()``: one after the other in this process;
- ``Engine(workers=4)``: forked local worker processes (``threads=True``: threads, for tasks that
  release the GIL, such as ctypes calls into compiled code);
- ``Engine(client=distributed.Client(...))``: the workers of a Dask cluster (a
  ``distributed.LocalCluster`` or a real one, ``Client("tcp://host:8786")``).

A ``shared`` object that every task needs (a design, a reference trajectory) is sent once: forked
workers inherit it, a Dask cluster receives it scattered to every worker. With ``seed`` each task
also receives its own integer seed, ``SeedSequence(seed).spawn(len(items))[i]``, so that seeded
results do not depend on where or in which order the tasks run. ``fn`` must be importable by
name on the workers (a module-level function), and items, ``shared`` and results must pickle.

The module imports nothing of ncskit, so any layer can use it.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

__all__ = ["Engine", "task_seeds"]

_NOTHING = object()


def task_seeds(seed: int, count: int) -> list[int]:
    """The integer seed of every task: the first word of ``SeedSequence(seed).spawn(count)[i]``.

    Parameters
    ----------
    seed : int
        Seed of the whole map.
    count : int
        Number of tasks.

    Returns
    -------
    list of int
        One seed per task, the same for the same ``seed`` whatever runs the tasks.

    Examples
    --------
    >>> task_seeds(7, 3) == task_seeds(7, 3), len(set(task_seeds(7, 3)))
    (True, 3)
    """
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(count)]


@dataclass(frozen=True)
class Engine:
    """Where independent tasks run: this process, local processes or threads, or a Dask cluster.

    Parameters
    ----------
    workers : int
        Local workers (1: this process, one task after the other). Ignored with a ``client``.
    threads : bool
        Local workers are threads instead of forked processes.
    client : distributed.Client, optional
        Run the tasks on this Dask cluster.
    progress : bool
        tqdm bar on stderr.

    Raises
    ------
    ValueError
        When ``workers`` is not an integer >= 1.

    Examples
    --------
    >>> Engine(workers=2).map(abs, [-3, 1, -2], progress=False)
    [3, 1, 2]
    """

    workers: int = 1
    threads: bool = False
    client: Any = None
    progress: bool = True

    def __post_init__(self):
        if isinstance(self.workers, bool) or int(self.workers) != self.workers or self.workers < 1:
            raise ValueError(f"workers = {self.workers!r}: need an integer >= 1")

    def describe(self) -> str:
        """Where the tasks run, in a few words.

        Returns
        -------
        str

        Examples
        --------
        >>> Engine(workers=2).describe()
        '2 local processes'
        """
        if self.client is not None:
            workers = len(self.client.scheduler_info().get("workers", {}))
            return f"Dask cluster {self.client.scheduler.address} ({workers} workers)"
        if self.workers == 1:
            return "this process"
        return f"{self.workers} local {'threads' if self.threads else 'processes'}"

    def map(self, fn: Callable, items: Sequence, shared: Any = _NOTHING, seed: int | None = None,
            desc: str = "tasks", progress: bool | None = None, unit: str = "task") -> list:
        """``fn`` on every item, results in the order of ``items``.

        Parameters
        ----------
        fn : callable
            Called as ``fn(item)``, ``fn(shared, item)`` when ``shared`` is given, with the task's
            seed as last argument when ``seed`` is given.
        items : sequence
            One task per item.
        shared : object, optional
            Passed to every task; sent once per worker.
        seed : int, optional
            Give each task its own seed (``task_seeds(seed, len(items))``).
        desc, unit : str
            Label and unit of the progress bar.
        progress : bool, optional
            Override the engine's ``progress``.

        Returns
        -------
        list
            ``fn``'s results, ``result[i]`` for ``items[i]``.

        Examples
        --------
        >>> def draw(item, seed):
        ...     return item, np.random.default_rng(seed).integers(100)
        >>> first = Engine().map(draw, ["a", "b"], seed=1, progress=False)
        >>> first == Engine(workers=2, threads=True).map(draw, ["a", "b"], seed=1, progress=False)
        True
        """
        items = list(items)
        calls = [((() if shared is _NOTHING else (shared,)) + (item,)) for item in items]
        if seed is not None:
            calls = [args + (s,) for args, s in zip(calls, task_seeds(seed, len(items)))]
        show = self.progress if progress is None else progress
        bar = None
        if show:
            from tqdm import tqdm

            bar = tqdm(total=len(calls), desc=f"{desc} ({self.describe()})", unit=unit, file=sys.stderr)
        try:
            if not calls:
                return []
            if self.client is not None:
                return self._dask(fn, calls, shared is not _NOTHING, bar)
            if self.workers == 1 or len(calls) == 1:
                out = []
                for args in calls:
                    out.append(fn(*args))
                    _tick(bar)
                return out
            return self._local(fn, calls, bar)
        finally:
            if bar is not None:
                bar.close()

    def _local(self, fn, calls, bar):
        from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed

        if self.threads:
            pool = ThreadPoolExecutor(max_workers=self.workers)
            submit = lambda i: pool.submit(fn, *calls[i])  # noqa: E731
        else:
            import multiprocessing as mp

            # forked workers inherit the calls (and the shared object in them): only indices and results travel
            _FORKED["fn"], _FORKED["calls"] = fn, calls
            pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=mp.get_context("fork"))
            submit = lambda i: pool.submit(_forked_call, i)  # noqa: E731
        try:
            with pool:
                futures = {submit(i): i for i in range(len(calls))}
                out = [None] * len(calls)
                for fut in as_completed(futures):
                    out[futures[fut]] = fut.result()
                    _tick(bar)
                return out
        finally:
            _FORKED.clear()

    def _dask(self, fn, calls, has_shared, bar):
        from distributed import as_completed

        client = self.client
        if has_shared:
            shared = client.scatter(calls[0][0], broadcast=True, hash=False)
            calls = [(shared,) + args[1:] for args in calls]
        futures = [client.submit(fn, *args, pure=False) for args in calls]
        index = {f.key: i for i, f in enumerate(futures)}
        out = [None] * len(futures)
        try:
            for fut in as_completed(futures):
                out[index[fut.key]] = fut.result()
                _tick(bar)
        except BaseException:
            client.cancel(futures)
            raise
        return out


_FORKED: dict = {}


def _forked_call(i: int):
    return _FORKED["fn"](*_FORKED["calls"][i])


def _tick(bar):
    if bar is not None:
        bar.update(1)
