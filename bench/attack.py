"""Adversarial validation of a certified design: disturbances of the certified bound chosen to hurt.

For a design file, the certificate is computed (``ncskit.verification.certify``) and the loop is run from
``--runs`` initial states drawn from the certified initial set (``sample_initial_states``: the ball of radius
``scenario.initial_radius`` around x0, the observer started at the design's xhat0) under every attack, each with
|d| <= b_d (the certified bound):

- ``const+`` / ``const-``: d = +-b_d;
- ``square_<P>``: a square wave of amplitude b_d with period P = 2T, 4T, 8T and 1 s;
- ``random``: the band-limited random scenario of the design (``named_scenario(design, "random")``);
- ``bang_s+`` / ``bang_s-``, ``bang_e1+-``, ``bang_e2+-``: feedback attacks d = +-b_d sign(z) with z the sliding
  variable Lambda^T (x(t) - x_d(t - T)), the position error or the velocity error of the true plant, updated every
  ``--chunk`` samples (the loop is advanced chunk by chunk with the compiled backend).

For each certified radius that a run measures (observer ||x(t-T) - xi_hat||, output |y~|, prediction
||x(t+T) - x_p||, sliding |Lambda^T (x - x_d(t-T))|, tracking ||x - x_d(t-T)||) it takes the worst value over
the second half of every run and prints::

    ATTACK radius=<name> certified=<r> worst=<m> ratio=<r/m> escapes=<k> attack=<worst attack>
    ATTACK_ESCAPES <total>

An escape is a run whose error exceeds the certified radius in the second half (the ultimate-bound claim). The
script exits 1 on any escape, 2 when the certificate does not pass (there is nothing to attack).

Usage: ``.venv/bin/python bench/attack.py [FILE] [--runs N] [--t-final S] [--chunk K] [--json OUT]``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from ncskit.design import initial_loop_state, load_design, pendulum_design
from ncskit.design.layout import diag_layout
from ncskit.simulation.compiled import compiled_loop
from ncskit.simulation.scenario import named_scenario, sample_initial_states
from ncskit.verification import certify

RADII = ("observer", "output", "prediction", "sliding", "tracking")


def square(t, period, amplitude):
    """A square wave of the given period, +amplitude on the first half of each period."""
    return np.where(np.mod(t, period) < 0.5 * period, amplitude, -amplitude)


def open_loop_attacks(design, t):
    """Attack name -> the disturbance samples (those that do not depend on the loop's state)."""
    b, T = float(design.plant.b_d), float(design.timing.T)
    out = {"const+": np.full(t.size, b), "const-": np.full(t.size, -b)}
    for label, period in (("2T", 2 * T), ("4T", 4 * T), ("8T", 8 * T), ("1s", 1.0)):
        if period > 0:
            out[f"square_{label}"] = square(t, period, b)
    sc = named_scenario(design, "random", t_final=float(t.size * design.timing.h))
    D = np.asarray(sc.disturbance_samples(design), float)
    if D.shape == t.shape:
        out["random"] = np.clip(D, -b, b)
    return out


FEEDBACK = {"bang_s": "s", "bang_e1": "e1", "bang_e2": "e2"}


def run_loop(design, x0, R, D=None, feedback=None, chunk=5):
    """Run the compiled loop from plant state x0; D given, or d = sign * b_d sign(z) chunk by chunk."""
    loop = compiled_loop(design)
    n, N = design.n, R.shape[1]
    state = initial_loop_state(design, x0, design.xhat0)
    lay = diag_layout(n)
    if feedback is None:
        _, G = loop.run(state, R, D)
        return lay.get(np.asarray(G).T, "x"), lay.get(np.asarray(G).T, "xi_hat"), \
            lay.get(np.asarray(G).T, "x_p"), lay.get(np.asarray(G).T, "y_tilde")[:, 0], D
    which, sign = feedback
    b = float(design.plant.b_d)
    lam = np.asarray(design.controller.Lambda, float)
    m = design.timing.m
    xs, xis, xps, yts, ds = [], [], [], [], []
    x_now = np.asarray(x0, float)
    for k0 in range(0, N, chunk):
        k1 = min(N, k0 + chunk)
        # the reference the plant is compared with: x_d(t - T), the column m samples back
        ref = R[:n, max(k0 - m, 0)]
        err = x_now - ref
        z = {"s": float(lam @ err), "e1": float(err[0]), "e2": float(err[1] if n > 1 else err[0])}[which]
        d = np.full(k1 - k0, sign * b * (1.0 if z >= 0 else -1.0))
        state, G = loop.run(state, R[:, k0:k1], d)
        state = np.asarray(state).ravel()
        G = np.asarray(G).T
        xs.append(lay.get(G, "x"))
        xis.append(lay.get(G, "xi_hat"))
        xps.append(lay.get(G, "x_p"))
        yts.append(lay.get(G, "y_tilde")[:, 0])
        ds.append(d)
        x_now = xs[-1][-1]
    return np.vstack(xs), np.vstack(xis), np.vstack(xps), np.concatenate(yts), np.concatenate(ds)


def errors(design, t, x, xi_hat, x_p, y_tilde):
    """Radius name -> error signal of one run (NaN where undefined)."""
    n, m, N = design.n, design.timing.m, t.size
    xd = design.reference.vector(t - design.timing.T, n)[:n].T
    obs = np.full(N, np.nan)
    obs[m:] = np.linalg.norm(x[: N - m] - xi_hat[m:], axis=1)
    pred = np.full(N, np.nan)
    pred[: N - m] = np.linalg.norm(x[m:] - x_p[: N - m], axis=1)
    e = x - xd
    return {"observer": obs, "output": np.abs(y_tilde), "prediction": pred,
            "sliding": np.abs(e @ np.asarray(design.controller.Lambda, float)),
            "tracking": np.linalg.norm(e, axis=1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("design", nargs="?", help="design TOML (default: the shipped pendulum)")
    ap.add_argument("--runs", type=int, default=200, help="initial states from the certified set (default 200)")
    ap.add_argument("--t-final", type=float, default=None, help="seconds per run (default: the design's)")
    ap.add_argument("--chunk", type=int, default=5, help="samples between updates of a feedback attack")
    ap.add_argument("--json", help="write the table as JSON here")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.chunk < 1:
        print("attack: --runs and --chunk must be >= 1", file=sys.stderr)
        return 2
    design = load_design(args.design) if args.design else pendulum_design()
    start = time.perf_counter()
    cert = certify(design)
    print(f"design {design.hash[:12]}: certificate {'PASSED' if cert.passed else 'FAILED'} "
          f"({time.perf_counter() - start:.1f} s)", flush=True)
    if not cert.passed:
        print("attack: the certificate does not pass; there is nothing to attack", file=sys.stderr)
        return 2
    t_final = design.scenario.t_final if args.t_final is None else args.t_final
    t = design.timing.sample_times(t_final)
    R = design.reference.vector(t, design.n)
    tail = t >= 0.5 * t_final
    attacks = dict(open_loop_attacks(design, t))
    for name in FEEDBACK:
        attacks[name + "+"] = (FEEDBACK[name], 1.0)
        attacks[name + "-"] = (FEEDBACK[name], -1.0)
    X0 = sample_initial_states(design, args.runs, seed=0)
    worst = {r: (0.0, "") for r in RADII}
    escapes = {r: 0 for r in RADII}
    for name, attack in attacks.items():
        tick = time.perf_counter()
        for x0 in X0:
            if isinstance(attack, tuple):
                x, xi, xp, yt, _ = run_loop(design, x0, R, feedback=attack, chunk=args.chunk)
            else:
                x, xi, xp, yt, _ = run_loop(design, x0, R, D=attack)
            for r, e in errors(design, t, x, xi, xp, yt).items():
                tail_max = float(np.nanmax(np.where(tail, e, np.nan)))
                if not np.isfinite(tail_max):
                    tail_max = math.inf
                if tail_max > worst[r][0]:
                    worst[r] = (tail_max, name)
                if tail_max > cert.radii[r]:
                    escapes[r] += 1
        print(f"  {name}: {args.runs} runs in {time.perf_counter() - tick:.1f} s", flush=True)
    rows = []
    for r in RADII:
        m, which = worst[r]
        c = float(cert.radii[r])
        ratio = c / m if m > 0 else math.inf
        print(f"ATTACK radius={r} certified={c:.4g} worst={m:.4g} ratio={ratio:.3g} escapes={escapes[r]} "
              f"attack={which}")
        rows.append({"radius": r, "certified": c, "worst": m, "ratio": ratio, "escapes": escapes[r],
                     "attack": which})
    total = sum(escapes.values())
    print(f"ATTACK_ESCAPES {total}")
    if args.json:
        with open(args.json, "x") as fh:  # never over an existing file
            json.dump({"design": design.hash, "runs": args.runs, "t_final": t_final, "rows": rows}, fh, indent=1)
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
