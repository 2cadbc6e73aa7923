"""``ncskit certify FILE [--json OUT] [--force] [--rho R1,R2,...]``: every proof condition as a table; exit 1 when any
fails."""
from __future__ import annotations

from pathlib import Path


def run(args) -> int:
    """Certify ``args.design``, print the table of checks, and optionally write the JSON and the radius curve.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``json``, ``force``, ``starts``, ``rho``.

    Returns
    -------
    int
        0 when every check passes, 1 otherwise (bad input raises ``ValueError``/``FileExistsError``, which
        ``ncskit.cli`` reports).

    Examples
    --------
    >>> import argparse, contextlib, io
    >>> args = argparse.Namespace(design="examples/pendulum.toml", json=None, force=False, starts=2, rho=None)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)  # doctest: +SKIP
    >>> status, "PASSED: 21/21 checks pass" in printed.getvalue()  # doctest: +SKIP
    (0, True)
    """
    from ncskit.design import load_design
    from ncskit.export import OutputDir
    from ncskit.verification import certify, radius_curve, radius_curve_table

    rhos = None
    if args.rho:
        try:
            rhos = [float(r) for r in args.rho.split(",")]
        except ValueError:
            raise ValueError(f"--rho {args.rho!r}: need comma-separated numbers, e.g. 0.001,0.005,0.01") from None
    design = load_design(args.design)
    target = None
    if args.json:
        out = Path(args.json)
        if out.is_dir():
            raise ValueError(f"--json {args.json!r} is a directory; give a file name")
        target = OutputDir(out.parent if str(out.parent) else ".", overwrite=args.force).claim(out.name)
    cert = certify(design, starts=args.starts)
    print(f"ncskit certify: {args.design} (design {design.hash[:12]}, plant {design.plant.name}, "
          f"T = {design.timing.T * 1e3:g} ms, h = {design.timing.h * 1e3:g} ms)")
    print(cert.table())
    print("\n" + cert.summary())
    if target is not None:
        target.write_text(cert.to_json())
        print(f"certificate: {target}")
    if rhos:
        print("\nradii vs the ball radius rho (ball around the design's prior):")
        print(radius_curve_table(radius_curve(design, rhos, starts=args.starts)))
    return 0 if cert.passed else 1


def register(sub) -> None:
    """Add the ``certify`` sub-command to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers object of the ``ncskit`` parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="ncskit")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["certify", "examples/pendulum.toml", "--starts", "2"]).starts
    2
    """
    p = sub.add_parser("certify", help="check every condition of the proof (docs/theory.md) for a design file")
    p.add_argument("design", help="design TOML, e.g. examples/pendulum.toml")
    p.add_argument("--json", metavar="OUT", help="write the certificate as JSON to OUT")
    p.add_argument("--force", action="store_true", help="overwrite OUT even if ncskit did not write it")
    p.add_argument("--starts", type=int, default=10, help="IPOPT starts per counterexample search (default 10)")
    p.add_argument("--rho", metavar="R1,R2,...", help="also print the radii for these ball radii rho")
    p.set_defaults(func=run)
