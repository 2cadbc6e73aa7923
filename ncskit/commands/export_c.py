"""``ncskit export-c``: write the controller step of a design as self-contained C (CasADi + a small wrapper)."""
from __future__ import annotations


def run(args) -> int:
    """Export ``args.design`` (default: the pendulum benchmark) into ``args.out``.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``out``, ``force``, ``certificate``, ``no_certify``, ``float``, ``target``, ``prefix``,
        ``no_measure``.

    Returns
    -------
    int
        0 on success (errors raise ``ValueError``/``FileExistsError``, which ``ncskit.cli`` reports).

    Examples
    --------
    >>> import argparse, contextlib, io, tempfile
    >>> args = argparse.Namespace(design=None, out=tempfile.mkdtemp(), force=False, certificate=None,
    ...                           no_certify=True, float=False, target="host", prefix="ncs", no_measure=False)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)
    >>> status, printed.getvalue().startswith("ncskit export-c: design")
    (0, True)
    """
    from ncskit.design import load_design, pendulum_design
    from ncskit.export import export_c

    design = load_design(args.design) if args.design else pendulum_design()
    result = export_c(
        design,
        args.out,
        certificate=args.certificate,
        real="float" if args.float else "double",
        force=args.force,
        compute_certificate=not args.no_certify,
        prefix=args.prefix,
        target=args.target,
        measure=not args.no_measure,
    )
    dg = result.digest
    ops = result.operations
    print(f"ncskit export-c: design {design.hash[:12]} ({design.plant_settings.name}, predictor "
          f"{design.predictor.kind}, {design.timing.delays_text}), casadi_real = {result.real}")
    print(f"  step: {ops['flops']} floating-point operations ({ops['transcendental']} exp/sin/... calls)")
    if dg.present:
        radii = ", ".join(f"{k} {v:.4g}" for k, v in dg.radii.items())
        print(f"  certificate: {'all checks passed' if dg.passed else 'NOT all checks passed'}; radii {radii} "
              f"({dg.source})")
    else:
        print(f"  certificate: none, {dg.source}; the header says NCS_CERT_PRESENT 0")
    print(f"  wrote {len(result.files)} files to {result.directory}: " + ", ".join(result.files))
    for f in result.target_figures:
        print(f"  {result.target} {f.real}: flash {f.flash} B (text {f.text} + rodata {f.rodata}), "
              f"RAM {f.data + f.bss} B (data + bss, ncs_state included) + stack {f.stack_measured} B measured "
              f"({f.stack_static} B call graph), instructions/step min {f.instructions[0]} median "
              f"{f.instructions[1]} max {f.instructions[2]} ({f.steps} steps under QEMU)")
    if result.target != "host" and not result.target_figures:
        print(f"  {result.target}: {result.target_note}")
    print(f"  build: make -C {result.directory}   (or cmake -S {result.directory} -B {result.directory}/build)")
    return 0


def register(sub) -> None:
    """Add the ``export-c`` sub-command to ``sub``.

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
    >>> parser.parse_args(["export-c", "--float", "--out", "c"]).float
    True
    """
    p = sub.add_parser("export-c", help="write the controller step as self-contained C (controller.c, ncs_controller.h, ...)")
    p.add_argument("design", nargs="?", help="design TOML (default: the shipped pendulum design)")
    p.add_argument("--out", default="ncskit-out/c", help="output directory (default ./ncskit-out/c)")
    p.add_argument("--force", action="store_true", help="overwrite files that ncskit did not write")
    p.add_argument("--certificate", metavar="FILE",
                   help="certificate JSON of this design (default: run ncskit.verification.certify if available)")
    p.add_argument("--no-certify", action="store_true",
                   help="do not compute a certificate when none is given (header says NCS_CERT_PRESENT 0)")
    p.add_argument("--float", action="store_true", help="single precision controller (casadi_real = float)")
    p.add_argument("--target", default="host", choices=("host", "cortex-m4f"),
                   help="also write the build files of this machine (cortex-m4f: arm-none-eabi-gcc, QEMU mps2-an386)")
    p.add_argument("--prefix", default="ncs", help="prefix of every C name and of the wrapper's files (default ncs)")
    p.add_argument("--no-measure", action="store_true",
                   help="with --target cortex-m4f: do not build and run it to report flash, RAM, stack, instructions")
    p.set_defaults(func=run)
