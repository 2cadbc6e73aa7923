"""``ncskit simulate FILE``: baselines, certificate validation, Monte Carlo, plots, npz and summary."""
from __future__ import annotations

import math


def run(args) -> int:
    """Simulate ``args.design`` on a named scenario, print the report and write its files into ``args.out``.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``scenario``, ``seed``, ``t_final``, ``mc``, ``threads``, ``processes``, ``certificate``,
        ``backend``, ``crosscheck``, ``out``, ``force`` and optionally ``scheduler`` (a Dask address).

    Returns
    -------
    int
        0 on success (errors raise ``ValueError``/``FileExistsError``, which ``ncskit.cli`` reports).

    Examples
    --------
    >>> import argparse, contextlib, io, tempfile
    >>> args = argparse.Namespace(design="examples/pendulum.toml", scenario="none", seed=None, t_final=1.0, mc=None,
    ...                           threads=2, processes=1, certificate=None, backend="auto", crosscheck=False,
    ...                           out=tempfile.mkdtemp(), force=False)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)  # doctest: +SKIP
    >>> status, "conservatism" in printed.getvalue()  # doctest: +SKIP
    (0, True)
    """
    from ncskit.design import load_design
    from ncskit.design.budget import (COPIES_PER_SIMULATION, check_disk, check_monte_carlo, check_simulation,
                                      check_stream, should_stream)
    from ncskit.export import OutputDir
    from ncskit.simulation import DiskStore, named_scenario, simulation_heading, simulation_report
    from ncskit.verification import Certificate
    from .scheduler import connect

    if args.mc is not None and args.mc < 0:
        raise ValueError(f"--mc {args.mc}: the number of runs must be >= 0")
    for option, value in (("--threads", args.threads), ("--processes", args.processes)):
        if value < 1:
            raise ValueError(f"{option} {value}: need at least 1")
    if args.t_final is not None and not (math.isfinite(args.t_final) and args.t_final > 0):
        raise ValueError(f"--t-final {args.t_final}: the horizon must be a finite number of seconds > 0")
    design = load_design(args.design)
    certificate = None
    if args.certificate:
        certificate = Certificate.load(args.certificate, design=design)
    scenario = named_scenario(design, args.scenario, args.t_final, args.seed)
    scenario.check(design)
    scheduler = getattr(args, "scheduler", None)
    if scheduler and not args.mc:
        raise ValueError(f"--scheduler {scheduler}: only the Monte Carlo runs on a cluster; add --mc N")
    # refuse work that does not fit before anything is built or allocated; a run too long to hold is streamed
    stream = should_stream(design, scenario.t_final, COPIES_PER_SIMULATION, with_states=1)
    if stream:
        check_stream(design, scenario.t_final, COPIES_PER_SIMULATION, with_states=1)
    else:
        check_simulation(design, scenario.t_final, COPIES_PER_SIMULATION, with_states=1)
    if args.mc:
        check_monte_carlo(design, args.mc, scenario.t_final, args.threads * args.processes)
    out = OutputDir(args.out, overwrite=args.force)
    if stream:
        disk = check_disk(design, scenario.t_final, COPIES_PER_SIMULATION, out.path)
    print(simulation_heading(design, scenario))
    store = DiskStore(out.path) if stream else None
    if stream:
        print(f"streaming: {COPIES_PER_SIMULATION} runs of {scenario.t_final / design.timing.h:.0f} samples go to "
              f"disk ({disk / 2**20 / 2:.0f} MB of fields in {store.directory.name}, removed at the end); "
              f"trajectories.npz will take up to {disk / 2**20 / 2:.0f} MB")
    client = connect(scheduler) if scheduler else None
    try:
        report = simulation_report(design, scenario, certificate=certificate, backend=args.backend,
                                   crosscheck=args.crosscheck, mc_runs=args.mc or 0, threads=args.threads,
                                   processes=args.processes, client=client, store=store)
        print("\n".join(report.lines()))
        written = report.write(out)
    finally:
        if client is not None:
            client.close()
        if store is not None:
            store.close()
    print("\nwrote: " + ", ".join(str(p) for p in written))
    return 0


def register(sub) -> None:
    """Add the ``simulate`` sub-command to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers object of the ``ncskit`` parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="ncskit")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["simulate", "examples/pendulum.toml", "--mc", "3"]).mc
    3
    """
    from ncskit.simulation import SCENARIO_NAMES

    p = sub.add_parser("simulate", help="simulate a design: baselines, certificate validation, Monte Carlo, plots")
    p.add_argument("design", help="design TOML file")
    p.add_argument("--scenario", default="default", choices=SCENARIO_NAMES,
                   help="disturbance scenario (default: the design's own)")
    p.add_argument("--seed", type=int, default=None, help="scenario and Monte Carlo seed (default: the design's)")
    p.add_argument("--t-final", type=float, default=None,
                   help="horizon in seconds (default: the design's); a run too long to hold in a quarter of "
                        "--max-memory is streamed to disk in the output folder")
    p.add_argument("--mc", type=int, default=None, metavar="N",
                   help="also run an N-trajectory Monte Carlo (random x0 in the certified initial ball, bounded "
                        "band-limited random disturbances, seeded)")
    p.add_argument("--threads", type=int, default=2, help="Monte Carlo threads (CasADi map, default 2)")
    p.add_argument("--processes", type=int, default=1, help="Monte Carlo worker processes (forked, default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the Monte Carlo on the Dask cluster of this scheduler (tcp://host:8786)")
    p.add_argument("--certificate", default=None, help="certificate JSON (default: certify the design)")
    p.add_argument("--backend", default="auto", choices=("auto", "vm", "compiled"),
                   help="auto: CasADi VM for single runs, compiled C for streamed runs and the Monte Carlo")
    p.add_argument("--crosscheck", action="store_true", help="CVODES cross-check of the design's run")
    p.add_argument("--out", default="ncskit-out", help="output directory (default ./ncskit-out)")
    p.add_argument("--force", action="store_true", help="overwrite files that ncskit did not write")
    p.set_defaults(func=run)
