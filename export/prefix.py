"""The symbol prefix of an export: every C name of a bundle starts with it, so that several bundles link together.

The templates are written with the default prefix ``ncs``: functions and types ``ncs_...``, macros
``NCS_...``, the wrapper files ``ncs_controller.h/.c``. ``apply_prefix(text, "pend")`` renames every
name that starts with ``ncs_`` / ``NCS_`` (at a word start) to ``pend_`` / ``PEND_``; the word
"ncskit" has no underscore after "ncs" and stays. CasADi's functions get the prefix through their
names (``<prefix>_controller_step``) and their internal symbols (``ncskit.export.generated``).
"""
from __future__ import annotations

import re

__all__ = ["DEFAULT_PREFIX", "validate_prefix", "apply_prefix"]

DEFAULT_PREFIX = "ncs"
"""The prefix of the templates (and of an export without ``--prefix``)."""

_VALID = re.compile(r"[a-z][a-z0-9]*(_[a-z0-9]+)*")
_NAMES = re.compile(r"\b(ncs|NCS)_")
_KEYWORDS = {"auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum",
             "extern", "float", "for", "goto", "if", "inline", "int", "long", "register", "restrict", "return",
             "short", "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void",
             "volatile", "while"}
# names the C library reserves (str*, mem*, is*, to*, wcs* + a lower-case letter), CasADi's and FMI's own
_RESERVED = re.compile(r"(str|mem|is|to|wcs)[a-z].*|casadi.*|fmi.*")

def validate_prefix(prefix: str) -> str:
    """``prefix`` if it is a valid export prefix, else a one-line ``ValueError``.

    Parameters
    ----------
    prefix : str
        Lower-case letters and digits, words joined by single underscores, starting with a letter;
        at most 24 characters; not a C keyword nor a name the C library, CasADi or FMI reserve.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        When ``prefix`` is not valid.

    Examples
    --------
    >>> validate_prefix("pend_a")
    'pend_a'
    """
    if not isinstance(prefix, str) or not _VALID.fullmatch(prefix) or len(prefix) > 24:
        raise ValueError(f"prefix = {prefix!r}: need lower-case letters and digits (words joined by single "
                         "underscores), starting with a letter, at most 24 characters")
    if prefix in _KEYWORDS or _RESERVED.fullmatch(prefix):
        raise ValueError(f"prefix = {prefix!r}: a C keyword, or names the C library, CasADi or FMI reserve; "
                         "choose another")
    return prefix


def apply_prefix(text: str, prefix: str = DEFAULT_PREFIX) -> str:
    """``text`` with the template names ``ncs_...`` / ``NCS_...`` renamed to ``prefix``.

    Parameters
    ----------
    text : str
        A template or a file name written with the default prefix.
    prefix : str
        A ``validate_prefix`` prefix.

    Returns
    -------
    str
        Unchanged for the default prefix.

    Examples
    --------
    >>> apply_prefix("ncs_state s; NCS_OK; ncskit; x_ncs_y", "pend")
    'pend_state s; PEND_OK; ncskit; x_ncs_y'
    """
    if prefix == DEFAULT_PREFIX:
        return text
    validate_prefix(prefix)
    return _NAMES.sub(lambda m: (prefix if m.group(1) == "ncs" else prefix.upper()) + "_", text)
