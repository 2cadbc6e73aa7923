"""CasADi's C for the export: its functions under the export's symbol prefix, and float code calling float libm.

``generated_sources(fun, stem, real, prefix)`` is the one place the export turns a CasADi Function
into the files ``<stem>.c`` / ``<stem>.h`` of a bundle:

- the internal symbols CasADi gives external linkage (``<prefix>_<stem>_fmin``, ``_sq``,
  ``_casadi_version``, ...) carry the export's prefix, so that two exports with different prefixes
  link into one program (the entry point is named by the Function, e.g. ``<prefix>_controller_step``);
- with ``real = "float"`` every call of a ``<math.h>`` function is renamed to its float version
  (``exp`` -> ``expf``, ``fmin`` -> ``fminf``, ...). CasADi writes the double names whatever
  ``casadi_real`` is, so a float build would otherwise convert every argument to double and call the
  double function: software-emulated on an FPU that is single precision only (Cortex-M4F). Every
  constant is assigned to a ``casadi_real`` variable before use, so no other double arithmetic remains
  (``double_math_calls`` checks the text);
- a preamble silences only the unused-parameter warning of CasADi's entry points.
"""
from __future__ import annotations

import re

import casadi as ca

from ncskit.design.codegen import generate_c

__all__ = ["MATH_FUNCTIONS", "generated_sources", "double_math_calls", "float_math"]

MATH_FUNCTIONS = ("exp", "expm1", "log", "log1p", "log10", "sqrt", "cbrt", "pow", "hypot", "sin", "cos", "tan",
                  "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "asinh", "acosh", "atanh", "erf", "erfc",
                  "fabs", "floor", "ceil", "round", "trunc", "fmod", "fmin", "fmax", "copysign")
"""C99 ``<math.h>`` functions that CasADi's code may call, each with a float version (name + ``f``)."""

_MATH_CALL = re.compile(r"(?<![\w.])(" + "|".join(MATH_FUNCTIONS) + r")(\s*\()")

_PREAMBLE = """\
/* ncskit export-c: CasADi's generated entry points keep parameters they do not use (iw, w, mem); silence only
 * that warning, so that -Wall -Wextra -Werror builds. The code below is CasADi's output, unchanged@FLOAT_NOTE@. */
#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
"""
_FLOAT_NOTE = " but for\n * the math calls, renamed to their float versions (exp -> expf, fmin -> fminf, ...)"


def float_math(text: str) -> str:
    """``text`` with every call of a ``MATH_FUNCTIONS`` function renamed to its float version.

    Parameters
    ----------
    text : str
        C source.

    Returns
    -------
    str
        ``exp(`` becomes ``expf(`` and so on; identifiers that merely end in such a name
        (``casadi_fmin(``) are left alone.

    Examples
    --------
    >>> float_math("a=exp(b); c=casadi_fmin(a, b); return fmin(x, y);")
    'a=expf(b); c=casadi_fmin(a, b); return fminf(x, y);'
    """
    return _MATH_CALL.sub(lambda m: m.group(1) + "f" + m.group(2), text)


def double_math_calls(text: str) -> list[str]:
    """The double ``<math.h>`` calls left in C text (empty for a correct float export).

    Parameters
    ----------
    text : str
        C source.

    Returns
    -------
    list of str
        The function names called, in order of appearance (with repeats).

    Examples
    --------
    >>> double_math_calls("x = expf(y) + exp(z);")
    ['exp']
    """
    return [m.group(1) for m in _MATH_CALL.finditer(text)]


def generated_sources(fun: ca.Function, stem: str, real: str, prefix: str) -> dict[str, str]:
    """CasADi's C of ``fun`` as the bundle's ``<stem>.c`` and ``<stem>.h``.

    Parameters
    ----------
    fun : casadi.Function
        The function (its name is the C entry point).
    stem : str
        File stem in the bundle ("controller", "plant").
    real : {"double", "float"}
        ``casadi_real``; float also gets float libm calls (``float_math``).
    prefix : str
        The export's symbol prefix: CasADi's internal external-linkage symbols become
        ``<prefix>_<stem>_...``.

    Returns
    -------
    dict
        ``{"<stem>.c": text, "<stem>.h": text}``.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> texts = generated_sources(ca.Function("a_f", [x], [ca.exp(x)]), "f", "float", "a")
    >>> "a_f_casadi_version" in texts["f.c"], "expf(" in texts["f.c"], double_math_calls(texts["f.c"])
    (True, True, [])
    """
    texts = generate_c(fun, f"{prefix}_{stem}", real=real, with_header=True)
    source, header = texts[f"{prefix}_{stem}.c"], texts[f"{prefix}_{stem}.h"]
    if real == "float":
        source = float_math(source)
    preamble = _PREAMBLE.replace("@FLOAT_NOTE@", _FLOAT_NOTE if real == "float" else "")
    return {f"{stem}.c": preamble + source, f"{stem}.h": header}
