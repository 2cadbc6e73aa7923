"""Learning benchmark: does the online NN recover what the nominal prior misses on a family of plants?

A *family* is a box of plant parameters around the design's nominal plant (``--family m=0.08,0.15 l=0.4,0.6``,
the default for the pendulum). The benchmark takes the corners of the box and ``--members`` members drawn
uniformly (seeded), and runs each member's plant under three controllers on the design's own scenario:

- **on**: the design as given (prior W0 from the nominal plant, weights tuned online);
- **off**: the same with ``adaptation.gamma = 0`` (the fixed nominal prior, no learning);
- **oracle**: the true-model predictor of the member's own f and g (``predictor.kind = "true_model"``).

The controller never sees the member's parameters: only the simulated plant changes (as in
``bench/tracking.py --robustness``). The figure is the steady-state max|y - y_d(t - T)| for t >= ``--after``.
These are measurements, not certified bounds: the certificate covers the nominal plant only.

Machine-readable lines::

    LEARNING member=<k> on=<e> off=<e> oracle=<e>      one per member (corners first, then the random draws)
    LEARNING_GAP_CLOSED <r>        median over the corners of (off - on) / (off - oracle)
    LEARNING_RATIO_TO_ORACLE <r>   max over the members of on / oracle
    LEARNING_PRIOR_LOSS <r>        min over the corners of off / oracle (how much the fixed prior loses)

With ``--out DIR`` it writes ``learning_weights.png/pdf`` (||W(t) - W0|| of the corner members) and
``learning_model.png/pdf`` (the learned f_hat and g_hat against the true f and g of the worst corner along the
x1 axis of Omega, the other coordinates at 0, after the run), into DIR (never into the repository).

Usage: ``.venv/bin/python bench/learning.py [--design examples/pendulum.toml] [--family m=0.08,0.15 l=0.4,0.6]
[--members 20] [--seed 0] [--t-final 20] [--after 10] [--out DIR]``.
"""
from __future__ import annotations

import argparse
import itertools
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEFAULT_FAMILY = {"pendulum": {"m": (0.08, 0.15), "l": (0.4, 0.6)}}
"""The family each shipped plant is measured over when ``--family`` is not given."""


@dataclass(frozen=True)
class Member:
    """One plant of the family: its label and the parameters that differ from the nominal ones."""

    label: str
    params: dict


def parse_family(items, design) -> dict:
    """``["m=0.08,0.15", ...]`` -> ``{"m": (0.08, 0.15)}``, each a parameter of the design's plant, lo <= hi.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> parse_family(["m=0.08,0.15"], pendulum_design())
    {'m': (0.08, 0.15)}
    """
    known = design.plant.params
    family = {}
    for item in items:
        name, _, rest = item.partition("=")
        try:
            lo, hi = (float(v) for v in rest.split(","))
        except ValueError:
            raise SystemExit(f"--family {item!r}: need name=lo,hi") from None
        if name not in known:
            raise SystemExit(f"--family {item!r}: {name!r} is not a parameter of plant {design.plant.name!r} "
                             f"(known: {sorted(known)})")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise SystemExit(f"--family {item!r}: need finite lo <= hi")
        family[name] = (lo, hi)
    return family


def members(family: dict, count: int, seed: int) -> list:
    """The corners of the box (2^k of them), then ``count`` members drawn uniformly with ``seed``.

    Examples
    --------
    >>> [m.label for m in members({"m": (0.08, 0.15)}, 1, 0)]
    ['corner m=0.08', 'corner m=0.15', 'random 0']
    """
    names = sorted(family)
    out = [Member("corner " + " ".join(f"{n}={v:g}" for n, v in zip(names, corner)), dict(zip(names, corner)))
           for corner in itertools.product(*(family[n] for n in names))]
    rng = np.random.default_rng(seed)
    for k in range(count):
        out.append(Member(f"random {k}", {n: float(rng.uniform(*family[n])) for n in names}))
    return out


def member_designs(design, member: Member) -> dict:
    """The three controllers on the member's plant: ``on``, ``off`` (gamma = 0) and ``oracle`` (true model)."""
    plant = design.with_(plant={"params": {**design.plant_settings.params, **member.params}})
    return {"on": plant, "off": plant.with_(adaptation={"gamma": 0.0}),
            "oracle": plant.with_(predictor={"kind": "true_model"})}


def run_member(design, member: Member, t_final: float, after: float, backend: str = "vm") -> dict:
    """Steady-state max|e| of the three controllers, and the ``on`` run (with its controller states)."""
    from ncskit.simulation.networked import simulate, tracking_metrics

    out, runs = {}, {}
    for key, d in member_designs(design, member).items():
        traj = simulate(d, t_final, backend=backend, return_states=(key == "on"))
        out[key] = tracking_metrics(traj, after)["max_tracking"]
        runs[key] = traj
    return {"errors": out, "on": runs["on"], "design": member_designs(design, member)["on"]}


def summary(results: list, corners: int) -> dict:
    """The three summary figures from ``[(label, errors), ...]`` (corners first).

    Examples
    --------
    >>> r = [("a", {"on": 2.0, "off": 3.0, "oracle": 1.0}), ("b", {"on": 1.5, "off": 2.0, "oracle": 1.0})]
    >>> s = summary(r, corners=2)
    >>> s["gap_closed"], s["ratio_to_oracle"], s["prior_loss"]
    (0.5, 2.0, 2.0)
    """
    gaps = [(e["off"] - e["on"]) / (e["off"] - e["oracle"]) if e["off"] > e["oracle"] else float("nan")
            for _, e in results[:corners]]
    return {"gap_closed": float(np.nanmedian(gaps)) if not all(math.isnan(g) for g in gaps) else float("nan"),
            "ratio_to_oracle": max(e["on"] / e["oracle"] for _, e in results),
            "prior_loss": min(e["off"] / e["oracle"] for _, e in results[:corners])}


