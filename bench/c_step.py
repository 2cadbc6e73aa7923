"""Speed of the exported C controller step: ``ncs_step`` per call against a flop-count limit.

    .venv/bin/python bench/c_step.py [--calls 100000] [--repeats 3] [--cflags "-O2"] [--out bench/c_step.json]

For the pendulum design with the classic Smith predictor and with the rollout (m = 50):

1. export the controller (double) with ``ncskit.export.export_c``;
2. build a driver. For the rollout (the shipped design) it first runs the closed loop (controller, both delay
   lines, generated plant) for ``calls`` steps and records the controller's inputs, then resets the controller
   and times ``calls`` ``ncs_step`` calls replaying those inputs, so the timed calls see exactly the closed-loop
   states. Classic Smith is timed on the same recorded inputs: in its own loop it can leave Omega on the shipped
   design, and there exp underflows into subnormal numbers, whose slow path would dominate the timing;
3. count the step's floating-point operations from the CasADi graph (``ncskit.export.operation_counts`` over the
   instruction list of the code-generated SX Function);
4. measure this CPU's scalar floating-point throughput (independent mul/add chains, the same C flags) and the
   cost of one libm ``exp``, and report time per step against

   - the **flop-count limit**: flops / measured scalar throughput (every operation, exp included, as one flop);
   - a **cost-model limit**: arithmetic / throughput + (number of exp calls) x (measured time of one exp).

Timings are process CPU time (``CLOCK_PROCESS_CPUTIME_ID``: time descheduled by other programs on a shared
machine does not count, their cache pollution does), minima over ``repeats``; the figures go to stdout and, as
JSON, to ``--out``.
"""
from __future__ import annotations

import argparse
import json
import platform
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "ncs_controller.h"
#include "plant.h"

static double now(void) { struct timespec ts; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }

/* bench_driver calls repeats FILE record|replay
 * record: run this controller's closed loop for `calls` steps, write its inputs (y_m, ref) to FILE, time replay;
 * replay: read the inputs from FILE (recorded by another controller's loop) and time them. */
