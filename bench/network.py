"""Network robustness benchmark (EMPIRICAL): tracking error under packet loss and delay jitter.

The design (default ``examples/pendulum.toml``) runs its own scenario (20 s) through the time-stamped loop of
``simulate(..., network=...)`` over a grid of networks, the same on both channels:

- loss rate p (0-30 %), independent (``bernoulli``) or bursty (``gilbert_elliott``, mean burst ``--burst``
  packets);
- jitter j (0-50 % of T): each packet's delay is drawn uniformly from [T, T + j T] (multiples of h), T the
  design's nominal delay of that channel; the receiver keeps the newest packet.

For each point it prints::

    NETWORK kind=<bernoulli|gilbert_elliott> loss=<p> jitter=<j> max_e=<e> ratio_to_nominal=<r>

max_e is the steady-state tracking error max |y - y_d(t - T_ca)| over t >= ``--after`` s, averaged over
``--seeds`` seeded realisations of the network, and r = max_e / max_e of the same design without a network
(constant delays, no loss). Then the two targets::

    TARGET bernoulli loss=0.1 jitter=0.2 ratio=<r> bound=1.25 <met|missed>
    TARGET gilbert_elliott doubling_loss=<p> bound=0.3 <met|missed>

the second being the loss rate (zero jitter, linear interpolation between grid points, the grid extended past
30 % until the ratio reaches 2) at which the error of bursty loss doubles. These are measured curves, not
bounds: the certificate (``ncskit certify``) covers constant delays only. A plot of ratio against loss (one
line per jitter, one panel per loss model) is written as PNG and PDF to ``--plot DIR`` (default: a new
temporary directory), never into the repository.

Usage: ``.venv/bin/python bench/network.py [--design FILE] [--seeds N] [--plot DIR] [--quick] [--burst L]
[--kinds bernoulli,gilbert_elliott] [--jitters 0,0.2]``.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from ncskit.design import load_design
from ncskit.simulation.network import NetworkModel
from ncskit.simulation.networked import simulate, tracking_metrics

ROOT = Path(__file__).resolve().parents[1]
KINDS = ("bernoulli", "gilbert_elliott")
LOSSES = (0.0, 0.05, 0.1, 0.2, 0.3)
JITTERS = (0.0, 0.1, 0.2, 0.3, 0.5)
DOUBLING_LOSSES = (0.4, 0.5, 0.6, 0.7, 0.8)
"""Loss rates past the grid tried (Gilbert-Elliott, zero jitter) until the error doubles (0.8 is the most a mean
burst of 4 packets allows)."""


def network_design(design, kind: str, loss: float, jitter: float, burst: float):
    """``design`` with loss ``loss`` on both channels and delays up to (1 + jitter) times the nominal ones."""
    h, tm = design.timing.h, design.timing
    bounds = {f"T_{c}_max": round(nominal * (1.0 + jitter) / h) * h
              for c, nominal in (("sc", tm.sensor_delay), ("ca", tm.actuator_delay))}
    table = {**bounds, "sc_loss": loss, "ca_loss": loss, "loss_model": kind}
    if kind == "gilbert_elliott":
        table["burst"] = burst
    return design.with_(network=table)


def max_error(design, seeds: int, after: float, net_design=None) -> float:
    """Mean over ``seeds`` realisations of max |e| for t >= after (``net_design`` None: no network)."""
    if net_design is None:
        return tracking_metrics(simulate(design), after)["max_tracking"]
    model = NetworkModel.from_design(net_design)
    N = design.timing.sample_times(design.scenario.t_final).size
    errors = [tracking_metrics(simulate(net_design, network=model.realise(N, seed)), after)["max_tracking"]
              for seed in range(seeds)]
    return float(np.mean(errors))


def doubling_loss(points) -> float | None:
    """The loss at which the ratio first reaches 2, interpolated linearly; None when it never does."""
    points = sorted(points)
    for (p0, r0), (p1, r1) in zip(points, points[1:]):
        if r1 >= 2.0 > r0:
            return p0 + (2.0 - r0) * (p1 - p0) / (r1 - r0)
    return points[0][0] if points and points[0][1] >= 2.0 else None


def plot(results, directory: Path, nominal: float, title: str) -> list[Path]:
    """Ratio against loss, one line per jitter, one panel per loss model; PNG and PDF."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = [kind for kind in KINDS if any(k == kind for k, _, _ in results)]
    fig, axes = plt.subplots(1, len(kinds), figsize=(5.5 * len(kinds), 4.2), sharey=True, squeeze=False)
    axes = axes[0]
    for ax, kind in zip(axes, kinds):
        for jitter in sorted({j for k, _, j in results if k == kind}):
            pts = sorted((p, r) for (k, p, j), (_, r) in results.items() if k == kind and j == jitter)
            ax.plot([100 * p for p, _ in pts], [r for _, r in pts], "o-", label=f"jitter {100 * jitter:g} % of T")
        ax.axhline(1.25, color="grey", ls=":", lw=1)
        ax.axhline(2.0, color="grey", ls="--", lw=1)
        ax.set_title(f"{kind.replace('_', '-')} loss on both channels")
        ax.set_xlabel("loss rate [%]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"max |e| / nominal ({nominal:.4g})")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"EMPIRICAL network robustness: {title} (not covered by the certificate)", fontsize=10)
    fig.tight_layout()
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / "network_robustness.png", directory / "network_robustness.pdf"]
    for path in paths:
        fig.savefig(path, dpi=120)
    plt.close(fig)
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", default=str(ROOT / "examples" / "pendulum.toml"))
    parser.add_argument("--seeds", type=int, default=3, help="network realisations averaged per point")
    parser.add_argument("--after", type=float, default=10.0, help="start of the steady-state window [s]")
    parser.add_argument("--burst", type=float, default=4.0, help="mean Gilbert-Elliott burst length [packets]")
    parser.add_argument("--plot", type=Path, default=None, help="directory for the PNG and PDF (default: a temp dir)")
    parser.add_argument("--quick", action="store_true", help="losses 0, 10, 30 %%, jitters 0, 20 %%, one seed")
    parser.add_argument("--kinds", default=",".join(KINDS), help="loss models, comma-separated")
    parser.add_argument("--jitters", default=None, help="jitters (fractions of T), comma-separated")
    args = parser.parse_args(argv)
    design = load_design(args.design)
    losses, jitters, seeds = LOSSES, JITTERS, args.seeds
    if args.quick:
        losses, jitters, seeds = (0.0, 0.1, 0.3), (0.0, 0.2), 1
    if args.jitters is not None:
        jitters = tuple(float(j) for j in args.jitters.split(","))
    kinds = tuple(args.kinds.split(","))
    if not set(kinds) <= set(KINDS):
        parser.error(f"--kinds {args.kinds!r}: each must be one of {KINDS}")
    start = time.perf_counter()
    nominal = max_error(design, seeds, args.after)
    print(f"# EMPIRICAL robustness curves (the certificate covers constant delays only); design {args.design} "
          f"({design.hash[:12]}), {design.timing.delays_text}, {design.scenario.t_final:g} s runs, steady state "
          f"t >= {args.after:g} s, {seeds} seed(s) per point, Gilbert-Elliott mean burst {args.burst:g} packets")
    print(f"# nominal (constant delays, no loss): max_e={nominal:.6g}")
    results = {}

    def run(kind, loss, jitter):
        e = max_error(design, seeds, args.after, network_design(design, kind, loss, jitter, args.burst))
        results[(kind, loss, jitter)] = (e, e / nominal)
        print(f"NETWORK kind={kind} loss={loss:g} jitter={jitter:g} max_e={e:.6g} ratio_to_nominal={e / nominal:.4f}",
              flush=True)

    for kind in kinds:
        for jitter in jitters:
            for loss in losses:
                run(kind, loss, jitter)
    if not args.quick and "gilbert_elliott" in kinds and 0.0 in jitters:
        for loss in (p for p in DOUBLING_LOSSES if p <= args.burst / (args.burst + 1)):  # past the grid until the bursty-loss error doubles
            if results[("gilbert_elliott", max(p for k, p, j in results if j == 0.0), 0.0)][1] >= 2.0:
                break
            run("gilbert_elliott", loss, 0.0)
    r = results.get(("bernoulli", 0.1, 0.2))
    if r is not None:
        print(f"TARGET bernoulli loss=0.1 jitter=0.2 ratio={r[1]:.4f} bound=1.25 {'met' if r[1] <= 1.25 else 'missed'}")
    ge = [(p, rr) for (k, p, j), (_, rr) in results.items() if k == "gilbert_elliott" and j == 0.0]
    if ge:
        p2 = doubling_loss(ge)
        top = max(p for p, _ in ge)
        if p2 is None:
            verdict = "met" if top >= 0.3 else "not reached"
            print(f"TARGET gilbert_elliott doubling_loss=>{top:g} bound=0.3 {verdict} (the ratio stays below 2 up "
                  f"to {top:g})")
        else:
            print(f"TARGET gilbert_elliott doubling_loss={p2:.3f} bound=0.3 {'met' if p2 >= 0.3 else 'missed'}")
    directory = args.plot if args.plot is not None else Path(tempfile.mkdtemp(prefix="ncskit_network_"))
    for path in plot(results, directory, nominal, f"{Path(args.design).name}, {design.timing.delays_text}"):
        print(f"# plot: {path}")
    print(f"# took {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