def _plots(design, corner_runs: list, out: Path) -> list:
    import casadi as ca
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ncskit.design.closed_loop import controller_layout
    from ncskit.design.model import NNModel

    written = []
    W0 = np.asarray(design.prior, float)
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, run in corner_runs:
        W = controller_layout(run["design"]).get(run["on"].ctrl, "W")
        ax.semilogy(run["on"].t, np.linalg.norm(W - W0, axis=1) + 1e-16, lw=0.9, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\|\hat W(t) - W_0\|$")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    for fmt in ("png", "pdf"):
        fig.savefig(out / f"learning_weights.{fmt}", dpi=120)
        written.append(out / f"learning_weights.{fmt}")
    plt.close(fig)

    label, run = max(corner_runs, key=lambda item: item[1]["errors"]["on"] / item[1]["errors"]["oracle"])
    d = run["design"]
    W_end = controller_layout(d).get(run["on"].ctrl, "W")[-1]
    learned, prior = NNModel(d, ca.DM(W_end)), NNModel(d, ca.DM(W0))
    lo, hi = d.plant.omega.lo[0], d.plant.omega.hi[0]
    xs = np.linspace(lo, hi, 121)
    f_true, g_true = d.plant.f_function(), d.plant.g_function()
    rows = {"true": [], "learned": [], "prior": []}
    for x1 in xs:
        x = ca.DM([x1] + [0.0] * (d.n - 1))
        rows["true"].append((float(f_true(x)), float(g_true(x))))
        rows["learned"].append((float(learned.f_hat(x)), float(learned.g_hat(x))))
        rows["prior"].append((float(prior.f_hat(x)), float(prior.g_hat(x))))
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for key, style in (("true", "k-"), ("prior", "C1--"), ("learned", "C0-")):
        values = np.array(rows[key])
        axes[0].plot(xs, values[:, 0], style, lw=1.0, label=key)
        axes[1].plot(xs, values[:, 1], style, lw=1.0, label=key)
    axes[0].set_ylabel("f(x1, 0)")
    axes[1].set_ylabel("g(x1, 0)")
    axes[1].set_xlabel("x1")
    axes[0].set_title(f"{label}: learned after {run['on'].t[-1] + d.timing.h:g} s", fontsize=9)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    for fmt in ("png", "pdf"):
        fig.savefig(out / f"learning_model.{fmt}", dpi=120)
        written.append(out / f"learning_model.{fmt}")
    plt.close(fig)
    return written


def main(argv=None) -> int:
    """Run the benchmark and print its lines (see the module docstring)."""
    from ncskit.design import load_design

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--design", default="examples/pendulum.toml")
    parser.add_argument("--family", nargs="*", default=None, metavar="NAME=LO,HI")
    parser.add_argument("--members", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--t-final", type=float, default=20.0)
    parser.add_argument("--after", type=float, default=10.0)
    parser.add_argument("--backend", default="vm", choices=("vm", "compiled"))
    parser.add_argument("--out", default=None, help="folder for the plots (created; never inside the repository)")
    args = parser.parse_args(argv)
    design = load_design(args.design)
    if args.family is None:
        if design.plant.name not in DEFAULT_FAMILY:
            raise SystemExit(f"--family: plant {design.plant.name!r} has no default family; give NAME=LO,HI")
        family = DEFAULT_FAMILY[design.plant.name]
    else:
        family = parse_family(args.family, design)
    if args.members < 0 or not args.t_final > args.after >= 0:
        raise SystemExit("need --members >= 0 and --t-final > --after >= 0")
    out = None
    if args.out:
        out = Path(args.out).resolve()
        if Path(__file__).resolve().parents[1] in (out, *out.parents):
            raise SystemExit(f"--out {args.out}: inside the repository; give a folder outside it")
        out.mkdir(parents=True, exist_ok=True)
    chosen = members(family, args.members, args.seed)
    corners = 2 ** len(family)
    print(f"# design {args.design} ({design.hash[:12]}), family {family}, {len(chosen)} members "
          f"({corners} corners), {args.t_final:g} s runs, max|e| for t >= {args.after:g} s, backend {args.backend}")
    print("# empirical: the certificate covers the nominal plant only")
    results, corner_runs = [], []
    start = time.perf_counter()
    for k, member in enumerate(chosen):
        run = run_member(design, member, args.t_final, args.after, args.backend)
        e = run["errors"]
        results.append((member.label, e))
        if k < corners:
            corner_runs.append((member.label, run))
        print(f"LEARNING member={k} on={e['on']:.6g} off={e['off']:.6g} oracle={e['oracle']:.6g}  # {member.label}",
              flush=True)
    s = summary(results, corners)
    print(f"LEARNING_GAP_CLOSED {s['gap_closed']:.4g}")
    print(f"LEARNING_RATIO_TO_ORACLE {s['ratio_to_oracle']:.4g}")
    print(f"LEARNING_PRIOR_LOSS {s['prior_loss']:.4g}")
    print(f"# {time.perf_counter() - start:.0f} s")
    if out is not None:
        for path in _plots(design, corner_runs, out):
            print(f"# wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