int main(int argc, char **argv)
{
    long calls = strtol(argv[1], NULL, 10), repeats = strtol(argv[2], NULL, 10), k, r, errors = 0;
    int record = strcmp(argv[4], "record") == 0;
    double *in = malloc(sizeof(double) * calls * (NCS_N + 2)), best = 1e300, sink = 0;
    ncs_state s;
    ncs_real u;
    int i;
    FILE *fp;
    if (record) {
        static const double x0[NCS_N] = NCS_SCENARIO_X0;
        double x[NCS_N], xn[NCS_N], yline[NCS_M > 0 ? NCS_M : 1], uline[NCS_M > 0 ? NCS_M : 1];
        ncs_init(&s);
        for (i = 0; i < NCS_N; ++i) x[i] = x0[i];
        for (i = 0; i < (NCS_M > 0 ? NCS_M : 1); ++i) { yline[i] = x0[0]; uline[i] = 0; }
        for (k = 0; k < calls; ++k) {
            double t = k * NCS_H, d = NCS_SCENARIO_D_AMPLITUDE * sin(NCS_SCENARIO_D_OMEGA * t), ua, *row = in + k * (NCS_N + 2);
            const double *arg[ncs_plant_step_SZ_ARG]; double *res[ncs_plant_step_SZ_RES];
            casadi_int iw[ncs_plant_step_SZ_IW + 1]; double w[ncs_plant_step_SZ_W + 1];
            for (i = 0; i <= NCS_N; ++i)
                row[1 + i] = NCS_REF_AMPLITUDE * pow(NCS_REF_OMEGA, i) * sin(NCS_REF_OMEGA * t + i * 3.141592653589793 / 2);
            row[0] = NCS_M > 0 ? yline[NCS_M - 1] : x[0];
            if (ncs_step(&s, row[0], row + 1, &u) != NCS_OK) { fprintf(stderr, "step %ld failed\n", k); return 1; }
            ua = NCS_M > 0 ? uline[NCS_M - 1] : u;
            arg[0] = x; arg[1] = &ua; arg[2] = &d; res[0] = xn;
            ncs_plant_step(arg, res, iw, w, 0);
            for (i = NCS_M - 1; i > 0; --i) { yline[i] = yline[i - 1]; uline[i] = uline[i - 1]; }
            if (NCS_M > 0) { yline[0] = x[0]; uline[0] = u; }
            for (i = 0; i < NCS_N; ++i) x[i] = xn[i];
        }
        fp = fopen(argv[3], "wb");
        if (!fp || fwrite(in, sizeof(double), calls * (NCS_N + 2), fp) != (size_t)(calls * (NCS_N + 2))) return 1;
        fclose(fp);
    } else {
        fp = fopen(argv[3], "rb");
        if (!fp || fread(in, sizeof(double), calls * (NCS_N + 2), fp) != (size_t)(calls * (NCS_N + 2))) return 1;
        fclose(fp);
    }
    for (r = 0; r < repeats; ++r) {        /* timed: ncs_step only */
        double t0, t1;
        ncs_init(&s);
        errors = 0;
        t0 = now();
        for (k = 0; k < calls; ++k) {
            const double *row = in + k * (NCS_N + 2);
            errors += ncs_step(&s, row[0], row + 1, &u) != NCS_OK;
            sink += u;
        }
        t1 = now();
        if (t1 - t0 < best) best = t1 - t0;
    }
    printf("%.9e %ld %.17g\n", best / calls, errors, sink);
    return 0;
}
"""

PEAK = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
static double now(void) { struct timespec ts; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
/* 8 independent chains in registers; OP is + d or * c. */
#define CHAINS8(OP) do { a0 = a0 OP; a1 = a1 OP; a2 = a2 OP; a3 = a3 OP; a4 = a4 OP; a5 = a5 OP; a6 = a6 OP; a7 = a7 OP; } while (0)
int main(int argc, char **argv)
{
    long n = strtol(argv[1], NULL, 10), k;
    volatile double seed = 1.0;
    double c = seed * 0.999999, d = seed * 1e-7, t0, best[4] = {1e9, 1e9, 1e9, 1e9}, sum = 0;
    double a0, a1, a2, a3, a4, a5, a6, a7, b0, b1, b2, b3, b4, b5, b6, b7;
    int r;
    (void)argc;
    for (r = 0; r < 5; ++r) {
        a0 = seed; a1 = a0 + 1; a2 = a0 + 2; a3 = a0 + 3; a4 = a0 + 4; a5 = a0 + 5; a6 = a0 + 6; a7 = a0 + 7;
        t0 = now();                                                     /* 16 adds per iteration */
        for (k = 0; k < n; ++k) { CHAINS8(+ d); CHAINS8(+ d); }
        t0 = now() - t0; if (t0 < best[0]) best[0] = t0;
        sum += a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
        t0 = now();                                                     /* 16 multiplies per iteration */
        for (k = 0; k < n; ++k) { CHAINS8(* c); CHAINS8(* c); }
        t0 = now() - t0; if (t0 < best[1]) best[1] = t0;
        sum += a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
        b0 = seed; b1 = b0 + 1; b2 = b0 + 2; b3 = b0 + 3; b4 = b0 + 4; b5 = b0 + 5; b6 = b0 + 6; b7 = b0 + 7;
        t0 = now();                                                     /* 8 adds + 8 multiplies */
        for (k = 0; k < n; ++k) {
            CHAINS8(+ d);
            b0 = b0 * c; b1 = b1 * c; b2 = b2 * c; b3 = b3 * c; b4 = b4 * c; b5 = b5 * c; b6 = b6 * c; b7 = b7 * c;
        }
        t0 = now() - t0; if (t0 < best[2]) best[2] = t0;
        sum += a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7 + b0 + b1 + b2 + b3 + b4 + b5 + b6 + b7;
        t0 = now();                                                     /* exp of independent arguments */
        for (k = 0; k < n; ++k) sum += exp(-(double)(k & 1023) * 1e-3 * c);
        t0 = now() - t0; if (t0 < best[3]) best[3] = t0;
    }
    {
        double add = 16.0 * n / best[0], mul = 16.0 * n / best[1], mix = 16.0 * n / best[2], peak = add;
        if (mul > peak) peak = mul;
        if (mix > peak) peak = mix;
        printf("%.9e %.9e %.9e %.9e %.9e %.17g\n", peak, add, mul, mix, best[3] / n, sum);
    }
    return 0;
}
"""


