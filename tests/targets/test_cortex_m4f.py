"""The Cortex-M4F target: the exported pendulum controller cross-compiled with arm-none-eabi-gcc and run under
qemu-system-arm (MPS2 AN386) against the host build of the same precision, and its measured cost.

With one portable libm (``same_libm.c``) linked into both builds the example's whole trajectory is bit-identical
(double: libgcc's software binary64; float: the FPv4-SP unit; no FMA on either side). With each machine's own
libm (glibc, newlib) the builds differ in exp/sin/pow by one ulp now and then and stay within the stated bounds.
QEMU runs are short (STEPS steps); bench/cortex_m4f.py runs the 20 s benchmark.
"""
from __future__ import annotations

import io
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ncskit.export import FLOAT_ACCURACY, export_c
from ncskit.export.cortex_m import instructions, measure_cortex_m, static_stack, toolchain_problem

HERE = Path(__file__).parent
GCC = shutil.which("gcc")
PROBLEM = toolchain_problem() or (None if GCC else "gcc not installed")
ARM_ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
LIBM_FLAGS = ["-std=c99", "-O2", "-fno-builtin", "-ffp-contract=off"]
STEPS = {"double": 300, "float": 1000}  # double is soft-float: 0.4 M instructions a step
NATIVE_BOUND_REL_DU = {"double": 1e-10, "float": FLOAT_ACCURACY["bound_rel_du"]}
"""Host (glibc) against target (newlib) with each one's own libm: max |du| <= bound (1 + max |u|)."""


def _run(cmd, cwd=None, env=None):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{proc.stderr[-3000:]}"
    return proc


def _csv(text: str) -> np.ndarray:
    return np.genfromtxt(io.StringIO(text), delimiter=",", names=True)


def _same(host: np.ndarray, target: np.ndarray) -> list[str]:
    """The columns (all but the target's ticks and stack) where the two runs differ in any bit."""
    return [name for name in host.dtype.names
            if name not in ("ticks", "stack") and not np.array_equal(host[name], target[name])]


@pytest.fixture(scope="module", params=["double", "float"])
def bundle(request, tmp_path_factory, pendulum):
    """The export, built for the host and the target (each with its own libm), both run for STEPS steps."""
    if PROBLEM is not None:
        pytest.skip(f"Cortex-M4F toolchain missing: {PROBLEM}")
    real = request.param
    out = tmp_path_factory.mktemp(f"m4f_{real}")
    export_c(pendulum, out, real=real, target="cortex-m4f", compute_certificate=False)
    steps = STEPS[real]
    figures, target = measure_cortex_m(out, steps, in_place=True)
    _run(["make", "-s"], cwd=out)
    host = _csv(_run([out / "ncs_example", str(steps)]).stdout)
    return {"dir": out, "real": real, "steps": steps, "figures": figures, "target": target, "host": host}


def test_same_libm_bit_identical_to_host(bundle, tmp_path):
    """Host and QEMU builds with the same libm functions: every column of every step is equal, bit for bit."""
    steps = bundle["steps"]
    work = tmp_path / "same"
    shutil.copytree(bundle["dir"], work)
    for exe in (work / "ncs_example", work / "arm" / "ncs_example.elf"):
        exe.unlink()  # relink both with the portable libm (the objects are the bundle's)
    host_libm, arm_libm = work / "host_libm.o", work / "arm_libm.o"
    _run([GCC, *LIBM_FLAGS, "-c", HERE / "same_libm.c", "-o", host_libm])
    _run(["arm-none-eabi-gcc", *ARM_ARCH, *LIBM_FLAGS, "-c", HERE / "same_libm.c", "-o", arm_libm])
    _run(["make", "-s", f"LDLIBS={host_libm} -lm"], cwd=work)
    host = _csv(_run([work / "ncs_example", str(steps)]).stdout)
    _run(["make", "-s", "qemu", f"STEPS={steps}", f"ARM_LDLIBS={arm_libm} -lm"], cwd=work)
    target = _csv((work / "arm" / "trajectory.csv").read_text())
    assert target.shape == host.shape == (steps,)
    assert _same(host, target) == []
    assert np.all(target["status"] == 0) and np.max(np.abs(host["u"])) > 1.0
    assert _same(host, bundle["host"]) != []  # the portable libm is really used: it differs from glibc's


