"""``ncskit demo``: the pendulum benchmark with every predictor, a table and plots."""
from __future__ import annotations

import sys

DEMO_METHODS = (
    ("NN rollout", "rollout"),
    ("classic Smith", "smith"),
    ("no compensation", "none"),
    ("true model (oracle baseline)", "true_model"),
)


def run(args) -> int:
    from tqdm import tqdm

    from ncskit.design import load_design, pendulum_design
    from ncskit.output_dir import OutputDir
    from ncskit.simulation.networked import simulate, tracking_metrics
    from ncskit.simulation.plots import plot_comparison

    design = load_design(args.design) if args.design else pendulum_design()
    out = OutputDir(args.out, overwrite=args.force)
    print(f"ncskit demo: plant {design.plant.name}, T = {design.timing.T * 1e3:g} ms each way, "
          f"h = {design.timing.h * 1e3:g} ms, {design.scenario.t_final:g} s, design {design.hash[:12]}")
    runs = {}
    for label, kind in tqdm(DEMO_METHODS, desc="simulating", unit="method", file=sys.stderr):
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
    _print_notebooks()
    return 0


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
    p.set_defaults(func=run)
