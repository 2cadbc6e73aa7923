"""The ``ncskit`` command line. Every command uses the Python API; errors exit nonzero with one line."""
from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main"]

# Each name is a module in ncskit/commands with register(subparsers).
COMMANDS = ("demo", "export_c", "export_fmu", "simulate", "certify")

def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ncskit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"ncskit.commands.{name}").register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileExistsError, FileNotFoundError) as exc:
        print(f"ncskit {args.command}: error: {exc}", file=sys.stderr)
        return 2
