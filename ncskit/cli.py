"""The ``ncskit`` command line. Every command uses the Python API; errors exit nonzero with one line."""
from __future__ import annotations

import argparse
import importlib
import math
import sys
import traceback

from ncskit.design.budget import DEFAULT_MAX_MEMORY_TEXT, DEFAULT_MAX_SECONDS, memory_budget, parse_size

__all__ = ["main"]

COMMANDS = ("demo", "export_c", "export_fmu", "simulate", "certify", "identify", "experiment", "synthesize")
"""The modules of ``ncskit/commands``, each with ``register(subparsers)`` and ``run(args)``, in help order."""

def build_parser() -> argparse.ArgumentParser:
    """The ``ncskit`` parser with one sub-command per module of ``ncskit.commands`` (``COMMANDS``).

    Returns
    -------
    argparse.ArgumentParser

    Examples
    --------
    >>> build_parser().parse_args(["certify", "examples/pendulum.toml"]).command
    'certify'
    """
    parser = argparse.ArgumentParser(prog="ncskit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"ncskit.commands.{name}").register(sub)
    for command in sub.choices.values():
        _options(command)
    return parser


def _options(parser: argparse.ArgumentParser) -> None:
    """The options every command takes: ``--debug``, ``--max-memory`` and ``--max-time``."""
    parser.add_argument("--debug", action="store_true", help="on an error, show the Python traceback too")
    parser.add_argument("--max-memory", metavar="SIZE", default=None,
                        help="memory budget for the work a command plans (e.g. 4G; default "
                             f"{DEFAULT_MAX_MEMORY_TEXT}); larger work is refused before it starts")
    parser.add_argument("--max-time", metavar="SECONDS", type=float, default=None,
                        help=f"time budget of one piece of planned work (default {DEFAULT_MAX_SECONDS:g} s)")


def error_line(exc: BaseException) -> tuple[str, int]:
    """The one-line message and the exit status for an exception that ends a command.

    Bad input (``ValueError``, a file that cannot be read or written, a problem too large for memory,
    input nested too deeply, a CasADi error) exits 2; anything else is reported as an internal error
    and exits 3. ``ncskit.cli.main`` prints the line; ``--debug`` adds the traceback.

    Parameters
    ----------
    exc : BaseException

    Returns
    -------
    (str, int)

    Examples
    --------
    >>> error_line(PermissionError(13, "Permission denied", "d/cert.json"))
    ("'d/cert.json': permission denied", 2)
    >>> error_line(MemoryError())[1]
    2
    """
    if isinstance(exc, ValueError) and not isinstance(exc, UnicodeError):
        return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__, 2
    if isinstance(exc, OSError):
        if not exc.strerror:  # raised with a message of its own (OutputDir's refusals)
            return str(exc) or type(exc).__name__, 2
        where = f"{str(exc.filename)!r}: " if exc.filename else ""
        return f"{where}{exc.strerror.lower()}", 2
    if isinstance(exc, MemoryError):
        return ("out of memory: the work asked for does not fit in this machine's memory; make the design, "
                "the horizon (--t-final) or --mc smaller"), 2
    if isinstance(exc, RecursionError):
        return "input nested too deeply to be read", 2
    if isinstance(exc, OverflowError):
        return f"numerical overflow ({exc}): a value of the input is too large", 2
    if isinstance(exc, UnicodeError):
        return f"not UTF-8 text ({exc})", 2
    if type(exc).__module__.startswith("casadi") or "casadi" in str(exc).lower()[:200]:
        first = next((line.strip() for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
        return f"CasADi refused the input: {first[:300]}", 2
    return f"internal error {type(exc).__name__}: {str(exc).strip().splitlines()[0][:300] if str(exc).strip() else ''}" \
           " (please report it with the output of --debug)", 3


def main(argv=None) -> int:
    """Run the command line: parse ``argv``, run the command, report any failure as one line on stderr.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The command's exit status: 0 success, 1 a check failed, 2 bad input (any ``error_line``
        case, or bad arguments), 3 an internal error, 130 interrupted.

    Examples
    --------
    >>> import contextlib, io
    >>> with contextlib.redirect_stderr(io.StringIO()) as err:
    ...     status = main(["certify", "no-such-file.toml"])
    >>> status, "no such file" in err.getvalue()
    (2, True)
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed its message (or the help)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        if args.max_time is not None and not (math.isfinite(args.max_time) and args.max_time > 0):
            raise ValueError(f"--max-time {args.max_time:g}: need a finite number of seconds > 0")
        with memory_budget(parse_size(args.max_memory, "--max-memory") if args.max_memory else None,
                           args.max_time):
            return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"ncskit {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # the one boundary: every failure becomes one line
        line, status = error_line(exc)
        if getattr(args, "debug", False):
            traceback.print_exc(file=sys.stderr)
        print(f"ncskit {args.command}: error: {line}", file=sys.stderr)
        return status
