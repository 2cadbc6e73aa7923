"""Rendering of the export's template files (``ncskit/export/templates/*.in``, shipped as package data).

A template is a file with ``@NAME@`` placeholders (``ncskit.design.codegen.fill_placeholders``):
rendering it needs exactly the values it names, no more and no fewer, so that a template edited
without the code (or the reverse) fails at once instead of writing a half-filled file.
"""
from __future__ import annotations

from importlib import resources

from ncskit.design.codegen import fill_placeholders, placeholders

__all__ = ["template_names", "template_text", "template_placeholders", "render_template"]

_TEMPLATES = resources.files(__package__).joinpath("templates")


def template_names() -> tuple[str, ...]:
    """The template files shipped with ncskit.

    Returns
    -------
    tuple of str
        File names (``*.in``), sorted.

    Examples
    --------
    >>> "Makefile.in" in template_names()
    True
    """
    return tuple(sorted(p.name for p in _TEMPLATES.iterdir() if p.name.endswith(".in")))


def template_text(name: str) -> str:
    """The text of template ``name``.

    Parameters
    ----------
    name : str
        A name of ``template_names()``.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        When there is no such template.

    Examples
    --------
    >>> template_text("Makefile.in").startswith("# Makefile")
    True
    """
    if name not in template_names():
        raise ValueError(f"template {name!r}: no such template (have {', '.join(template_names())})")
    return _TEMPLATES.joinpath(name).read_text()


def template_placeholders(name: str) -> set[str]:
    """The placeholder names template ``name`` needs.

    Parameters
    ----------
    name : str
        A name of ``template_names()``.

    Returns
    -------
    set of str

    Examples
    --------
    >>> sorted(template_placeholders("CMakeLists.txt.in"))
    ['DESIGN_HASH12', 'TARGET_CMAKE']
    """
    return placeholders(template_text(name))


def render_template(name: str, values: dict) -> str:
    """Template ``name`` with its placeholders filled from ``values``.

    Parameters
    ----------
    name : str
        A name of ``template_names()``.
    values : dict
        Placeholder name -> value (``str(value)`` is inserted); exactly the template's placeholders.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        When a placeholder has no value or a value has no placeholder.

    Examples
    --------
    >>> render_template("CMakeLists.txt.in", {"DESIGN_HASH12": "0123456789ab", "TARGET_CMAKE": ""}).splitlines()[0]
    '# CMake build of the ncskit export of design 0123456789ab. No Python needed.'
    """
    return fill_placeholders(template_text(name), values, f"template {name}")
