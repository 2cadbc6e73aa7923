"""The machines an export is built for: the build machine (``host``) and an Arm Cortex-M4F (``cortex-m4f``).

Every target gets the host bundle (library, example, Makefile, CMake). A cross target adds its own files
(start-up code, linker script, a CMake toolchain file, the footprint program) and its rules in the
Makefile and in CMakeLists.txt, each rendered from a template of ``ncskit/export/templates``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Target", "TARGETS", "target", "ICOUNT_SHIFT", "TICK_NS"]

ICOUNT_SHIFT = 7
"""QEMU ``-icount shift``: every instruction takes 2^7 = 128 ns of virtual time (deterministic timing)."""

TICK_NS = 40
"""SysTick period on QEMU's MPS2 AN386 model: the 25 MHz processor clock. One instruction is 128 / 40 = 3.2
ticks, so an instruction count is ``round(ticks * TICK_NS / 2**ICOUNT_SHIFT)``, exact to the instruction."""


@dataclass(frozen=True)
class Target:
    """A machine an export can be built for.

    Parameters
    ----------
    name : str
        The ``--target`` name.
    description : str
        One line for the README and the command line.
    templates : dict
        Extra output file -> template name.
    makefile_rules : str
        Template appended to the Makefile ("" for none).
    cmake_rules : str
        Template appended to CMakeLists.txt ("" for none).
    clean : str
        Extra Makefile ``clean`` command.
    rule_values : dict
        Placeholder values of the Makefile rules.

    Examples
    --------
    >>> sorted(TARGETS["cortex-m4f"].templates)[0]
    'cortex-m4f.cmake'
    """

    name: str
    description: str
    templates: dict = field(default_factory=dict)
    makefile_rules: str = ""
    cmake_rules: str = ""
    clean: str = ""
    rule_values: dict = field(default_factory=dict)


TARGETS = {
    "host": Target("host", "the build machine (C99 and libm)"),
    "cortex-m4f": Target(
        "cortex-m4f",
        "Arm Cortex-M4F (FPv4-SP hard float), arm-none-eabi-gcc and newlib; QEMU's MPS2 AN386 model",
        templates={
            "cortex-m4f.cmake": "cortex-m4f.cmake.in",
            "mps2_an386.ld": "mps2_an386.ld.in",
            "startup_cortex_m4f.c": "startup_cortex_m4f.c.in",
            "footprint.c": "footprint.c.in",
        },
        makefile_rules="Makefile.cortex-m4f.in",
        cmake_rules="CMakeLists.cortex-m4f.in",
        clean="\n\trm -rf arm",
        rule_values={"ICOUNT_SHIFT": ICOUNT_SHIFT},
    ),
}
"""Target name -> ``Target``."""


def target(name: str) -> Target:
    """The target called ``name``.

    Parameters
    ----------
    name : str
        A key of ``TARGETS``.

    Returns
    -------
    Target

    Raises
    ------
    ValueError
        For an unknown name.

    Examples
    --------
    >>> target("host").templates
    {}
    """
    if name not in TARGETS:
        raise ValueError(f"target = {name!r}: must be one of {tuple(TARGETS)}")
    return TARGETS[name]
