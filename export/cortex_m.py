"""What an export costs on an Arm Cortex-M4F: flash, RAM, stack and instructions per step, measured under QEMU.

``measure_cortex_m(directory)`` builds a ``--target cortex-m4f`` export with its own Makefile (in a
copy of the directory) and reads:

- **flash** (text + rodata) and **RAM** (data + bss): ``arm/footprint.elf`` (ncs_init, ncs_step_ex and
  a static ``ncs_state``, linked with ``--gc-sections``) minus ``arm/footprint_base.elf`` (the same
  start-up and C library without the controller), so the figures include what the controller pulls
  from libm and libgcc (soft-float double) and the state object;
- **stack**: the deepest path from ``ncs_step_ex`` in GCC's call graph with ``-fstack-usage`` frames
  (``-fcallgraph-info=su``: the exported code's own frames; libm/libgcc leaves are not in it), and the
  high-water mark measured on the target around every ``ncs_step_ex`` call (painted stack; includes
  the library functions);
- **instructions per step**: the example loop under ``qemu-system-arm -M mps2-an386 -icount shift=7``
  (``ICOUNT_SHIFT``): SysTick ticks of every call converted to instructions (``TICK_NS``), min, median
  and max over the run.

``toolchain_problem()`` says why this cannot run here (or None).
"""
from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .targets import ICOUNT_SHIFT, TICK_NS

__all__ = ["TOOLS", "CortexMFigures", "toolchain_problem", "measure_cortex_m", "measure_precisions",
           "qemu_trajectory", "section_sizes", "static_stack", "instructions", "cortex_m_text", "DEFAULT_STEPS"]

TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-size", "qemu-system-arm", "make")
"""Programs the Cortex-M4F measurement runs (Debian: gcc-arm-none-eabi, libnewlib-arm-none-eabi,
qemu-system-arm, make)."""

DEFAULT_STEPS = 500
"""Steps of the example loop that ``measure_cortex_m`` runs under QEMU by default."""


@dataclass(frozen=True)
class CortexMFigures:
    """Measured cost of one export on the Cortex-M4F.

    Parameters
    ----------
    real : str
        "double" or "float".
    text, rodata, data, bss : int
        Bytes the controller adds to the image (footprint minus baseline).
    stack_static : int
        Deepest ``ncs_step_ex`` path of the call graph, bytes (own code only).
    stack_path : tuple of str
        That path.
    stack_measured : int
        Largest measured stack high-water mark of an ``ncs_step_ex`` call, bytes (all code).
    instructions : tuple of int
        (min, median, max) instructions per ``ncs_step_ex`` call over the run.
    steps : int
        Steps of the run.
    compiler : str
        ``arm-none-eabi-gcc --version`` first line.
    flags : str
        Compiler flags of the controller.

    Examples
    --------
    >>> f = CortexMFigures("float", 100, 10, 0, 50, 40, ("ncs_step_ex",), 48, (900, 1000, 1100), 10, "gcc", "-O2")
    >>> f.flash, f.ram
    (110, 98)
    """

    real: str
    text: int
    rodata: int
    data: int
    bss: int
    stack_static: int
    stack_path: tuple
    stack_measured: int
    instructions: tuple
    steps: int
    compiler: str
    flags: str

    @property
    def flash(self) -> int:
        """text + rodata (+ the data's initial values, which also sit in flash: included in ``data``)."""
        return self.text + self.rodata

    @property
    def ram(self) -> int:
        """data + bss + the measured stack."""
        return self.data + self.bss + self.stack_measured

    def as_dict(self) -> dict:
        """The figures as plain data (for JSON).

        Returns
        -------
        dict

        Examples
        --------
        >>> f = CortexMFigures("float", 1, 2, 3, 4, 5, ("a",), 6, (7, 8, 9), 10, "gcc", "-O2")
        >>> f.as_dict()["flash"], f.as_dict()["instructions"]
        (3, [7, 8, 9])
        """
        return {"real": self.real, "flash": self.flash, "text": self.text, "rodata": self.rodata, "data": self.data,
                "bss": self.bss, "ram": self.ram, "stack_static": self.stack_static,
                "stack_path": list(self.stack_path), "stack_measured": self.stack_measured,
                "instructions": list(self.instructions), "steps": self.steps, "compiler": self.compiler,
                "flags": self.flags}


