"""C literals for the generated files: numbers, arrays, strings, identifiers and ``#define`` lines.

A number is written with ``repr`` (the shortest text that reads back as the same double), so a
constant in a generated header is bit for bit the value ncskit computed with.
"""
from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["c_number", "c_array", "c_string", "c_identifier", "c_define"]


def c_number(value) -> str:
    """A C double literal that reads back as exactly ``float(value)``.

    Parameters
    ----------
    value : float
        A finite number or +-inf (written ``HUGE_VAL`` from ``<math.h>``).

    Returns
    -------
    str
        The literal, always with a decimal point or an exponent.

    Raises
    ------
    ValueError
        When ``value`` is NaN (no design constant may be NaN).

    Examples
    --------
    >>> c_number(2), c_number(0.1), c_number(float("inf"))
    ('2.0', '0.1', 'HUGE_VAL')
    """
    v = float(value)
    if math.isnan(v):
        raise ValueError("export-c: a design constant is NaN")
    if math.isinf(v):
        return "HUGE_VAL" if v > 0 else "(-HUGE_VAL)"
    text = repr(v)
    return text if any(ch in text for ch in ".en") else text + ".0"


def c_array(values) -> str:
    """A C array initializer ``{a, b, ...}`` of ``c_number`` literals.

    Parameters
    ----------
    values : array_like
        Numbers (flattened in C order).

    Returns
    -------
    str

    Examples
    --------
    >>> c_array([1, -2.5])
    '{1.0, -2.5}'
    """
    return "{" + ", ".join(c_number(v) for v in np.ravel(values)) + "}"


def c_string(text: str) -> str:
    """A C string literal of ``text`` (printable ASCII; quotes and backslashes escaped).

    Parameters
    ----------
    text : str

    Returns
    -------
    str

    Examples
    --------
    >>> c_string('a "b"')
    '"a \\\\"b\\\\""'
    """
    return json.dumps(str(text))


def c_identifier(key: str) -> str:
    """``key`` as an upper-case C identifier part (other characters become ``_``).

    Parameters
    ----------
    key : str

    Returns
    -------
    str
        Prefixed with ``R_`` when it would start with a digit.

    Examples
    --------
    >>> c_identifier("adaptive-weights"), c_identifier("2nd")
    ('ADAPTIVE_WEIGHTS', 'R_2ND')
    """
    ident = "".join(ch.upper() if ch.isalnum() else "_" for ch in key)
    return ident if ident and not ident[0].isdigit() else "R_" + ident


def c_define(name: str, value, comment: str = "") -> str:
    """One aligned ``#define NAME value`` line, with an optional trailing comment.

    Parameters
    ----------
    name : str
        Macro name.
    value : object
        Macro body (``str(value)``).
    comment : str
        Written as ``/* comment */`` in column 73.

    Returns
    -------
    str

    Examples
    --------
    >>> c_define("NCS_N", 2).split()
    ['#define', 'NCS_N', '2']
    """
    line = f"#define {name:32s} {value}"
    return f"{line:72s} /* {comment} */" if comment else line
