"""``ncskit certify FILE [--json OUT] [--force] [--rho R1,R2,...] [--verify CERT]``: every proof condition as a
table; exit 1 when any fails (or, with ``--verify``, when CERT differs from a fresh certificate)."""
from __future__ import annotations

import math
from pathlib import Path


def run(args) -> int:
    """Certify ``args.design``, print the table of checks, and optionally write the JSON and the radius curve.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``json``, ``force``, ``starts``, ``rho``, ``verify``.

    Returns
    -------
    int
        0 when every check passes, 1 otherwise (bad input raises ``ValueError``/``FileExistsError``, which
        ``ncskit.cli`` reports).

    Examples
    --------
    >>> import argparse, contextlib, io
    >>> args = argparse.Namespace(design="examples/pendulum.toml", json=None, force=False, starts=2, rho=None,
    ...                           verify=None)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)  # doctest: +SKIP
    >>> status, "PASSED: 21/21 checks pass" in printed.getvalue()  # doctest: +SKIP
    (0, True)
    """
    from ncskit.design import load_design
    from ncskit.design.budget import check_code
    from ncskit.export import OutputDir
    from ncskit.verification import Certificate, certify, compare_certificates, radius_curve, radius_curve_table

    if args.starts < 1:
        raise ValueError(f"--starts {args.starts}: need at least 1 IPOPT start per counterexample search")
    rhos = None
    if args.rho:
        try:
            rhos = [float(r) for r in args.rho.split(",")]
        except ValueError:
            raise ValueError(f"--rho {args.rho!r}: need comma-separated numbers, e.g. 0.001,0.005,0.01") from None
        bad = [r for r in rhos if not math.isfinite(r) or r <= 0]
        if bad:
            raise ValueError(f"--rho {args.rho!r}: every ball radius must be a finite number > 0 (got {bad[0]!r})")
    design = load_design(args.design)
    given = Certificate.load(args.verify, design=design) if args.verify else None
    out = None
    if args.json is not None and not args.json.strip():
        raise ValueError("--json '': give the name of the file to write")
    if args.json:
        target = Path(args.json)
        if target.is_dir():
            raise ValueError(f"--json {args.json!r} is a directory; give a file name")
        out = OutputDir(target.parent if str(target.parent) else ".", overwrite=args.force)
        out.claim(target.name)  # refuse before the work; the name is recorded once the file is written
    check_code(design)
    cert = certify(design, starts=args.starts)
    print(f"ncskit certify: {args.design} (design {design.hash[:12]}, plant {design.plant.name}, "
          f"{design.timing.delays_text}, h = {design.timing.h * 1e3:g} ms)")
    print(cert.table())
    print("\n" + cert.summary())
    if out is not None:
        print(f"certificate: {out.write_text(Path(args.json).name, cert.to_json())}")
    if rhos:
        print("\nradii vs the ball radius rho (ball around the design's prior):")
        print(radius_curve_table(radius_curve(design, rhos, starts=args.starts)))
    if given is not None:
        differences = compare_certificates(given, cert)
        if differences:
            print(f"\n--verify {args.verify}: DIFFERS from a fresh certify: " + "; ".join(differences))
            return 1
        print(f"\n--verify {args.verify}: the same verdict, checks and radii as a fresh certify")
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
    p.add_argument("--verify", metavar="CERT", help="re-run the checks and compare them with the certificate CERT "
                                                    "(exit 1 when they differ)")
    p.set_defaults(func=run)
