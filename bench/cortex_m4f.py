"""The exported controller on a Cortex-M4F under QEMU: flash, RAM, stack, instructions per step, and the
trajectory against the host build of the same precision, over the whole benchmark (20 s of the pendulum loop).

    .venv/bin/python bench/cortex_m4f.py [--steps N] [--design FILE] [--json OUT]

For double and float: export with ``--target cortex-m4f``, build and measure (``ncskit.export.cortex_m``),
run the host build, then relink both with one portable libm (tests/targets/same_libm.c) and run them again.
Prints a Markdown table and the largest differences; needs arm-none-eabi-gcc, newlib, qemu-system-arm, gcc.
The double run takes a few minutes (software binary64: about 0.4 M instructions a step under -icount).
"""
from __future__ import annotations

import argparse
import io
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ncskit.design import load_design, pendulum_design
from ncskit.export import export_c
from ncskit.export.cortex_m import measure_cortex_m, toolchain_problem

ROOT = Path(__file__).resolve().parents[1]
SAME_LIBM = ROOT / "tests" / "targets" / "same_libm.c"
ARM_ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
LIBM_FLAGS = ["-std=c99", "-O2", "-fno-builtin", "-ffp-contract=off"]


def _run(cmd, cwd=None) -> str:
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed: {proc.stderr[-2000:]}")
    return proc.stdout


def _csv(text: str) -> np.ndarray:
    return np.genfromtxt(io.StringIO(text), delimiter=",", names=True)


def _differ(a: np.ndarray, b: np.ndarray) -> dict:
    """Per column: the number of steps that differ in any bit, and the largest difference."""
    out = {}
    for name in a.dtype.names:
        if name in ("ticks", "stack"):
            continue
        d = np.abs(a[name] - b[name])
        out[name] = (int(np.sum(a[name] != b[name])), float(np.max(d)))
    return out


def measure(design, real: str, steps: int) -> dict:
    with tempfile.TemporaryDirectory(prefix=f"bench-m4f-{real}-") as tmp:
        d = Path(tmp)
        export_c(design, d, real=real, target="cortex-m4f", compute_certificate=False)
        t0 = time.perf_counter()
        figures, target = measure_cortex_m(d, steps, in_place=True)
        qemu_s = time.perf_counter() - t0
        _run(["make", "-s"], cwd=d)
        host = _csv(_run([d / "ncs_example", str(steps)]))
        for exe in (d / "ncs_example", d / "arm" / "ncs_example.elf"):
            exe.unlink()
        _run(["gcc", *LIBM_FLAGS, "-c", SAME_LIBM, "-o", d / "host_libm.o"])
        _run(["arm-none-eabi-gcc", *ARM_ARCH, *LIBM_FLAGS, "-c", SAME_LIBM, "-o", d / "arm_libm.o"])
        _run(["make", "-s", f"LDLIBS={d / 'host_libm.o'} -lm"], cwd=d)
        host_same = _csv(_run([d / "ncs_example", str(steps)]))
        _run(["make", "-s", "qemu", f"STEPS={steps}", f"ARM_LDLIBS={d / 'arm_libm.o'} -lm"], cwd=d)
        target_same = _csv((d / "arm" / "trajectory.csv").read_text())
    native = _differ(host, target)
    same = _differ(host_same, target_same)
    return {"figures": figures.as_dict(), "qemu_seconds": qemu_s, "steps": steps,
            "max_abs_u": float(np.max(np.abs(host["u"]))),
            "native_libm": native, "same_libm": same,
            "same_libm_bit_identical": all(n == 0 for n, _ in same.values()),
            "status_nonzero": int(np.sum(target["status"] != 0))}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=None, help="steps (default: the scenario, 20 s)")
    parser.add_argument("--design", help="design TOML (default: the shipped pendulum design)")
    parser.add_argument("--json", help="write the results as JSON here")
    args = parser.parse_args(argv)
    problem = toolchain_problem()
    if problem or shutil.which("gcc") is None:
        print(f"bench/cortex_m4f.py: cannot run: {problem or 'gcc not installed'}")
        return 1
    design = load_design(args.design) if args.design else pendulum_design()
    steps = args.steps or int(round(design.scenario.t_final / design.timing.h))
    results = {real: measure(design, real, steps) for real in ("double", "float")}
    f0 = results["double"]["figures"]
    print(f"design {design.hash[:12]}, {steps} steps ({steps * design.timing.h:g} s); {f0['compiler']}; "
          f"{f0['flags']}")
    print("| precision | flash (text + rodata) | RAM data + bss | stack call graph / measured | "
          "instructions/step min / median / max |")
    print("|---|---:|---:|---:|---:|")
    for real, r in results.items():
        f = r["figures"]
        print(f"| {real} | {f['flash']} ({f['text']} + {f['rodata']}) | {f['data'] + f['bss']} ({f['data']} + "
              f"{f['bss']}) | {f['stack_static']} / {f['stack_measured']} | {f['instructions'][0]} / "
              f"{f['instructions'][1]} / {f['instructions'][2]} |")
    for real, r in results.items():
        nu, du = r["native_libm"]["u"]
        print(f"{real}: same libm bit-identical: {r['same_libm_bit_identical']}; own libms: u differs at {nu} of "
              f"{steps} steps, max |du| = {du:.3g} (max |u| {r['max_abs_u']:.3g}), rejected steps "
              f"{r['status_nonzero']}; QEMU build + run {r['qemu_seconds']:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"design": design.hash, "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
