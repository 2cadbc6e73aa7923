"""What an SX Function computes, read from its instruction list: operation counts and fresh output entries.

``operation_counts`` is the cost of one evaluation (the header's ``NCS_STEP_FLOPS``);
``fresh_state_ranges`` tells the C wrapper which entries of ``state_next`` the controller step
computes, so that it checks only those for NaN/inf (the others copy finite input entries).
"""
from __future__ import annotations

from collections import Counter

import casadi as ca

__all__ = ["operation_counts", "fresh_state_ranges"]

_OP_NAMES = {getattr(ca, a): a[3:] for a in dir(ca) if a.startswith("OP_") and isinstance(getattr(ca, a), int)}
_ARITH = {"ADD", "SUB", "MUL", "DIV", "NEG", "SQ", "TWICE", "INV", "FMA"}
_COMPARE = {"FMIN", "FMAX", "LT", "LE", "EQ", "NE", "NOT", "AND", "OR", "IF_ELSE_ZERO", "FABS", "SIGN", "COPYSIGN",
            "FLOOR", "CEIL"}
_DATA = {"INPUT", "OUTPUT", "CONST", "PARAMETER"}


def operation_counts(fun: ca.Function) -> dict:
    """Floating-point operations of one evaluation of an SX Function, from its instruction list.

    Parameters
    ----------
    fun : casadi.Function
        An SX Function (``fun.is_a("SXFunction")``).

    Returns
    -------
    dict
        ``by_op`` (count per CasADi operation name), ``arithmetic`` (+, -, *, /, neg, square, twice: one
        flop each; FMA counts 2), ``compare`` (min/max/select/comparisons), ``transcendental`` (exp, sin, tanh,
        sqrt, pow, ...: one library call each), ``data`` (inputs, outputs, constants) and ``flops``
        (arithmetic + compare + transcendental, each transcendental counted once).

    Raises
    ------
    ValueError
        When ``fun`` is not an SX Function.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> ops = operation_counts(ca.Function("f", [x], [ca.sin(x) * x + 1]))
    >>> ops["arithmetic"], ops["transcendental"], ops["flops"]
    (2, 1, 3)
    """
    if not fun.is_a("SXFunction"):
        raise ValueError(f"operation_counts: {fun.name()!r} is not an SX Function")
    by_op = Counter(_OP_NAMES.get(fun.instruction_id(k), str(fun.instruction_id(k)))
                    for k in range(fun.n_instructions()))
    arith = sum(v * (2 if k == "FMA" else 1) for k, v in by_op.items() if k in _ARITH)
    compare = sum(v for k, v in by_op.items() if k in _COMPARE)
    data = sum(v for k, v in by_op.items() if k in _DATA)
    trans = sum(v for k, v in by_op.items() if k not in _ARITH | _COMPARE | _DATA)
    return {"by_op": dict(by_op), "arithmetic": arith, "compare": compare, "transcendental": trans, "data": data,
            "flops": arith + compare + trans}


def fresh_state_ranges(fun: ca.Function, output: int = 1) -> list[tuple[int, int]]:
    """``(offset, length)`` ranges of an output that the function computes (all else copies an input entry).

    Parameters
    ----------
    fun : casadi.Function
        An SX Function, e.g. the controller step ``(y_m, ref, valid, state) -> (u, state_next, aux)``.
    output : int
        Which output to inspect (default 1, ``state_next`` of the controller step).

    Returns
    -------
    list of (int, int)
        Sorted, disjoint, merged ranges. Entries outside them are pure copies of an input entry (the
        shift-register buffers), hence finite whenever the inputs are; the C wrapper checks only these
        ranges for NaN/inf.

    Examples
    --------
    >>> import casadi as ca
    >>> s = ca.SX.sym("s", 3)
    >>> shift = ca.Function("shift", [s], [ca.vertcat(2 * s[0], s[0], s[1])])
    >>> fresh_state_ranges(shift, output=0)
    [(0, 1)]
    """
    result = fun.call(fun.sx_in())[output]
    ranges: list[list[int]] = []
    for i in range(result.numel()):
        if result[i].is_symbolic():
            continue
        if ranges and ranges[-1][0] + ranges[-1][1] == i:
            ranges[-1][1] += 1
        else:
            ranges.append([i, 1])
    return [(a, b) for a, b in ranges]
