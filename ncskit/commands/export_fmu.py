"""``ncskit export-fmu``: write the controller of a design as an FMI 2.0 co-simulation FMU."""
from __future__ import annotations


def run(args) -> int:
    """Export ``args.design`` (default: the pendulum benchmark) as the FMU file ``args.out``.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``out``, ``force``, ``certificate``, ``no_certify``, ``prefix``.

    Returns
    -------
    int
        0 on success (errors raise ``ValueError``/``FileExistsError``, which ``ncskit.cli`` reports).

    Examples
    --------
    >>> import argparse, contextlib, io, tempfile
    >>> args = argparse.Namespace(design=None, out=tempfile.mkdtemp() + "/c.fmu", force=False, certificate=None,
    ...                           no_certify=True, prefix="ncs")
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)
    >>> status, printed.getvalue().startswith("ncskit export-fmu: design")
    (0, True)
    """
    from ncskit.design import load_design, pendulum_design
    from ncskit.export.fmu import export_fmu

    design = load_design(args.design) if args.design else pendulum_design()
    result = export_fmu(design, args.out, certificate=args.certificate, compute_certificate=not args.no_certify,
                        force=args.force, prefix=args.prefix)
    inputs = [v.name for v in result.variables if v.causality == "input"]
    outputs = [v.name for v in result.variables if v.causality == "output"]
    n_par = sum(v.causality == "parameter" for v in result.variables)
    print(f"ncskit export-fmu: design {design.hash[:12]} ({design.plant_settings.name}, predictor "
          f"{design.predictor.kind}), FMI 2.0 co-simulation, step {design.timing.h:g} s")
    print(f"  inputs {', '.join(inputs)}; outputs {', '.join(outputs)}; {n_par} parameters")
    dg = result.digest
    print(f"  certificate: {('all checks passed' if dg.passed else 'NOT all checks passed') if dg.present else 'none'}"
          f" ({dg.source})")
    print(f"  wrote {result.path} (model identifier {result.model_identifier}, binaries/linux64 and sources)")
    return 0


def register(sub) -> None:
    """Add the ``export-fmu`` sub-command to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers object of the ``ncskit`` parser.

    Returns
    -------
    None

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="ncskit")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["export-fmu", "--out", "c.fmu"]).out
    'c.fmu'
    """
    p = sub.add_parser("export-fmu", help="write the controller as an FMI 2.0 co-simulation FMU (ctrl.fmu)")
    p.add_argument("design", nargs="?", help="design TOML (default: the shipped pendulum design)")
    p.add_argument("--out", default="ncskit-out/controller.fmu", help="FMU file (default ./ncskit-out/controller.fmu)")
    p.add_argument("--force", action="store_true", help="overwrite a file that ncskit did not write")
    p.add_argument("--certificate", metavar="FILE",
                   help="certificate JSON of this design (default: run ncskit.verification.certify)")
    p.add_argument("--no-certify", action="store_true", help="do not compute a certificate when none is given")
    p.add_argument("--prefix", default="ncs", help="prefix of the C names; model identifier PREFIX_controller")
    p.set_defaults(func=run)
