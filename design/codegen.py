"""C code generation shared by the layers above: CasADi's generator for one Function, and C templates.

``generate_c(fun)`` is the one path from a CasADi Function to C text. The export
(``ncskit.export``) and the compiled simulation backend (``ncskit.simulation.compiled``) both call
it. CasADi's ``CodeGenerator.generate(prefix)`` writes into a fresh temporary directory given as
the prefix, so the process's working directory is never changed (safe with threads).

``fill_placeholders(template, values)`` fills the ``@NAME@`` placeholders of a C (or build file)
template and refuses a template with a placeholder left unfilled or a value that no placeholder
uses, so that a template and the code that fills it cannot drift apart silently.

This module imports only CasADi and the standard library: it sits in the lowest layer so that
every layer above may use it.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path

import casadi as ca

__all__ = ["C_REAL_TYPES", "fill_placeholders", "generate_c", "placeholders"]

C_REAL_TYPES = ("double", "float")
"""Scalar types CasADi can generate (``casadi_real``)."""

_PLACEHOLDER = re.compile(r"@([A-Z][A-Z0-9_]*)@")


def generate_c(fun: ca.Function, stem: str | None = None, *, real: str = "double",
               with_header: bool = False) -> dict[str, str]:
    """CasADi's C code for ``fun``, as text.

    Parameters
    ----------
    fun : casadi.Function
        The function to generate (its name is the exported C symbol).
    stem : str, optional
        File stem of the generated source (default ``fun.name()``): ``<stem>.c`` and, with
        ``with_header``, ``<stem>.h``.
    real : {"double", "float"}
        ``casadi_real`` of the generated code.
    with_header : bool
        Also generate the header declaring the entry points and their work sizes.

    Returns
    -------
    dict
        File name -> C text, exactly as CasADi writes it (``casadi_int`` is ``long long int``).

    Raises
    ------
    ValueError
        When ``real`` is not one of ``C_REAL_TYPES``.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> texts = generate_c(ca.Function("twice", [x], [2 * x]))
    >>> sorted(texts)
    ['twice.c']
    >>> "twice(const casadi_real** arg" in texts["twice.c"]
    True
    """
    if real not in C_REAL_TYPES:
        raise ValueError(f"real = {real!r}: must be one of {C_REAL_TYPES}")
    stem = fun.name() if stem is None else stem
    opts = {"with_header": bool(with_header), "casadi_real": real, "casadi_int": "long long int"}
    names = [f"{stem}.c"] + ([f"{stem}.h"] if with_header else [])
    with tempfile.TemporaryDirectory(prefix="ncskit-cg-") as tmp:
        cg = ca.CodeGenerator(f"{stem}.c", opts)
        cg.add(fun)
        cg.generate(str(Path(tmp)) + "/")  # a directory prefix: no chdir
        return {name: (Path(tmp) / name).read_text() for name in names}


def placeholders(template: str) -> set[str]:
    """The names of the ``@NAME@`` placeholders in ``template``.

    Parameters
    ----------
    template : str
        Template text; a placeholder is ``@`` + upper-case letters, digits, ``_`` + ``@``.

    Returns
    -------
    set of str
        Placeholder names without the ``@`` delimiters.

    Examples
    --------
    >>> sorted(placeholders("int @NAME@(void) { return @VALUE@; }"))
    ['NAME', 'VALUE']
    """
    return set(_PLACEHOLDER.findall(template))


def fill_placeholders(template: str, values: dict, what: str = "template") -> str:
    """``template`` with every ``@NAME@`` replaced by ``str(values[NAME])``.

    Parameters
    ----------
    template : str
        Text with ``@NAME@`` placeholders.
    values : dict
        Placeholder name -> value; exactly the names the template uses.
    what : str
        The template's name, for the error message.

    Returns
    -------
    str
        The filled text.

    Raises
    ------
    ValueError
        When a placeholder has no value or a value has no placeholder.

    Examples
    --------
    >>> fill_placeholders("#define N @N@", {"N": 3})
    '#define N 3'
    """
    used = placeholders(template)
    missing, unused = sorted(used - set(values)), sorted(set(values) - used)
    if missing or unused:
        raise ValueError(f"{what}: placeholders without a value {missing!r}, values without a placeholder "
                         f"{unused!r}")
    return _PLACEHOLDER.sub(lambda match: str(values[match.group(1)]), template)
