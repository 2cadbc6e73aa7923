"""``ncskit certify FILE [--json OUT] [--force] [--rho R1,R2,...]``: every proof condition as a table; exit 1 when any
fails."""
from __future__ import annotations

import math
from pathlib import Path


def _fmt(v: float) -> str:
    if isinstance(v, float) and (math.isinf(v) or math.isnan(v)):
        return str(v)
    return f"{v:.5g}"


def run(args) -> int:
    from ncskit.design import load_design
    from ncskit.export import OutputDir
    from ncskit.verification import certify

    design = load_design(args.design)
    target = None
    if args.json:
        out = Path(args.json)
        if out.is_dir():
            raise ValueError(f"--json {args.json!r} is a directory; give a file name")
        target = OutputDir(out.parent if str(out.parent) else ".", overwrite=args.force).claim(out.name)
    cert = certify(design, starts=args.starts)
    print(f"ncskit certify: {args.design} (design {design.hash[:12]}, plant {design.plant.name}, "
          f"T = {design.timing.T * 1e3:g} ms, h = {design.timing.h * 1e3:g} ms)")
    header = f"{'check':28s} {'result':6s} {'value':>12s}    {'threshold':<12s} {'eq.':7s}"
    print(header)
    print("-" * len(header))
    for c in cert.checks:
        # "value < inf" is a feasibility check: the value is finite exactly when the LMI was solved
        relation, threshold = ("", "(feasible)") if c.threshold == math.inf and c.relation == "<" else \
            (c.relation, _fmt(c.threshold))
        print(f"{c.name:28s} {'pass' if c.passed else 'FAIL':6s} {_fmt(c.value):>12s} {relation:2s} "
              f"{threshold:<12s} {c.equation:7s}")
        if not c.passed:
            print(f"    {c.explanation}")
    print("\nradii: " + ", ".join(f"{k} {_fmt(v)}" for k, v in cert.radii.items()))
    print(f"V' <= -alpha V + beta with alpha = {_fmt(cert.alpha)}, beta = {_fmt(cert.beta)}; "
          f"certify took {cert.wall_time:.2f} s")
    failed = cert.failed()
    print(f"\n{'PASSED' if cert.passed else 'FAILED'}: {len(cert.checks) - len(failed)}/{len(cert.checks)} checks pass"
          + ("" if cert.passed else " (failed: " + ", ".join(c.name for c in failed) + ")"))
    if target is not None:
        target.write_text(cert.to_json())
        print(f"certificate: {target}")
    if args.rho:
        from ncskit.verification import radius_curve

        try:
            rhos = [float(r) for r in args.rho.split(",")]
        except ValueError:
            raise ValueError(f"--rho {args.rho!r}: need comma-separated numbers, e.g. 0.001,0.005,0.01") from None
        print("\nradii vs the ball radius rho (ball around the design's prior):")
        print(f"{'rho':>8s} {'delta_bar':>10s} {'observer':>10s} {'prediction':>11s} {'tracking':>10s}  verdict")
        for row in radius_curve(design, rhos, starts=args.starts):
            verdict = "pass" if row["passed"] else "fails " + ", ".join(row["failed"])
            print(f"{row['rho']:8.4g} {row['delta_bar']:10.4g} {row['observer']:10.4g} {row['prediction']:11.4g} "
                  f"{row['tracking']:10.4g}  {verdict}")
    return 0 if cert.passed else 1


def register(sub) -> None:
    p = sub.add_parser("certify", help="check every condition of the proof (docs/theory.md) for a design file")
    p.add_argument("design", help="design TOML, e.g. examples/pendulum.toml")
    p.add_argument("--json", metavar="OUT", help="write the certificate as JSON to OUT")
    p.add_argument("--force", action="store_true", help="overwrite OUT even if ncskit did not write it")
    p.add_argument("--starts", type=int, default=10, help="IPOPT starts per counterexample search (default 10)")
    p.add_argument("--rho", metavar="R1,R2,...", help="also print the radii for these ball radii rho")
    p.set_defaults(func=run)