def toolchain_problem() -> str | None:
    """Why the Cortex-M4F build cannot run on this machine, or None when it can.

    Returns
    -------
    str or None
        One line naming what is missing (a program, or newlib's semihosting library).

    Examples
    --------
    >>> reason = toolchain_problem()
    >>> reason is None or "install" in reason
    True
    """
    missing = [tool for tool in TOOLS if shutil.which(tool) is None]
    if missing:
        return (f"{', '.join(missing)} not installed (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi "
                "qemu-system-arm make)")
    probe = subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                            "-mfpu=fpv4-sp-d16", "-print-file-name=librdimon.a"], capture_output=True, text=True)
    if probe.returncode != 0 or not Path(probe.stdout.strip()).is_file():
        return "newlib for arm-none-eabi not installed (apt-get install libnewlib-arm-none-eabi)"
    return None


def _run(cmd, cwd, timeout=600) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    return proc


def section_sizes(elf, size_tool: str = "arm-none-eabi-size") -> dict:
    """Section name -> bytes of an ELF image (``size -A``).

    Parameters
    ----------
    elf : str or Path
    size_tool : str

    Returns
    -------
    dict

    Examples
    --------
    >>> sizes = section_sizes("arm/footprint.elf")  # doctest: +SKIP
    >>> sizes[".text"] > 0  # doctest: +SKIP
    True
    """
    out = _run([size_tool, "-A", str(elf)], cwd=None).stdout
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "[^"]*\\n(\d+) bytes \((static|dynamic|bounded)')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def static_stack(ci_files, root: str = "ncs_step_ex") -> tuple[int, tuple]:
    """The deepest stack path from ``root`` in GCC's call graph (``-fcallgraph-info=su`` files).

    Parameters
    ----------
    ci_files : iterable of Path
        The ``.ci`` files of the objects (VCG graphs with each function's ``-fstack-usage`` frame).
    root : str
        The entry function.

    Returns
    -------
    (int, tuple of str)
        Bytes and the path. Functions without a frame in the files (library leaves) count 0.

    Raises
    ------
    ValueError
        For a recursive call graph or a frame of dynamic size (no static bound), or a missing ``root``.

    Examples
    --------
    >>> import tempfile
    >>> ci = Path(tempfile.mkdtemp()) / "a.ci"
    >>> _ = ci.write_text('node: { title: "f" label: "f\\\\na.c:1:1\\\\n16 bytes (static)" }\\n'
    ...                   'node: { title: "g" label: "g\\\\na.c:2:1\\\\n8 bytes (static)" }\\n'
    ...                   'edge: { sourcename: "f" targetname: "g" }\\n')
    >>> static_stack([ci], "f")
    (24, ('f', 'g'))
    """
    frames, edges = {}, {}
    for path in ci_files:
        text = Path(path).read_text()
        for title, size, kind in _NODE.findall(text):
            if kind == "dynamic":
                raise ValueError(f"stack of {title} is dynamic: no static bound")
            frames[title] = int(size)
        for src, dst in _EDGE.findall(text):
            edges.setdefault(src, set()).add(dst)
    if root not in frames:
        raise ValueError(f"{root} is not in the call graph")
    best: dict[str, tuple[int, tuple]] = {}

    def deepest(node: str, active: tuple) -> tuple[int, tuple]:
        if node in active:
            raise ValueError(f"recursive call graph: {' -> '.join(active + (node,))}")
        if node not in best:
            below = [deepest(child, active + (node,)) for child in sorted(edges.get(node, ())) if child in frames]
            size, path = max(below, default=(0, ()))
            # a static function's title is "file.c:name"
            best[node] = (frames[node] + size, (node.split(":")[-1],) + path)
        return best[node]

    return deepest(root, ())


def qemu_trajectory(directory, steps: int) -> np.ndarray:
    """Run the built example (``make cortex-m4f``) under QEMU for ``steps`` steps; its CSV as a record array.

    Parameters
    ----------
    directory : str or Path
        A built ``--target cortex-m4f`` export.
    steps : int

    Returns
    -------
    numpy.ndarray
        Structured array with the example's columns plus ``ticks`` and ``stack``.

    Examples
    --------
    >>> run = qemu_trajectory("ncskit-out/c", 100)  # doctest: +SKIP
    >>> run.shape  # doctest: +SKIP
    (100,)
    """
    import io

    _run(["make", "-s", "qemu", f"STEPS={int(steps)}"], cwd=directory, timeout=1800)
    text = (Path(directory) / "arm" / "trajectory.csv").read_text()
    data = np.genfromtxt(io.StringIO(text), delimiter=",", names=True)
    if data.shape != (steps,):
        raise RuntimeError(f"QEMU run wrote {data.shape} rows instead of {steps}")
    return data


def instructions(ticks) -> np.ndarray:
    """SysTick ticks under QEMU's ``-icount shift=ICOUNT_SHIFT`` as instruction counts.

    Parameters
    ----------
    ticks : array_like

    Returns
    -------
    numpy.ndarray of int

    Examples
    --------
    >>> instructions([3203]).tolist()  # 1001 instructions take 1001 * 128 ns = 3203.2 ticks of 40 ns
    [1001]
    """
    return np.rint(np.asarray(ticks, dtype=float) * TICK_NS / 2 ** ICOUNT_SHIFT).astype(int)


def measure_cortex_m(directory, steps: int = DEFAULT_STEPS, make_args=(),
                     in_place: bool = False) -> tuple[CortexMFigures, np.ndarray]:
    """Build a ``--target cortex-m4f`` export and measure it.

    Parameters
    ----------
    directory : str or Path
        The export (``export_c(..., target="cortex-m4f")``).
    steps : int
        Steps of the example loop run under QEMU.
    make_args : sequence of str
        Extra ``make`` arguments (e.g. ``ARM_CFLAGS=...``).
    in_place : bool
        Build in ``directory`` itself (its ``arm/`` folder); by default in a temporary copy, leaving the
        directory as it was.

    Returns
    -------
    (CortexMFigures, numpy.ndarray)
        The figures and the QEMU run's CSV (``qemu_trajectory``).

    Raises
    ------
    RuntimeError
        When the toolchain is missing (``toolchain_problem``) or a build or run fails.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.export import export_c
    >>> _ = export_c(pendulum_design(), "m4f", compute_certificate=False, target="cortex-m4f")  # doctest: +SKIP
    >>> figures, run = measure_cortex_m("m4f", steps=200)  # doctest: +SKIP
    >>> figures.flash > 0, run.shape  # doctest: +SKIP
    (True, (200,))
    """
    problem = toolchain_problem()
    if problem:
        raise RuntimeError(problem)
    src = Path(directory)
    if in_place:
        return _measure(src, steps, make_args)
    with tempfile.TemporaryDirectory(prefix="ncskit-m4f-") as tmp:
        work = Path(tmp) / "bundle"
        shutil.copytree(src, work, ignore=shutil.ignore_patterns("arm", "build*", "*.o"))
        return _measure(work, steps, make_args)


def _measure(work: Path, steps: int, make_args) -> tuple[CortexMFigures, np.ndarray]:
    header = next(work.glob("*_controller.h"))
    real = "float" if "typedef float " in header.read_text() else "double"
    _run(["make", "-s", "cortex-m4f", *make_args], cwd=work)
    full = section_sizes(work / "arm" / "footprint.elf")
    base = section_sizes(work / "arm" / "footprint_base.elf")
    diff = {key: full.get(key, 0) - base.get(key, 0) for key in (".text", ".rodata", ".data", ".bss")}
    stack_static, path = static_stack([work / "arm" / f"{stem}.ci" for stem in (header.stem, "controller")])
    run = qemu_trajectory(work, steps)
    flag_text = _run(["make", "-s", "arm-flags", *make_args], cwd=work).stdout.strip()
    version = _run(["arm-none-eabi-gcc", "--version"], cwd=None).stdout.splitlines()[0]
    ins = instructions(run["ticks"])
    figures = CortexMFigures(real, diff[".text"], diff[".rodata"], diff[".data"], diff[".bss"], stack_static,
                             path, int(np.max(run["stack"])),
                             (int(ins.min()), int(np.median(ins)), int(ins.max())), steps, version, flag_text)
    return figures, run


def measure_precisions(design, directory, real: str, digest, prefix: str, steps: int | None = None):
    """Measure the export in ``directory`` and the same design exported in the other precision.

    Parameters
    ----------
    design : Design
    directory : Path
        A ``--target cortex-m4f`` export of ``design`` in precision ``real``.
    real : {"double", "float"}
    digest : CertificateDigest
        Its certificate digest (the other export gets the same).
    prefix : str
    steps : int, optional
        Steps of each QEMU run (default ``DEFAULT_STEPS``).

    Returns
    -------
    (tuple of CortexMFigures, str)
        Double first, then float; or ``((), reason)`` when the toolchain is missing.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.export import export_c
    >>> design = pendulum_design()
    >>> result = export_c(design, "m4f", compute_certificate=False, target="cortex-m4f")  # doctest: +SKIP
    >>> (double, single), why = measure_precisions(design, "m4f", "double", result.digest, "ncs")  # doctest: +SKIP
    >>> single.flash < double.flash  # doctest: +SKIP
    True
    """
    from .c_export import export_c

    problem = toolchain_problem()
    if problem:
        return (), problem
    steps = DEFAULT_STEPS if steps is None else int(steps)
    figures = {real: measure_cortex_m(directory, steps)[0]}
    other = "float" if real == "double" else "double"
    with tempfile.TemporaryDirectory(prefix="ncskit-m4f-other-") as tmp:
        export_c(design, tmp, certificate=digest if digest.present else None, compute_certificate=False,
                 real=other, prefix=prefix, target="cortex-m4f")
        figures[other] = measure_cortex_m(tmp, steps)[0]
    return (figures["double"], figures["float"]), ""


def cortex_m_text(figures) -> str:
    """The README's section on the Cortex-M4F target.

    Parameters
    ----------
    figures : sequence of CortexMFigures, or str, or None
        Measured figures (one per precision), or the reason they are missing, or None (not measured).

    Returns
    -------
    str
        Markdown.

    Examples
    --------
    >>> cortex_m_text(None).splitlines()[1]
    '## Cortex-M4F'
    """
    lines = ["", "## Cortex-M4F", "",
             "`make cortex-m4f` cross-compiles the library and the example with `arm-none-eabi-gcc` and newlib "
             "(`-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16`; Debian packages `gcc-arm-none-eabi "
             "libnewlib-arm-none-eabi`); `make qemu STEPS=1000` runs the example on QEMU's model of the Arm MPS2 "
             "board with the AN386 image (`qemu-system-arm -M mps2-an386`, Cortex-M4 with FPv4-SP), output through "
             "semihosting, into `arm/trajectory.csv`. CMake: `cmake -S . -B build-m4f "
             "-DCMAKE_TOOLCHAIN_FILE=cortex-m4f.cmake`. Files: `startup_cortex_m4f.c` (vector table, FPU on, "
             "`.data`/`.bss`, semihosting command line, SysTick counter, stack probe), `mps2_an386.ld` (memory "
             "map), `footprint.c` (the smallest program that runs the controller).",
             "",
             "Results against the host build of the same precision: the operations are the same on both "
             "machines (IEEE 754 binary32 on the FPv4-SP unit for float, binary64 in libgcc's software routines for "
             "double, round to nearest, no fused multiply-add: `-ffp-contract=off`, `-std=c99`; `sqrt`, `fmin` and "
             "`fmax` exact or correctly rounded on both), except libm: newlib's `exp`, `expf`, `sin`, `cos` and "
             "`pow` differ from glibc's in the last bit for about 10 % of the arguments. With one portable libm "
             "linked into both builds (ncskit's tests) the trajectories are bit-identical; the one exception seen: "
             "under QEMU 7.2, libgcc's soft-float `1 - b` for 2^-33 <= b < 2^-32 (an alignment shift of 33 "
             "bits) comes out one ulp below the correctly rounded result for about half of such b (0.8 ulp from "
             "the exact value), which on the pendulum benchmark first happens after 7.85 s in double; whether "
             "QEMU or libgcc is at fault needs a real board. With each machine's own libm the trajectories "
             "differ at rounding "
             "level, amplified by a fast observer (pendulum, 20 s: max |du| 3.3e-12 in double, 2.1e-3 in float)."]
    if figures is None:
        lines += ["", "Not measured at export time (`ncskit export-c --target cortex-m4f` without `--no-measure` "
                      "builds it and runs it under QEMU; `make cortex-m4f size qemu` does the same here)."]
        return "\n".join(lines) + "\n"
    if isinstance(figures, str):
        lines += ["", f"Not measured at export time: {figures}."]
        return "\n".join(lines) + "\n"
    lines += ["", f"Measured at export time ({figures[0].compiler}; QEMU `-icount shift={ICOUNT_SHIFT}`, "
                  f"{figures[0].steps} steps of the example loop):", "",
              "| precision | flash (text + rodata) | RAM data + bss (incl. ncs_state) | stack, call graph (own code) "
              "| stack, measured | instructions/step min / median / max |",
              "|---|---:|---:|---:|---:|---:|"]
    for f in figures:
        lines.append(f"| {f.real} | {f.flash} B ({f.text} + {f.rodata}) | {f.data + f.bss} B ({f.data} + {f.bss}) "
                     f"| {f.stack_static} B | {f.stack_measured} B | "
                     f"{f.instructions[0]} / {f.instructions[1]} / {f.instructions[2]} |")
    lines += ["", "Flash and RAM: `arm/footprint.elf` (ncs_init, ncs_step_ex, a static ncs_state) minus "
                  "`arm/footprint_base.elf` (the same program without the controller), both with `--gc-sections`: "
                  "what the controller adds, libm and libgcc (soft-float double) included. Stack: the deepest "
                  "path from `ncs_step_ex` in GCC's `-fcallgraph-info=su` call graph (`" +
                  " -> ".join(figures[0].stack_path) + "`; library functions are not in it), and the high-water "
                  "mark painted and measured around every call on the target (everything included). "
                  "Instructions: SysTick ticks of every `ncs_step_ex` call under `-icount`, converted exactly "
                  f"(one instruction = {2 ** ICOUNT_SHIFT} ns, one tick = {TICK_NS} ns)."]
    return "\n".join(lines) + "\n"
