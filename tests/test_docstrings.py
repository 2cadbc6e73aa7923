"""Numpydoc docstrings of the public API, checked in the manner of python-control's docstring tests.

The public objects are every name in the ``__all__`` of the four layer packages and every public function and
class defined in their modules (names without a leading underscore). Each needs a numpydoc docstring with

- a summary line;
- a Parameters section that names every parameter of its signature (``self``/``cls`` aside; ``*args`` and
  ``**kwargs`` are named with their stars), and no parameter the signature does not have;
- a Returns (or Yields) section when it returns (or yields) a value;
- an Examples section.

The command line's modules (``ncskit.cli``, ``ncskit.commands.*``) are held to the same standard. Public methods
of public classes need the same except the Examples section. (A constant in ``__all__`` needs an attribute
docstring, the string literal right after its assignment: ``tests/test_api_docs.py`` checks it.)

The sections are parsed here (a header line underlined with dashes), so the test needs no extra package.
"""
from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import re
import textwrap
from functools import cache

import pytest

PACKAGES = ("ncskit.design", "ncskit.verification", "ncskit.simulation", "ncskit.export")
COMMAND_LINE = ("ncskit.cli", "ncskit.commands.certify", "ncskit.commands.demo", "ncskit.commands.export_c",
                "ncskit.commands.simulate")
_HEADER = re.compile(r"^(\w[\w ]*)\n-{3,}$", re.M)
_ENTRY = re.compile(r"^(\*{0,2}[A-Za-z_][\w]*(?:\s*,\s*\*{0,2}[A-Za-z_][\w]*)*)\s*(?::.*)?$")


def sections(doc: str) -> dict:
    """Section name -> its text, with ``"Summary"`` for the text before the first section."""
    doc = inspect.cleandoc(doc or "")
    heads = list(_HEADER.finditer(doc))
    out = {"Summary": doc[: heads[0].start()] if heads else doc}
    for i, m in enumerate(heads):
        end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
        out[m.group(1).strip()] = doc[m.end():end]
    return out


def documented_parameters(text: str) -> list:
    """The names of a Parameters section: its unindented ``name : type`` (or ``a, b : type``) lines."""
    names = []
    for line in textwrap.dedent(text.strip("\n")).splitlines():
        if line and not line[0].isspace():
            m = _ENTRY.match(line.strip())
            if m:
                names += [n.strip() for n in m.group(1).split(",")]
    return names