def test_native_libm_within_bound_and_measured_cost(bundle):
    """Each machine's own libm: the runs agree within the stated bound; flash, RAM, stack and instructions."""
    real, steps, figures = bundle["real"], bundle["steps"], bundle["figures"]
    host, target = bundle["host"], bundle["target"]
    du = np.max(np.abs(target["u"] - host["u"]))
    assert du <= NATIVE_BOUND_REL_DU[real] * (1 + np.max(np.abs(host["u"]))), du
    assert np.all(target["status"] == 0)
    assert figures.real == real and figures.steps == steps
    assert 10_000 < figures.text < 200_000 and figures.rodata > 0 and figures.bss > 1000  # the static ncs_state
    assert 0 < figures.stack_static <= figures.stack_measured < 32768
    # ncs_step_ex -> ncs_step_at (the step at a measurement age) -> the generated controller step
    assert figures.stack_path[:3] == ("ncs_step_ex", "ncs_step_at", "ncs_controller_step"), figures.stack_path
    lo, med, hi = figures.instructions
    assert 0 < lo <= med <= hi
    if real == "double":  # soft-float binary64 costs an order of magnitude more than the FPU's binary32
        assert lo > 100_000
    else:
        assert hi < 50_000
    assert "-ffp-contract=off" in figures.flags and "fpv4-sp-d16" in figures.flags


def test_cmake_toolchain_file_builds_the_same_program(bundle, tmp_path):
    """cmake -DCMAKE_TOOLCHAIN_FILE=cortex-m4f.cmake builds an ncs_example that QEMU runs like the Makefile's."""
    cmake = shutil.which("cmake")
    if cmake is None or bundle["real"] != "float":
        pytest.skip("cmake not installed" if cmake is None else "checked once, on the float export")
    d, build = bundle["dir"], tmp_path / "build"
    _run([cmake, "-S", d, "-B", build, f"-DCMAKE_TOOLCHAIN_FILE={d / 'cortex-m4f.cmake'}",
          "-DCMAKE_BUILD_TYPE=Release", "-DCMAKE_C_FLAGS=-O2 -std=c99"])
    _run([cmake, "--build", build])
    qemu = ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
            "-semihosting-config", "enable=on,target=native,arg=ncs_example,arg=50", "-kernel", build / "ncs_example"]
    run = _csv(_run(qemu).stdout)
    assert run.shape == (50,) and _same(bundle["target"][:50], run) == []


def test_instruction_conversion_and_call_graph(tmp_path):
    """No toolchain needed: the tick conversion is exact, the call-graph reader takes the deepest path."""
    # 1 instruction = 2^7 ns = 3.2 ticks of 40 ns: n instructions read as floor(3.2 n + phase) ticks
    n = np.arange(1, 5000)
    for phase in (0.0, 0.5, 0.99):
        assert np.array_equal(instructions(np.floor(3.2 * n + phase)), n)
    ci = tmp_path / "x.ci"
    ci.write_text('node: { title: "ncs_step_ex" label: "ncs_step_ex\\nx.c:1:1\\n100 bytes (static)" }\n'
                  'node: { title: "x.c:f.constprop.0" label: "f\\nx.c:2:1\\n2000 bytes (static)" }\n'
                  'node: { title: "g" label: "g\\nx.c:3:1\\n300 bytes (static)" }\n'
                  'node: { title: "exp" label: "exp\\nmath.h:1:1" shape : ellipse }\n'
                  'edge: { sourcename: "ncs_step_ex" targetname: "x.c:f.constprop.0" }\n'
                  'edge: { sourcename: "ncs_step_ex" targetname: "g" }\n'
                  'edge: { sourcename: "x.c:f.constprop.0" targetname: "exp" }\n')
    assert static_stack([ci]) == (2100, ("ncs_step_ex", "f.constprop.0"))
    ci.write_text(ci.read_text() + 'edge: { sourcename: "g" targetname: "ncs_step_ex" }\n')
    with pytest.raises(ValueError, match="recursive"):
        static_stack([ci])
