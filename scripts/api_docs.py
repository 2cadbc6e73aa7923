"""Write docs/api.md, the public API of ncskit: every name of each layer's ``__all__`` with its summary line.

usage: python scripts/api_docs.py           # (re)write docs/api.md
       python scripts/api_docs.py --check   # exit 1 when docs/api.md is not what this script writes

tests/test_api_docs.py fails when docs/api.md is out of date. The summary of a function or class is the first
paragraph of its docstring; that of a constant is the string literal after its assignment.
"""
from __future__ import annotations

import argparse
import ast
import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
API_MD = ROOT / "docs" / "api.md"
PACKAGES = ("ncskit.design", "ncskit.verification", "ncskit.simulation", "ncskit.export")


def first_paragraph(doc: str | None) -> str:
    """The first paragraph of a docstring on one line ("" without a docstring)."""
    text = inspect.cleandoc(doc or "")
    return " ".join(text.split("\n\n")[0].split())


def _attribute_docstrings(module) -> dict:
    """Name -> the string literal right after its module-level assignment."""
    tree = ast.parse(Path(inspect.getsourcefile(module)).read_text())
    out = {}
    for a, b in zip(tree.body, tree.body[1:]):
        if isinstance(a, (ast.Assign, ast.AnnAssign)) and isinstance(b, ast.Expr) and \
                isinstance(b.value, ast.Constant) and isinstance(b.value.value, str):
            for t in (a.targets if isinstance(a, ast.Assign) else [a.target]):
                if isinstance(t, ast.Name):
                    out[t.id] = (module.__name__, b.value.value)
    return out


def public_names(package: str) -> list:
    """(name, kind, defining module, summary) of every name in ``package.__all__``, in ``__all__`` order."""
    pkg = importlib.import_module(package)
    constants = {}
    for m in [pkg] + [importlib.import_module(f"{package}.{i.name}") for i in pkgutil.iter_modules(pkg.__path__)]:
        for name, found in _attribute_docstrings(m).items():
            constants.setdefault(name, found)
    rows = []
    for name in pkg.__all__:
        obj = getattr(pkg, name)
        if inspect.isclass(obj) or inspect.isfunction(obj):
            kind = "class" if inspect.isclass(obj) else "function"
            rows.append((name, kind, obj.__module__, first_paragraph(obj.__doc__)))
        else:
            module, doc = constants.get(name, (package, ""))
            rows.append((name, "constant", module, first_paragraph(doc)))
    return rows


def commands() -> list:
    """(name, help) of every ``ncskit`` sub-command."""
    from ncskit.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.__class__.__name__ == "_SubParsersAction")
    return [(a.dest, a.help) for a in sub._choices_actions]


def render() -> str:
    """The text of docs/api.md."""
    lines = ["# ncskit API", "",
             "The public API of each layer: the names of its `__all__`, with the summary (first paragraph) of each docstring.",
             "Written by `scripts/api_docs.py` (do not edit by hand; `tests/test_api_docs.py` checks that it is",
             "up to date). The layers import only downwards: design, verification, simulation, export, then the",
             "command line (docs/design.md).", ""]
    for package in PACKAGES:
        pkg = importlib.import_module(package)
        lines += [f"## `{package}`", "", first_paragraph(pkg.__doc__), ""]
        for name, kind, module, summary in public_names(package):
            lines.append(f"- `{name}` ({kind}, `{module}`): {summary}")
        lines.append("")
    lines += ["## Command line: `ncskit`", "", first_paragraph(importlib.import_module("ncskit.cli").__doc__), ""]
    lines += [f"- `ncskit {name}`: {help}" for name, help in commands()]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check that docs/api.md is up to date")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        if not API_MD.is_file() or API_MD.read_text() != text:
            print(f"{API_MD.relative_to(ROOT)} is out of date: run python scripts/api_docs.py", file=sys.stderr)
            return 1
        return 0
    API_MD.write_text(text)
    print(f"wrote {API_MD.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
