"""Dask benchmark (not a test): Monte Carlo throughput on a distributed.LocalCluster of 1 and 2 workers, and the
per-task overhead of the engine on Dask, with the local engine measured in the same run.

For each worker count: a LocalCluster (processes, one thread per worker), a warm-up Monte Carlo (each worker
builds the design from its TOML text and loads the batched loop from the compiled cache), then ``--runs`` runs
of the 20 s pendulum benchmark in tasks of ``--batch`` runs; throughput in runs per second. The same ensemble
is run locally in this process (1 worker) and in 2 forked processes, and the results are compared run for run.
The per-task overhead is the wall time of ``Engine(client).map`` over ``--tasks`` tasks that do nothing, per
task (scheduler round trips, pickling, the bar), against the same map in 2 local processes.

Usage: ``.venv/bin/python bench/cluster.py [--runs 200] [--batch 25] [--tasks 400] [--record]``
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ncskit.design import pendulum_design
from ncskit.simulation.engine import Engine
from ncskit.simulation.monte_carlo import monte_carlo


def _nothing(item):
    return item


def _same(a, b) -> bool:
    return all(np.array_equal(a.envelopes[k], b.envelopes[k], equal_nan=True) for k in a.envelopes)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--batch", type=int, default=25, help="runs per task")
    ap.add_argument("--tasks", type=int, default=400, help="empty tasks of the overhead measurement")
    ap.add_argument("--t-final", type=float, default=20.0)
    ap.add_argument("--record", action="store_true", help="append the figures to bench/RESULTS.md")
    args = ap.parse_args(argv)
    from distributed import Client, LocalCluster

    design = pendulum_design()
    lines = []
    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else ["?"]

    def say(msg):
        print(msg, flush=True)
        lines.append(msg)

    say(f"load average at start (1/5/15 min, 2 CPUs shared with other jobs): {' '.join(load)}")
    kw = dict(t_final=args.t_final, seed=1, batch=args.batch, threads=1, progress=False)
    monte_carlo(design, 2, **kw)  # compile or load outside the timings
    local = monte_carlo(design, args.runs, **kw)
    say(f"local, this process: {args.runs} runs x {args.t_final:g} s in {local.wall_time:.2f} s "
        f"({args.runs / local.wall_time:.1f} runs/s)")
    forked = monte_carlo(design, args.runs, processes=2, **kw)
    say(f"local, 2 forked processes: {forked.wall_time:.2f} s ({args.runs / forked.wall_time:.1f} runs/s); "
        f"same ensemble: {_same(local, forked)}")
    start = time.perf_counter()
    Engine(workers=2).map(_nothing, range(args.tasks), progress=False)
    say(f"per-task overhead, 2 local processes: {(time.perf_counter() - start) / args.tasks * 1e3:.2f} ms per task "
        f"({args.tasks} empty tasks)")
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=40) as cluster, Client(cluster) as client:
            start = time.perf_counter()
            monte_carlo(design, 2 * workers, client=client, **{**kw, "batch": 1})  # every worker loads the loop
            warm = time.perf_counter() - start
            mc = monte_carlo(design, args.runs, client=client, **kw)
            say(f"Dask LocalCluster, {workers} worker{'s' if workers > 1 else ''}: {args.runs} runs in "
                f"{mc.wall_time:.2f} s ({args.runs / mc.wall_time:.1f} runs/s; {args.runs // args.batch} tasks of "
                f"{args.batch} runs; warm-up {warm:.1f} s); equal to the local run for run: {_same(local, mc)}")
            engine = Engine(client=client, progress=False)
            engine.map(_nothing, range(20))
            start = time.perf_counter()
            engine.map(_nothing, range(args.tasks))
            say(f"per-task overhead, Dask, {workers} worker{'s' if workers > 1 else ''}: "
                f"{(time.perf_counter() - start) / args.tasks * 1e3:.2f} ms per task ({args.tasks} empty tasks)")
    if args.record:
        from speed import record_results  # bench/ is on the path of a script run from it

        record_results("bench/cluster.py", lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
