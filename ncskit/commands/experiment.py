"""``ncskit experiment FILE [--out run.csv]``: record an identification experiment on the design's own plant (for
users whose plant file is a simulator), as the CSV ``ncskit identify`` reads."""
from __future__ import annotations


def run(args) -> int:
    """Simulate the identification experiment of ``args.design`` and write t, y, u to ``args.out``.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``out``, ``force``, ``t_final``, ``u_limit``, ``noise``, ``seed``.

    Returns
    -------
    int
        0 on success.

    Examples
    --------
    >>> import argparse, contextlib, io, tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "run.csv"
    >>> args = argparse.Namespace(design="examples/duffing.toml", out=str(out), force=False, t_final=1.0,
    ...                           u_limit=40.0, noise=0.0, seed=0)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)  # doctest: +SKIP
    >>> status, out.read_text().splitlines()[0]  # doctest: +SKIP
    (0, 't,y,u')
    """
    from pathlib import Path

    import numpy as np

    from ncskit.design import load_design
    from ncskit.verification.identification import record_experiment

    design = load_design(args.design)
    target = Path(args.out)
    if target.exists() and not args.force:
        raise FileExistsError(f"{str(target)!r} exists; pass --force to replace it")
    if target.resolve() == Path(args.design).resolve():
        raise ValueError(f"--out {args.out!r} is the design file")
    if args.t_final <= 0:
        raise ValueError(f"--t-final {args.t_final!r}: must be > 0")
    if args.noise < 0:
        raise ValueError(f"--noise {args.noise!r}: must be >= 0")
    rows = record_experiment(design, t_final=args.t_final, u_limit=args.u_limit)
    if args.noise:
        rows[:, 1] += np.random.default_rng(args.seed).normal(0.0, args.noise, len(rows))
    if target.suffix == ".npz":
        np.savez(target, t=rows[:, 0], y=rows[:, 1], u=rows[:, 2])
    else:
        np.savetxt(target, rows, delimiter=",", header="t,y,u", comments="", fmt="%.17g")
    lo, hi = rows[:, 1].min(), rows[:, 1].max()
    print(f"ncskit experiment: {args.design} (plant {design.plant.name}), {args.t_final:g} s at h = "
          f"{design.timing.h * 1e3:g} ms: y in [{lo:.4g}, {hi:.4g}], |u| <= {np.abs(rows[:, 2]).max():.4g}"
          f"{f', noise sd {args.noise:g}' if args.noise else ''}")
    print(f"wrote: {target} ({len(rows)} samples; next: ncskit identify {args.design} --data {target})")
    return 0


def register(sub) -> None:
    """Add the ``experiment`` sub-command to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers object of the ``ncskit`` parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="ncskit")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["experiment", "d.toml", "--t-final", "5"]).t_final
    5.0
    """
    p = sub.add_parser("experiment", help="record an identification experiment on the design's plant (a simulator)")
    p.add_argument("design", help="design TOML whose plant is a simulator, e.g. examples/duffing.toml")
    p.add_argument("--out", default="experiment.csv", help="CSV (t,y,u) or .npz to write (default experiment.csv)")
    p.add_argument("--force", action="store_true", help="replace OUT if it exists")
    p.add_argument("--t-final", type=float, default=30.0, help="duration in seconds (default 30)")
    p.add_argument("--u-limit", type=float, default=40.0, help="the experiment's input limit (default 40)")
    p.add_argument("--noise", type=float, default=0.0, help="standard deviation of noise added to y (default 0)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.set_defaults(func=run)
