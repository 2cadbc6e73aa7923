"""The ``ncskit`` command line. Every command uses the Python API; errors exit nonzero with one line."""
from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main"]

COMMANDS = ("demo", "export_c", "export_fmu", "simulate", "certify")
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
    return parser


def main(argv=None) -> int:
    """Run the command line: parse ``argv``, run the command, report bad input as one line on stderr.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The command's exit status; 2 after a ``ValueError``, ``FileExistsError`` or ``FileNotFoundError``.

    Examples
    --------
    >>> import contextlib, io
    >>> with contextlib.redirect_stderr(io.StringIO()) as err:
    ...     status = main(["certify", "no-such-file.toml"])
    >>> status, "no such file" in err.getvalue()
    (2, True)
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileExistsError, FileNotFoundError) as exc:
        print(f"ncskit {args.command}: error: {exc}", file=sys.stderr)
        return 2
