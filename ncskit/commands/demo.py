"""``ncskit demo``: the pendulum benchmark with every predictor, the certificate, its validation and the C export."""
from __future__ import annotations


def run(args) -> int:
    """Run the demo on ``args.design`` (default: the shipped pendulum) and write its files into ``args.out``.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``out``, ``force``, ``no_certify``.

    Returns
    -------
    int
        0 on success (errors raise ``ValueError``/``FileExistsError``, which ``ncskit.cli`` reports).

    Examples
    --------
    >>> import argparse, contextlib, io, tempfile
    >>> args = argparse.Namespace(design=None, out=tempfile.mkdtemp(), force=False, no_certify=True)
    >>> with contextlib.redirect_stdout(io.StringIO()) as printed:
    ...     status = run(args)  # doctest: +SKIP
    >>> status, "classic Smith" in printed.getvalue()  # doctest: +SKIP
    (0, True)
    """
    from ncskit.design import load_design, pendulum_design
    from ncskit.export import OutputDir
    from ncskit.simulation import method_comparison

    design = load_design(args.design) if args.design else pendulum_design()
    out = OutputDir(args.out, overwrite=args.force)
    print(f"ncskit demo: plant {design.plant.name}, T = {design.timing.T * 1e3:g} ms each way, "
          f"h = {design.timing.h * 1e3:g} ms, {design.scenario.t_final:g} s, design {design.hash[:12]}")
    comparison = method_comparison(design, progress=True)
    print("\n" + comparison.table())
    print("\nplots: " + ", ".join(str(p) for p in comparison.write(out)))
    if not args.no_certify:
        cert = _certificate(design, out)
        _validation(design, cert, out)
        _export(design, cert, out)
    _print_notebooks()
    return 0


def _certificate(design, out):
    from ncskit.verification import ERROR_RADII, certify

    cert = certify(design)
    failed = cert.failed()
    print(f"\ncertificate: {len(cert.checks) - len(failed)}/{len(cert.checks)} checks pass "
          f"({'PASSED' if cert.passed else 'FAILED: ' + ', '.join(c.name for c in failed)}), "
          f"{cert.wall_time:.1f} s")
    print("  radii: " + ", ".join(f"{k} {cert.radii[k]:.4g}" for k in ERROR_RADII))
    path = out.claim("certificate.json")
    path.write_text(cert.to_json())
    print(f"  written to {path} (all checks: `ncskit certify FILE`)")
    return cert


def _validation(design, cert, out):
    from ncskit.simulation import plot_run, validation_step

    step = validation_step(design, certificate=cert)
    print("\ncertificate validation on the simulated run:")
    for line in step.lines():
        print("  " + line)
    written = plot_run(step.trajectory, out, "demo_validation", step.validation)
    print("  plots: " + ", ".join(str(p) for p in written))


def _export(design, cert, out):
    """Export the controller step as C, build it, and compare its loop with Python for 2 s."""
    import io
    import shutil
    import subprocess

    import numpy as np

    from ncskit.design import diag_layout, initial_loop_state, loop_rollout
    from ncskit.export import export_c

    result = export_c(design, out.path / "c", certificate=cert, force=out.overwrite)
    print(f"\nC export: {len(result.files)} files in {result.directory} "
          f"({result.operations['flops']} flops per controller step)")
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        print("  no C compiler found: build it with `make -C " + str(result.directory) + "`")
        return
    build = subprocess.run(["make", "-s", "-C", str(result.directory), f"CC={cc}"], capture_output=True, text=True)
    if build.returncode != 0:
        raise ValueError(f"building the C export failed: {build.stderr.strip().splitlines()[-1]}")
    t = design.timing.sample_times(2.0)
    N = t.size
    csv = subprocess.run([str(result.directory / "ncs_example"), str(N)], capture_output=True, text=True, check=True)
    c = np.genfromtxt(io.StringIO(csv.stdout), delimiter=",", names=True)
    n = design.n
    # the C library's sin, as the exported loop computes its inputs: Python then reproduces it bit for bit
    R = design.reference.vector(t, n, libm=True)
    D = design.scenario.disturbance_profile().samples(t, libm=True)[None, :]
    _, G = loop_rollout(design, N)(initial_loop_state(design), R, D)
    u_py = diag_layout(n).get(G.T, "u")[:, 0]
    worst = float(np.max(np.abs(c["u"] - u_py) / (1 + np.abs(u_py))))
    print(f"  built with {cc}; the C loop matches Python over {N} steps: max |du|/(1+|u|) = {worst:.2g}")


def _print_notebooks() -> None:
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "notebooks"
    if root.is_dir():
        names = sorted(p.name for p in root.glob("[0-9][0-9]_*.ipynb"))
        print(f"\nproof-checking notebooks in {root}: {', '.join(names)}")
        print("open them with `make notebooks` (Jupyter Lab) from the repository root")
    else:
        print("\nproof-checking notebooks: see notebooks/ in the ncskit source repository (`make notebooks`)")


def register(sub) -> None:
    """Add the ``demo`` sub-command to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers object of the ``ncskit`` parser.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="ncskit")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["demo", "--no-certify"]).no_certify
    True
    """
    p = sub.add_parser("demo", help="run the pendulum benchmark with every predictor and plot it")
    p.add_argument("design", nargs="?", help="design TOML (default: the shipped pendulum design)")
    p.add_argument("--out", default="ncskit-out", help="output directory (default ./ncskit-out)")
    p.add_argument("--force", action="store_true", help="overwrite files that ncskit did not write")
    p.add_argument("--no-certify", action="store_true", help="skip the certificate, its validation and the C export")
    p.set_defaults(func=run)
