"""``ncskit synthesize FILE [--objective O] [--budget N] [--seed S] [--scheduler ADDRESS] [--out DIR]``: search the
gains for designs that pass every check; print the Pareto front, plot it, write the chosen design and its
certificate (never over FILE)."""
from __future__ import annotations

from pathlib import Path


def output_names(design_file) -> dict:
    """The files ``synthesize`` writes for ``design_file``: the design, its certificate and the plot's stem.

    Parameters
    ----------
    design_file : str or Path

    Returns
    -------
    dict
        ``design``, ``certificate``, ``plot`` (a stem; PNG and PDF).

    Examples
    --------
    >>> output_names("examples/duffing.toml")["design"]
    'duffing_synthesized.toml'
    """
    stem = Path(design_file).stem
    return {"design": f"{stem}_synthesized.toml", "certificate": f"{stem}_synthesized_cert.json",
            "plot": f"{stem}_synthesis"}


def run(args) -> int:
    """Synthesize ``args.design``: the search, the front table, the plot, the chosen design and its certificate.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``objective``, ``budget``, ``seed``, ``scheduler``, ``workers``, ``starts``, ``no_delay_margin``,
        ``out``, ``force``.

    Returns
    -------
    int
        0 when a certified design was found and written, 1 when no candidate passed every check.

    Examples
    --------
    >>> import argparse, contextlib, io, tempfile
    >>> args = argparse.Namespace(design="examples/duffing.toml", objective="tracking", budget=6, seed=0,
    ...                           scheduler=None, workers=1, starts=10, no_delay_margin=True,
    ...                           out=tempfile.mkdtemp(), force=False)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)  # doctest: +SKIP
    >>> "Pareto front" in printed.getvalue()  # doctest: +SKIP
    True
    """
    from ncskit.design import load_design
    from ncskit.export import OutputDir
    from ncskit.simulation import Engine, plot_synthesis
    from ncskit.simulation.synthesis import SearchSpace, front_table, search_table, synthesize

    if args.workers < 1:
        raise ValueError(f"--workers {args.workers}: need at least 1 local process")
    if args.starts < 1:
        raise ValueError(f"--starts {args.starts}: need at least 1 IPOPT start per counterexample search")
    design = load_design(args.design)
    space = SearchSpace.default(design).narrowed(search_table(args.design))
    names = output_names(args.design)
    out = OutputDir(args.out, overwrite=args.force)
    source = Path(args.design).resolve()
    for name in (names["design"], names["certificate"], names["plot"] + ".png", names["plot"] + ".pdf"):
        if out.claim(name).resolve() == source:  # refuse before the work
            raise ValueError(f"--out {args.out!r}: {name} is the input design file; synthesize never overwrites it")
    client = None
    if args.scheduler:
        from .scheduler import connect

        client = connect(args.scheduler)
    engine = Engine(client=client) if client is not None else Engine(workers=args.workers)
    print(f"ncskit synthesize: {args.design} (design {design.hash[:12]}, plant {design.plant.name}, "
          f"{design.timing.delays_text}); objective {args.objective}, budget {args.budget}, seed {args.seed}, "
          f"on {engine.describe()}")
    print(f"searching {len(space.names())} coordinates: {', '.join(space.names())}")
    try:
        result = synthesize(design, objective=args.objective, budget=args.budget, seed=args.seed, space=space,
                            engine=engine, starts=args.starts, delay_margins=not args.no_delay_margin)
    finally:
        if client is not None:
            client.close()
    certified = sum(1 for c in result.candidates if c.certified)
    print(f"\n{len(result.candidates)} candidates in {result.wall_time:.0f} s, {certified} certified "
          "(every check passes)")
    print(f"\nPareto front (certified delay margin, certified tracking radius, simulated steady-state max |y - y_d| "
          f"for t >= {design.scenario.t_final / 2:g} s, controller step instructions; * the chosen design):")
    print(front_table(result))
    written = plot_synthesis(result, out, stem=names["plot"])
    if result.best is not None and not result.found:
        print(f"\nthe chosen candidate #{result.best.index} fails its fresh re-certification: "
              f"{result.certificate.summary().splitlines()[-1]}; nothing written but the plot")
        print("wrote: " + ", ".join(str(p) for p in written))
        return 1
    if not result.found:
        best = min(result.candidates, key=lambda c: (c.score, c.index))
        print(f"\nno certified design: the closest candidate #{best.index} fails {', '.join(best.failed)}")
        print("wrote: " + ", ".join(str(p) for p in written))
        return 1
    print(f"\nchosen: candidate #{result.best.index}, design {result.design.hash[:12]}; re-certified: "
          f"{result.certificate.summary().splitlines()[-1]}")
    written.append(out.write_text(names["design"], result.design.to_toml(out.path)))
    written.append(out.write_text(names["certificate"], result.certificate.to_json()))
    print("wrote: " + ", ".join(str(p) for p in written))
    return 0


def register(sub) -> None:
    """Add the ``synthesize`` sub-command to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers object of the ``ncskit`` parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="ncskit")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["synthesize", "d.toml", "--budget", "12"]).budget
    12
    """
    from ncskit.simulation.synthesis import OBJECTIVES

    p = sub.add_parser("synthesize", help="search the gains for designs that pass every check; writes the chosen "
                                          "design and its certificate")
    p.add_argument("design", help="design TOML, e.g. examples/duffing.toml (bounds in its [synthesize] table)")
    p.add_argument("--objective", choices=OBJECTIVES, default="tracking",
                   help="what to optimise among certified designs (default tracking: the simulated error)")
    p.add_argument("--budget", type=int, default=60, help="candidate evaluations (default 60, at least 5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    p.add_argument("--workers", type=int, default=2, help="local processes (default 2; ignored with --scheduler)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="evaluate the candidates on the Dask cluster of this scheduler (tcp://host:8786)")
    p.add_argument("--starts", type=int, default=10, help="IPOPT starts per counterexample search (default 10)")
    p.add_argument("--no-delay-margin", action="store_true",
                   help="skip the certified delay margin of the front's members (a bisection of certifies each)")
    p.add_argument("--out", default="ncskit-out", metavar="DIR",
                   help="directory of the chosen design, its certificate and the plot (default ncskit-out)")
    p.add_argument("--force", action="store_true", help="overwrite files in DIR that ncskit did not write")
    p.set_defaults(func=run)
