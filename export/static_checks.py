"""Static checks of an export: cppcheck over the wrapper and the example, with every suppression justified.

ncskit's tests run ``cppcheck_command(directory)`` on each export and require 0 findings; the bundle's
README lists the same command and suppressions (``static_checks_text``).
"""
from __future__ import annotations

__all__ = ["CPPCHECK_ARGS", "CPPCHECK_SUPPRESSIONS", "cppcheck_command", "static_checks_text"]

CPPCHECK_ARGS = ("--enable=warning,style,performance,portability", "--std=c99", "--inconclusive",
                 "--error-exitcode=1", "--inline-suppr", "--quiet")
"""cppcheck's options: every check class but ``information`` and ``unusedFunction`` (a library's API is unused
inside it)."""

CPPCHECK_SUPPRESSIONS = {}
"""cppcheck message id -> why it does not apply (each also in the bundle's README)."""


def cppcheck_command(directory, files=("ncs_controller.c", "main.c"), cppcheck: str = "cppcheck") -> list[str]:
    """The cppcheck command line for the export in ``directory``.

    Parameters
    ----------
    directory : str or Path
        The export directory (its headers are found there).
    files : sequence of str
        The files to check (default: the wrapper and the example).
    cppcheck : str
        The executable.

    Returns
    -------
    list of str

    Examples
    --------
    >>> cppcheck_command("c")[-2:]
    ['c/ncs_controller.c', 'c/main.c']
    """
    from pathlib import Path

    d = Path(directory)
    sup = [f"--suppress={key}" for key in CPPCHECK_SUPPRESSIONS]
    return [cppcheck, *CPPCHECK_ARGS, *sup, f"-I{d}", *(str(d / f) for f in files)]


def static_checks_text() -> str:
    """The README's paragraph on the static checks.

    Returns
    -------
    str

    Examples
    --------
    >>> static_checks_text().startswith("ncskit's tests run cppcheck")
    True
    """
    sup = "; ".join(f"`{key}`: {why}" for key, why in CPPCHECK_SUPPRESSIONS.items())
    return ("ncskit's tests run cppcheck on the wrapper `ncs_controller.c` and the example `main.c` (the CasADi "
            "output is generated code and not checked), with `cppcheck " + " ".join(CPPCHECK_ARGS) + " -I. "
            "ncs_controller.c main.c`: 0 findings. " + (f"Suppressed: {sup}." if sup else "Nothing is suppressed.")
            + " They also build and run the example and a fuzz driver (NaN, inf, huge and subnormal inputs, NULL "
            "pointers) under AddressSanitizer and UndefinedBehaviorSanitizer.")