def _run(cmd, **kw):
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{proc.stderr}")
    return proc.stdout


def machine() -> dict:
    """The machine the figures belong to.

    Returns
    -------
    dict
        CPU model, CPU count, caches, SIMD flags (from ``lscpu``), gcc and CasADi versions.
    """
    info = {"python": platform.python_version()}
    lscpu = _run(["lscpu"]) if shutil.which("lscpu") else ""
    for key in ("Model name", "CPU(s)", "Thread(s) per core", "L1d cache", "L2 cache", "Hypervisor vendor"):
        m = re.search(rf"^{re.escape(key)}:\s*(.+)$", lscpu, re.M)
        if m:
            info[key] = m.group(1).strip()
    flags = re.search(r"^Flags:\s*(.+)$", lscpu, re.M)
    if flags:
        info["simd"] = " ".join(f for f in ("sse2", "avx", "avx2", "fma", "avx512f") if f in flags.group(1).split())
    info["gcc"] = _run(["gcc", "--version"]).splitlines()[0]
    import casadi

    info["casadi"] = casadi.__version__
    return info


def bench_case(label, design, calls, repeats, cflags, controller_cflags, work: Path, inputs: Path,
               record: bool) -> dict:
    """Export ``design``, build the timing driver and time ``calls`` ``ncs_step`` calls.

    Parameters
    ----------
    label : str
    design : Design
    calls, repeats : int
        Calls per timed run; the minimum over ``repeats`` runs is reported.
    cflags, controller_cflags : list of str
        Flags for every source, and extra flags for controller.c only.
    work : Path
        Scratch directory.
    inputs : Path
        File of recorded controller inputs (y_m, ref) per step.
    record : bool
        Run this design's own closed loop and record its inputs into ``inputs`` (else replay that file).

    Returns
    -------
    dict
        ``time_per_step_s`` and the step's operation counts (``ncskit.export.operation_counts``).
    """
    from ncskit.export import export_c

    out = work / label.replace(" ", "_")
    res = export_c(design, out, compute_certificate=False)
    (out / "bench_driver.c").write_text(DRIVER)
    exe = out / "bench_driver"
    objs = []
    for src, extra in (("bench_driver.c", []), ("ncs_controller.c", []), ("controller.c", controller_cflags),
                       ("plant.c", [])):
        objs.append(str(out / (src[:-2] + ".o")))
        _run(["gcc", "-std=c99", *cflags, *extra, "-I", str(out), "-c", "-o", objs[-1], str(out / src)])
    _run(["gcc", *cflags, "-o", str(exe), *objs, "-lm"])
    fields = _run([str(exe), str(calls), str(repeats), str(inputs), "record" if record else "replay"]).split()
    per_step, errors = float(fields[0]), int(fields[1])
    ops = res.operations
    return {"label": label, "predictor": design.predictor.kind, "m": design.timing.m,
            "calls": calls, "inputs": "own closed loop" if record else "replayed from the rollout loop",
            "non_ok_steps": errors,
            "time_per_step_s": per_step, "flops": ops["flops"], "arithmetic": ops["arithmetic"],
            "compare": ops["compare"], "transcendental": ops["transcendental"], "by_op": ops["by_op"]}


