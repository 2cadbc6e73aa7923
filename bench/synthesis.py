"""Speed of ``synthesize`` on its engines: this process, 2 forked local processes and a Dask LocalCluster of 2 workers.

    .venv/bin/python bench/synthesis.py [--design FILE] [--budget 10] [--seed 0] [--tasks 200]
    .venv/bin/python bench/synthesis.py --target FILE [--budget 120] [--seed 0]

The same search (same design, budget and seed) runs twice on each engine: the first run pays the one-time costs
of each process (the plant's interval bounds per level of u_max, the compiled LMI programs), the second is timed
with them paid everywhere, as in a long search. The script checks that the fronts are equal and prints both wall
times and the speed-ups of the second run against this process, all measured in this run. The per-task
overhead of each engine is measured apart, as the wall time per task of ``--tasks`` tasks that do nothing.
Without ``--design`` the search runs on the first-order tank of docs/new_plant.md (its scenario cut to 3 s).

``--target FILE``: one search on 2 local processes (the command's default), then the wall time, the certified
candidates, the chosen design's simulated tracking error (``tracking_metrics`` after half the horizon) and the
true-model baseline's (``baseline_design(..., "true model")``: the oracle predictor with the plant's own f and g)
of the input design and of the chosen one, with their ratios.
"""
from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tank():
    from ncskit.design import Design

    text = re.findall(r"```toml\n(.*?)```", (ROOT / "docs" / "new_plant.md").read_text(), flags=re.S)[0]
    return Design.from_toml(text.split("\n", 1)[1].replace("t_final = 20.0", "t_final = 3.0"))


def _nothing(x):
    return x


def main(argv=None) -> None:
    """Run the benchmark and print its table.

    Parameters
    ----------
    argv : list of str, optional
    """
    import distributed

    from ncskit.design import load_design
    from ncskit.simulation import Engine
    from ncskit.simulation.synthesis import synthesize

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", default=None)
    parser.add_argument("--budget", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tasks", type=int, default=200)
    parser.add_argument("--target", default=None, metavar="FILE")
    args = parser.parse_args(argv)
    if args.target:
        return _target(args.target, args.budget, args.seed)
    design = load_design(args.design) if args.design else _tank()
    rows = {}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        engines = {"this process": Engine(progress=False), "2 local processes": Engine(workers=2, progress=False),
                   "Dask LocalCluster, 2 workers": Engine(client=client, progress=False)}
        client.run(lambda: None)  # the workers are up before anything is timed
        for name, engine in engines.items():
            t0 = time.perf_counter()
            engine.map(_nothing, list(range(args.tasks)), progress=False)
            overhead = (time.perf_counter() - t0) / args.tasks
            walls = []
            for _ in range(2):
                t0 = time.perf_counter()
                result = synthesize(design, budget=args.budget, seed=args.seed, engine=engine, progress=False,
                                    delay_margins=False)
                walls.append(time.perf_counter() - t0)
            rows[name] = (walls, overhead, result)
    serial = rows["this process"][0][1]
    fronts = {name: r.fingerprint() for name, (_, _, r) in rows.items()}
    same = all(f == fronts["this process"] for f in fronts.values())
    n = len(rows["this process"][2].candidates)
    print(f"synthesize: {n} candidates, seed {args.seed}, design {design.hash[:12]} ({design.plant.name}); "
          f"fronts equal on every engine: {same}")
    print(f"{'engine':30s} {'first [s]':>9s} {'wall [s]':>9s} {'per candidate [s]':>18s} {'speed-up':>9s} "
          f"{'per-task overhead':>18s}")
    for name, ((first, wall), overhead, _) in rows.items():
        print(f"{name:30s} {first:9.1f} {wall:9.1f} {wall / n:18.2f} {serial / wall:9.2f} {overhead * 1e3:15.2f} ms")
    if not same:
        raise SystemExit("the fronts differ between engines")


def _target(path: str, budget: int, seed: int) -> None:
    """One search on ``path`` and its tracking against the true-model baseline (module docstring)."""
    from ncskit.design import load_design
    from ncskit.simulation import Engine, baseline_design, simulate, tracking_metrics
    from ncskit.simulation.synthesis import front_table, synthesize

    design = load_design(path)

    def error(d):
        return tracking_metrics(simulate(d), after=d.scenario.t_final / 2)["max_tracking"]

    t0 = time.perf_counter()
    result = synthesize(design, budget=budget, seed=seed, engine=Engine(workers=2), delay_margins=False)
    wall = time.perf_counter() - t0
    certified = [c for c in result.candidates if c.certified]
    first = min((c.index for c in certified), default=None)
    print(f"{path}: {len(result.candidates)} candidates in {wall:.0f} s on 2 local processes, {len(certified)} "
          f"certified (first: #{first})")
    print(front_table(result))
    truth_in = error(baseline_design(design, "true model"))
    print(f"input design: tracking {error(design):.4g}, true-model baseline {truth_in:.4g}")
    if result.found:
        mine = result.best.tracking_error
        truth = error(baseline_design(result.design, "true model"))
        print(f"chosen #{result.best.index} (re-certified: {result.certificate.passed}): tracking {mine:.4g}, "
              f"true-model baseline with its gains {truth:.4g} (ratio {mine / truth:.2f}), with the input's gains "
              f"{truth_in:.4g} (ratio {mine / truth_in:.2f})")
        print(result.design.to_toml())


if __name__ == "__main__":
    main()
