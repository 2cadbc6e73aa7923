"""``ncskit demo``: the pendulum benchmark with every predictor, the certificate, its validation and the C export."""
from __future__ import annotations

import sys


def demo_methods() -> list[tuple[str, str]]:
    """(label, predictor kind) of every method the demo runs: the registered baseline kinds, oracles marked."""
    from ncskit.design import predictor_kinds

    return [(k.label + (" (oracle baseline)" if k.oracle else ""), k.name) for k in predictor_kinds() if k.baseline]


def run(args) -> int:
    from tqdm import tqdm

    from ncskit.design import load_design, pendulum_design
    from ncskit.export import OutputDir
    from ncskit.simulation.networked import simulate, tracking_metrics
    from ncskit.simulation.plots import plot_comparison

    design = load_design(args.design) if args.design else pendulum_design()
    out = OutputDir(args.out, overwrite=args.force)
    print(f"ncskit demo: plant {design.plant.name}, T = {design.timing.T * 1e3:g} ms each way, "
          f"h = {design.timing.h * 1e3:g} ms, {design.scenario.t_final:g} s, design {design.hash[:12]}")
    runs = {}
    for label, kind in tqdm(demo_methods(), desc="simulating", unit="method", file=sys.stderr):
        runs[label] = simulate(design.with_(predictor={"kind": kind}))
    after = min(10.0, design.scenario.t_final / 2)
    header = f"{'method':32s} {'max|e|':>10s} {'RMS e':>10s} {'max obs err':>12s} {'max|u|':>8s} {'wall [s]':>9s}"
    print(f"\nsteady state (t >= {after:g} s), e = y - y_d(t-T):")
    print(header)
    print("-" * len(header))
    for label, tr in runs.items():
        m = tracking_metrics(tr, after)
        print(f"{label:32s} {m['max_tracking']:10.4g} {m['rms_tracking']:10.4g} {m['max_observer']:12.4g} "
              f"{m['max_u']:8.3g} {m['wall_time']:9.2f}")
    written = plot_comparison(runs, out, stem="demo_tracking")
    print("\nplots: " + ", ".join(str(p) for p in written))
    if not args.no_certify:
        cert = _certificate(design, out)
        _validation(design, cert, out)
        _export(design, cert, out)
    _print_notebooks()
    return 0


def _certificate(design, out):
    from ncskit.simulation.validation import RADII
    from ncskit.verification import certify

    cert = certify(design)
    failed = cert.failed()
    print(f"\ncertificate: {len(cert.checks) - len(failed)}/{len(cert.checks)} checks pass "
          f"({'PASSED' if cert.passed else 'FAILED: ' + ', '.join(c.name for c in failed)}), "
          f"{cert.wall_time:.1f} s")
    print("  radii: " + ", ".join(f"{k} {cert.radii[k]:.4g}" for k in RADII))
    path = out.claim("certificate.json")
    path.write_text(cert.to_json())
    print(f"  written to {path} (all checks: `ncskit certify FILE`)")
    return cert


def _validation(design, cert, out):
    from ncskit.simulation.plots import plot_run
    from ncskit.simulation.report import validation_step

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
    p = sub.add_parser("demo", help="run the pendulum benchmark with every predictor and plot it")
    p.add_argument("design", nargs="?", help="design TOML (default: the shipped pendulum design)")
    p.add_argument("--out", default="ncskit-out", help="output directory (default ./ncskit-out)")
    p.add_argument("--force", action="store_true", help="overwrite files that ncskit did not write")
    p.add_argument("--no-certify", action="store_true", help="skip the certificate, its validation and the C export")
    p.set_defaults(func=run)