def main(argv=None) -> int:
    """Run the benchmark (see the module docstring); returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cflags", default="-O2", help='optimisation flags, e.g. "-O3 -march=native"')
    ap.add_argument("--controller-cflags", default="-fno-math-errno -ffp-contract=off",
                    help="extra flags for controller.c only (the export's Makefile default)")
    ap.add_argument("--out", default=None, help="write the figures as JSON here")
    args = ap.parse_args(argv)
    cflags = args.cflags.split()

    from ncskit.design import pendulum_design

    base = pendulum_design()
    # The rollout (the shipped design) runs its closed loop and records the controller inputs; classic Smith is
    # timed on the same inputs (in its own loop it may leave Omega, where exp underflows into slow subnormals).
    cases = [("rollout", base, True), ("classic Smith", base.with_(predictor={"kind": "smith"}), False)]
    info = machine()
    with tempfile.TemporaryDirectory(prefix="ncskit-cstep-") as tmp:
        work = Path(tmp)
        (work / "peak.c").write_text(PEAK)
        # scalar code, like the generated step: no auto-vectorization of the 12 chains
        _run(["gcc", "-std=c99", *cflags, "-fno-tree-vectorize", "-o", str(work / "peak"), str(work / "peak.c"),
              "-lm"])
        peak_flops, add_rate, mul_rate, mix_rate, t_exp = map(float, _run([str(work / "peak"), "10000000"]).split()[:5])
        rows = [bench_case(label, d, args.calls, args.repeats, cflags, args.controller_cflags.split(), work,
                           work / "inputs.bin", record) for label, d, record in cases]
    print(f"machine: {info.get('Model name', '?')}, {info.get('CPU(s)', '?')} CPUs, {info.get('simd', '')}; "
          f"{info['gcc']}; CasADi {info['casadi']}; CFLAGS -std=c99 {args.cflags} "
          f"(controller.c also {args.controller_cflags or 'nothing'})")
    print(f"measured scalar throughput (16 independent register chains): add {add_rate / 1e9:.2f}, mul {mul_rate / 1e9:.2f}, "
          f"mixed {mix_rate / 1e9:.2f} Gflop/s -> limit {peak_flops / 1e9:.2f} Gflop/s; libm exp {t_exp * 1e9:.2f} ns")
    hdr = (f"{'case':14s} {'m':>3s} {'flops':>7s} {'exp':>5s} {'time/step':>11s} {'flop limit':>11s} "
           f"{'ratio':>6s} {'cost model':>11s} {'ratio':>6s}")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        r["flop_limit_s"] = r["flops"] / peak_flops
        r["cost_model_limit_s"] = (r["arithmetic"] + r["compare"]) / peak_flops + r["transcendental"] * t_exp
        r["ratio_flop_limit"] = r["time_per_step_s"] / r["flop_limit_s"]
        r["ratio_cost_model"] = r["time_per_step_s"] / r["cost_model_limit_s"]
        print(f"{r['label']:14s} {r['m']:3d} {r['flops']:7d} {r['transcendental']:5d} "
              f"{r['time_per_step_s'] * 1e6:9.3f}us {r['flop_limit_s'] * 1e6:9.3f}us {r['ratio_flop_limit']:6.2f} "
              f"{r['cost_model_limit_s'] * 1e6:9.3f}us {r['ratio_cost_model']:6.2f}")
    for r in rows:
        print(f"  {r['label']}: inputs {r['inputs']}; steps not NCS_OK: {r['non_ok_steps']}")
    smith = rows[1]["time_per_step_s"]
    roll = rows[0]["ratio_flop_limit"]
    print(f"targets: Smith <= 1 us/step: {'met' if smith <= 1e-6 else 'MISSED'} ({smith * 1e6:.3f} us); "
          f"rollout within 3x of the flop-count limit: {'met' if roll <= 3 else 'MISSED'} ({roll:.2f}x)")
    if args.out:
        Path(args.out).write_text(json.dumps({"machine": info, "cflags": args.cflags, "peak_flops": peak_flops,
                                              "add_rate": add_rate, "mul_rate": mul_rate, "mixed_rate": mix_rate,
                                              "exp_s": t_exp, "controller_cflags": args.controller_cflags, "cases": rows},
                                             indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
