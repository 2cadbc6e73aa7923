"""``ncskit identify FILE --data run.csv [--out NEW.toml]``: fit the prior W0 from recorded (t, y, u) data and write
it into a new design file (never over FILE)."""
from __future__ import annotations

from pathlib import Path


def output_path(design_file, out=None, suffix: str = "identified") -> Path:
    """Where ``identify`` writes: ``out``, or ``<stem>_identified.toml`` next to the design file.

    Parameters
    ----------
    design_file : str or Path
        The input design.
    out : str or Path, optional
        The path asked for.
    suffix : str
        Added to the stem when ``out`` is not given.

    Returns
    -------
    Path

    Examples
    --------
    >>> output_path("examples/duffing.toml").as_posix()
    'examples/duffing_identified.toml'
    """
    design_file = Path(design_file)
    target = Path(out) if out else design_file.with_name(f"{design_file.stem}_{suffix}.toml")
    if target.resolve() == design_file.resolve():
        raise ValueError(f"--out {str(target)!r} is the input design file; identify never overwrites it")
    return target


def run(args) -> int:
    """Identify the prior of ``args.design`` from ``args.data``, print the report, write the new design.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``data``, ``out``, ``force``, ``window``.

    Returns
    -------
    int
        0 on success (bad data raise ``ValueError``, which ``ncskit.cli`` reports).

    Examples
    --------
    >>> import argparse, contextlib, io, tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "p.toml"
    >>> args = argparse.Namespace(design="examples/pendulum.toml", data="verification/data/pendulum_id.csv",
    ...                           out=str(out), force=False, window=None)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)  # doctest: +SKIP
    >>> status, out.is_file()  # doctest: +SKIP
    (0, True)
    """
    from ncskit.design import load_design, save_design
    from ncskit.verification.identification import identify, read_data

    design = load_design(args.design)
    target = output_path(args.design, args.out)
    if target.exists() and not args.force:
        raise FileExistsError(f"{str(target)!r} exists; pass --force to replace it")
    data = read_data(args.data)
    try:
        report = identify(design, data, window=args.window)
    except ValueError as exc:  # name the file: "data: too short" is about it
        text = str(exc)
        raise ValueError(f"--data {args.data}: {text.removeprefix('data: ')}" if text.startswith("data: ")
                         else text) from None
    print(f"ncskit identify: {args.design} (plant {design.plant.name}, n = {design.n}, "
          f"{design.regressor_size} weights) from {args.data}")
    print(report.summary())
    new = design.with_(adaptation={"prior": [float(w) for w in report.prior]})
    save_design(new, target, overwrite=args.force)
    print(f"wrote: {target} (design {new.hash[:12]}; the prior is the centre of the projection set, "
          f"radius adaptation.rho = {new.adaptation.rho:g})")
    return 0


def register(sub) -> None:
    """Add the ``identify`` sub-command to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers object of the ``ncskit`` parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="ncskit")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["identify", "d.toml", "--data", "run.csv"]).data
    'run.csv'
    """
    p = sub.add_parser("identify", help="fit the prior W0 from recorded t, y, u data; writes a new design file")
    p.add_argument("design", help="design TOML, e.g. examples/duffing.toml")
    p.add_argument("--data", required=True, help="recorded data: CSV with header t,y,u, or npz with arrays t, y, u")
    p.add_argument("--out", help="the new design file (default: FILE_identified.toml next to FILE)")
    p.add_argument("--force", action="store_true", help="replace OUT if it exists (never FILE itself)")
    p.add_argument("--window", type=int, help="Savitzky-Golay window in samples (default: about 20 ms of data)")
    p.set_defaults(func=run)