def signature_parameters(obj) -> list:
    """The parameters a docstring must name: ``self``/``cls`` left out, ``*args``/``**kwargs`` with stars."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    names = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        star = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "")
        names.append(star + p.name)
    return names


def _function_node(fun):
    try:
        source = textwrap.dedent(inspect.getsource(fun))
    except (OSError, TypeError):
        return None
    node = ast.parse(source).body[0]
    return node if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) else None


def _own_nodes(node):
    """The nodes of a function body, without those of nested functions, lambdas and classes."""
    stack = list(node.body)
    while stack:
        n = stack.pop()
        yield n
        for child in ast.iter_child_nodes(n):
            if not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                stack.append(child)


def gives_value(fun) -> str | None:
    """``"Returns"`` when the function returns a value, ``"Yields"`` when it yields, else None."""
    node = _function_node(fun)
    if node is None:
        return None
    nodes = list(_own_nodes(node))
    if any(isinstance(n, (ast.Yield, ast.YieldFrom)) for n in nodes):
        return "Yields"
    if any(isinstance(n, ast.Return) and n.value is not None and
           not (isinstance(n.value, ast.Constant) and n.value.value is None) for n in nodes):
        return "Returns"
    return None


def problems(obj, examples: bool = True) -> list:
    """What the docstring of ``obj`` lacks (empty when it is complete)."""
    doc = inspect.getdoc(obj) if not inspect.isclass(obj) else obj.__doc__
    if not doc or not doc.strip():
        return ["no docstring"]
    found = sections(doc)
    out = []
    if not found["Summary"].strip():
        out.append("no summary line")
    target = obj
    if inspect.isclass(obj):
        target = obj  # the signature of a class is that of its constructor
        init_doc = obj.__dict__.get("__init__").__doc__ if "__init__" in obj.__dict__ else None
        if init_doc and "Parameters" in sections(init_doc):
            found.setdefault("Parameters", sections(init_doc)["Parameters"])
    wanted = signature_parameters(target)
    named = documented_parameters(found.get("Parameters", ""))
    if wanted and "Parameters" not in found:
        out.append(f"no Parameters section (signature: {', '.join(wanted)})")
    else:
        missing = [p for p in wanted if p not in named]
        extra = [p for p in named if p not in wanted]
        if missing:
            out.append(f"Parameters lacks {', '.join(missing)}")
        if extra:
            out.append(f"Parameters names {', '.join(extra)}, not in the signature")
    if not inspect.isclass(obj):
        kind = gives_value(obj)
        if kind and kind not in found and not (kind == "Returns" and "Yields" in found):
            out.append(f"no {kind} section")
    if examples and "Examples" not in found:
        out.append("no Examples section")
    return out


def modules(package: str) -> list:
    """The package and each of its modules."""
    pkg = importlib.import_module(package)
    names = [package] + [f"{package}.{m.name}" for m in pkgutil.iter_modules(pkg.__path__)]
    return [importlib.import_module(n) for n in names]


def all_modules() -> list:
    """Every module whose public functions and classes the test checks: the layers' and the command line's."""
    return [m for p in PACKAGES for m in modules(p)] + [importlib.import_module(n) for n in COMMAND_LINE]


def _is_public(name: str) -> bool:
    return not name.startswith("_")


@cache
def public_objects() -> dict:
    """Qualified name -> (object, examples needed) of every public function, class and method."""
    out = {}
    for mod in all_modules():
        names = set(getattr(mod, "__all__", ()))
        names |= {n for n, o in vars(mod).items() if _is_public(n) and (inspect.isfunction(o) or
                  inspect.isclass(o)) and getattr(o, "__module__", None) == mod.__name__}
        for name in sorted(names):
            obj = getattr(mod, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            qual = f"{obj.__module__}.{obj.__qualname__}"
            out[qual] = (obj, True)
            if inspect.isclass(obj) and obj.__module__.startswith("ncskit."):
                for attr, member in vars(obj).items():
                    if _is_public(attr) and inspect.isfunction(member):
                        out[f"{qual}.{attr}"] = (member, False)
                    elif isinstance(member, (staticmethod, classmethod)) and _is_public(attr):
                        out[f"{qual}.{attr}"] = (member.__func__, False)
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_all_lists_only_existing_public_api(package):
    pkg = importlib.import_module(package)
    assert len(pkg.__all__) == len(set(pkg.__all__)), "duplicate names in __all__"
    for name in pkg.__all__:
        obj = getattr(pkg, name)  # raises when __all__ names something that is not there
        assert not inspect.ismodule(obj), f"{package}.__all__ lists the module {name}"
        assert _is_public(name), name


@pytest.mark.parametrize("qualname", sorted(public_objects()))
def test_numpydoc_docstring(qualname):
    obj, examples = public_objects()[qualname]
    assert not problems(obj, examples), f"{qualname}: " + "; ".join(problems(obj, examples))


def test_the_checker_finds_gaps():
    def f(a, b=1, *args, **kwargs):
        """Add.

        Parameters
        ----------
        a, b : int
        *args
            More.

        Examples
        --------
        >>> f(1)
        """
        return a + b

    assert problems(f) == ["Parameters lacks **kwargs", "no Returns section"]

    def g(x):
        """Print x.

        Parameters
        ----------
        x : float
        y : float
            Not a parameter.
        """
        print(x)

    assert problems(g) == ["Parameters names y, not in the signature", "no Examples section"]
    assert problems(g, examples=False) == ["Parameters names y, not in the signature"]
