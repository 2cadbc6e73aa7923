"""``ncskit simulate FILE``: baselines, certificate validation, Monte Carlo, plots, npz and summary."""
from __future__ import annotations

import json
import re


def _key(label: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_")


def run(args) -> int:
    import numpy as np

    from ncskit.design import load_design
    from ncskit.export import OutputDir
    from ncskit.simulation.baselines import baseline_table, run_baselines
    from ncskit.simulation.plots import plot_comparison, plot_mc_envelope, plot_run
    from ncskit.simulation.report import validation_step
    from ncskit.simulation.scenario import named_scenario
    from ncskit.verification.certificate import ERROR_RADII

    if args.mc is not None and args.mc < 0:
        raise ValueError(f"--mc {args.mc}: the number of runs must be >= 0")
    design = load_design(args.design)
    certificate = None
    if args.certificate:
        from pathlib import Path

        from ncskit.verification import Certificate

        path = Path(args.certificate)
        if not path.is_file():
            raise ValueError(f"--certificate {args.certificate!r}: no such file")
        certificate = Certificate.from_json(path.read_text(), design=design)
    scenario = named_scenario(design, args.scenario, args.t_final, args.seed)
    scenario.check(design)
    single = "vm" if args.backend == "auto" else args.backend
    out = OutputDir(args.out, overwrite=args.force)
    print(f"ncskit simulate: design {design.hash[:12]} ({design.plant.name}, predictor {design.predictor.kind}), "
          f"scenario {scenario.name!r} ({scenario.disturbance.kind} disturbance, seed {scenario.seed}), "
          f"{scenario.t_final:g} s, T = {design.timing.T * 1e3:g} ms, h = {design.timing.h * 1e3:g} ms")

    step = validation_step(design, certificate, scenario=scenario, backend=single)
    base = run_baselines(design, scenario, backend=single, progress=True)
    table = baseline_table(base)
    print("\n" + table)
    print("\ncertificate validation on the design's own run (" + step.note + "):")
    val_lines = step.lines()
    for line in val_lines:
        print("  " + line)

    summary = [f"# ncskit simulate: {design.plant.name}, design {design.hash[:12]}", "",
               f"scenario: `{json.dumps(scenario.to_dict())}`", "", "## Baselines", "", "```", table, "```", "",
               "## Certificate validation (" + step.note + ")", "", "```", *val_lines, "```", ""]

    cc_line = None
    if args.crosscheck:
        from ncskit.simulation.crosscheck import crosscheck

        cc = crosscheck(design, step.trajectory, closed_loop=True, reference=scenario.reference)
        cc_line = cc.summary()
        print("\n" + cc_line)
        summary += ["## CVODES cross-check", "", cc_line, ""]

    arrays = {}
    for label, tr in [("design", step.trajectory)] + list(base.trajectories.items()):
        k = _key(label)
        for field in ("t", "x", "xi_hat", "x_p", "u", "u_applied", "y_m", "y_tilde", "W_norm", "x_delayed_ref",
                      "disturbance"):
            arrays[f"{k}/{field}"] = getattr(tr, field)
    if step.validation is not None and step.validation.lyapunov.applicable:
        arrays["design/V"] = step.validation.lyapunov.V
        arrays["design/V_bound"] = step.validation.lyapunov.bound

    written = []
    mc_lines = []
    if args.mc:
        from ncskit.simulation.monte_carlo import monte_carlo, validate_monte_carlo

        mc_backend = "compiled" if args.backend == "auto" else args.backend
        mc = monte_carlo(design, args.mc, t_final=scenario.t_final, seed=scenario.seed, threads=args.threads,
                         backend=mc_backend, processes=args.processes)
        dist = mc.disturbance
        centre = [float(v) for v in design.x0]
        mc_what = (f"x0 uniform in the ball of radius {design.scenario.initial_radius:g} around {centre}, "
                   f"{dist['kind']} disturbance |d| <= {dist['amplitude']:g} (cut-off {dist['omega']:g} rad/s), "
                   f"one seed per run from seed {scenario.seed}")
        print(f"\nMonte Carlo: {mc.runs} runs ({int(mc.diverged.sum())} diverged), {mc.wall_time:.1f} s wall "
              f"on {mc.threads} threads ({mc_backend}); {mc_what}")
        arrays["mc/t"] = mc.t
        arrays["mc/x0"] = mc.x0
        arrays["mc/seeds"] = mc.seeds
        arrays["mc/diverged"] = mc.diverged
        for name, env in mc.envelopes.items():
            arrays[f"mc/{name}"] = env
        radii = None
        if step.certificate is not None:
            for line in (r.line() for r in validate_monte_carlo(mc, step.certificate).values()):
                mc_lines.append(line)
                print("  " + line)
            radii = {k: float(v) for k, v in step.certificate.radii.items()}
        else:
            mc_lines = [f"{n:10s} conservatism ratio: not computed ({step.note})"
                        for n in ERROR_RADII]
            for line in mc_lines:
                print("  " + line)
        summary += ["## Monte Carlo", "", f"{mc.runs} runs, {int(mc.diverged.sum())} diverged, "
                    f"{mc.wall_time:.1f} s on {mc.threads} threads; {mc_what}", "", "```", *mc_lines, "```", ""]
        written += plot_mc_envelope(mc, out, radii)

    npz = out.claim("trajectories.npz")
    np.savez_compressed(npz, **arrays)
    written.append(npz)
    written += plot_run(step.trajectory, out, "run", step.validation)
    written += plot_comparison(base.trajectories, out, "baselines", formats=("png", "pdf"))
    if step.validation is not None:
        vpath = out.claim("validation.json")
        vpath.write_text(json.dumps(step.validation.to_dict(), indent=1, default=float))
        written.append(vpath)
    summary += ["## Files", ""] + [f"- {p.name}" for p in written] + ["- summary.md"]
    spath = out.claim("summary.md")
    spath.write_text("\n".join(summary) + "\n")
    written.append(spath)
    print("\nwrote: " + ", ".join(str(p) for p in written))
    return 0


def register(sub) -> None:
    from ncskit.simulation.scenario import SCENARIO_NAMES

    p = sub.add_parser("simulate", help="simulate a design: baselines, certificate validation, Monte Carlo, plots")
    p.add_argument("design", help="design TOML file")
    p.add_argument("--scenario", default="default", choices=SCENARIO_NAMES,
                   help="disturbance scenario (default: the design's own)")
    p.add_argument("--seed", type=int, default=None, help="scenario and Monte Carlo seed (default: the design's)")
    p.add_argument("--t-final", type=float, default=None, help="horizon in seconds (default: the design's)")
    p.add_argument("--mc", type=int, default=None, metavar="N",
                   help="also run an N-trajectory Monte Carlo (random x0 in the certified initial ball, bounded "
                        "band-limited random disturbances, seeded)")
    p.add_argument("--threads", type=int, default=2, help="Monte Carlo threads (CasADi map, default 2)")
    p.add_argument("--processes", type=int, default=1, help="Monte Carlo worker processes (forked, default 1)")
    p.add_argument("--certificate", default=None, help="certificate JSON (default: certify the design)")
    p.add_argument("--backend", default="auto", choices=("auto", "vm", "compiled"),
                   help="auto: CasADi VM for single runs, compiled C for the Monte Carlo")
    p.add_argument("--crosscheck", action="store_true", help="CVODES cross-check of the design's run")
    p.add_argument("--out", default="ncskit-out", help="output directory (default ./ncskit-out)")
    p.add_argument("--force", action="store_true", help="overwrite files that ncskit did not write")
    p.set_defaults(func=run)
