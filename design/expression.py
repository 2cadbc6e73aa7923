"""A small, safe parser for the plant expressions of a design file (``[plant] f = "-x1 - 0.8*x1^3"``).

The text is tokenized and parsed by recursive descent into a tree of a few node kinds; the tree is then
evaluated with CasADi operations. Nothing of the text is ever passed to ``eval``, ``exec`` or ``compile``.

Grammar (``^`` and ``**`` are both the power, right-associative and binding tighter than a unary minus, so
``-x1^2`` is ``-(x1^2)``)::

    sum     := product (("+" | "-") product)*
    product := unary (("*" | "/") unary)*
    unary   := ("+" | "-") unary | power
    power   := atom (("^" | "**") unary)?
    atom    := NUMBER | NAME | FUNCTION "(" sum ")" | "(" sum ")"

Names are the state ``x1 .. xn``, the constant ``pi`` and the parameters of ``[plant.params]``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import casadi as ca

__all__ = ["FUNCTIONS", "Expression", "parse_expression"]

FUNCTIONS = {"sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "exp": ca.exp, "log": ca.log, "sqrt": ca.sqrt,
             "tanh": ca.tanh, "abs": ca.fabs}
"""The functions an expression may call (one argument each), name -> CasADi operation."""

_CONSTANTS = {"pi": math.pi}
MAX_LENGTH = 10_000
"""The longest expression accepted, in characters (a plant's f is a line of text, not a program)."""
MAX_DEPTH = 100
"""The deepest nesting of parentheses, function calls and signs accepted (the parser and the evaluation recurse)."""
MAX_TERMS = 500
"""The most operators accepted in one expression (its tree is evaluated recursively)."""
_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)"
                    r"|(?P<op>\*\*|[-+*/^()]))")
_STATE = re.compile(r"x([1-9][0-9]*)$")


@dataclass(frozen=True)
class _Token:
    kind: str    # "num", "name", "op" or "end"
    text: str
    pos: int     # 1-based column in the expression


def _tokens(text: str, where: str) -> list[_Token]:
    out, i = [], 0
    while i < len(text):
        if text[i:].strip() == "":
            break
        m = _TOKEN.match(text, i)
        if m is None:
            col = i + len(text[i:]) - len(text[i:].lstrip()) + 1
            raise ValueError(f"{where} = {text!r}, column {col}: unexpected character {text[col - 1]!r}")
        kind = m.lastgroup
        out.append(_Token(kind, m.group(kind), m.start(kind) + 1))
        i = m.end()
    out.append(_Token("end", "", len(text) + 1))
    return out


class _Parser:
    """Recursive descent over the tokens; nodes are tuples ("num", v) ("x", i) ("call", f, a) ("bin", op, a, b)
    ("neg", a)."""

    def __init__(self, text: str, where: str, n: int, params: dict):
        self.text, self.where, self.n, self.params = text, where, n, params
        self.toks = _tokens(text, where)
        self.i = 0
        self.depth = 0
        operators = sum(1 for t in self.toks if t.kind == "op" and t.text not in "()")
        if operators > MAX_TERMS:
            raise ValueError(f"{where} = {text[:40]!r}...: {operators} operators, more than the {MAX_TERMS} an "
                             f"expression may have")

    def deeper(self, tok):
        """One more level of nesting at ``tok`` (refused beyond ``MAX_DEPTH``)."""
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail(tok, f"nested more than {MAX_DEPTH} levels deep")

    def fail(self, tok: _Token, reason: str):
        text = self.text if len(self.text) <= 80 else self.text[:40] + "..."
        raise ValueError(f"{self.where} = {text!r}, column {tok.pos}: {reason}")

    def peek(self) -> _Token:
        return self.toks[self.i]

    def take(self) -> _Token:
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def parse(self):
        if self.peek().kind == "end":
            self.fail(self.peek(), "empty expression")
        node = self.sum()
        tok = self.peek()
        if tok.kind != "end":
            self.fail(tok, f"unexpected {tok.text!r}")
        return node

    def sum(self):
        node = self.product()
        while self.peek().text in ("+", "-") and self.peek().kind == "op":
            op = self.take().text
            node = ("bin", op, node, self.product())
        return node

    def product(self):
        node = self.unary()
        while self.peek().text in ("*", "/") and self.peek().kind == "op":
            op = self.take().text
            node = ("bin", op, node, self.unary())
        return node

    def unary(self):
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("+", "-"):
            self.take()
            self.deeper(tok)
            operand = self.unary()
            self.depth -= 1
            return ("neg", operand) if tok.text == "-" else operand
        return self.power()

    def power(self):
        base = self.atom()
        if self.peek().kind == "op" and self.peek().text in ("^", "**"):
            self.take()
            return ("bin", "^", base, self.unary())
        return base

    def atom(self):
        tok = self.take()
        if tok.kind == "num":
            return ("num", float(tok.text))
        if tok.kind == "op" and tok.text == "(":
            self.deeper(tok)
            node = self.sum()
            self.expect(")", tok)
            self.depth -= 1
            return node
        if tok.kind == "name":
            return self.name(tok)
        self.fail(tok, "expected a number, a name or '('" if tok.kind != "end" else "unexpected end")

    def expect(self, text: str, opened: _Token):
        tok = self.take()
        if tok.text != text:
            self.fail(tok, f"expected {text!r} to close the {opened.text!r} of column {opened.pos}")

    def name(self, tok: _Token):
        word = tok.text
        if word in FUNCTIONS:
            opened = self.take()
            if opened.text != "(":
                self.fail(opened, f"function {word!r} needs '(' after it")
            self.deeper(opened)
            arg = self.sum()
            self.expect(")", opened)
            self.depth -= 1
            return ("call", word, arg)
        m = _STATE.match(word)
        if m:
            i = int(m.group(1))
            if i > self.n:
                self.fail(tok, f"state {word!r} does not exist (the plant has order n = {self.n}: x1..x{self.n})")
            return ("x", i - 1)
        if word in self.params:
            return ("num", float(self.params[word]))
        if word in _CONSTANTS:
            return ("num", _CONSTANTS[word])
        known = [f"x1..x{self.n}", "pi", *sorted(self.params), *(f"{f}()" for f in FUNCTIONS)]
        self.fail(tok, f"unknown name {word!r} (known: {', '.join(known)})")


def _evaluate(node, x):
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "x":
        return x[node[1]]
    if kind == "neg":
        return -_evaluate(node[1], x)
    if kind == "call":
        return FUNCTIONS[node[1]](_evaluate(node[2], x))
    a, b = _evaluate(node[2], x), _evaluate(node[3], x)
    op = node[1]
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if op == "/":
        return a / b
    return a ** b


@dataclass(frozen=True)
class Expression:
    """A parsed plant expression: call it on a CasADi state column to get the scalar expression.

    Parameters
    ----------
    text : str
        The expression as written.
    tree : tuple
        Its parse tree (parameters already replaced by their values).

    Examples
    --------
    >>> import casadi as ca
    >>> e = parse_expression("-c*x2 - x1^3", n=2, params={"c": 0.2})
    >>> float(ca.Function("f", [x := ca.SX.sym("x", 2)], [e(x)])([1.0, 2.0]))
    -1.4
    """

    text: str
    tree: tuple

    def __call__(self, x):
        """The expression at the state ``x``.

        Parameters
        ----------
        x : casadi.SX or MX column
            The state ``(x1, ..., xn)``.

        Returns
        -------
        casadi.SX or MX
            A scalar (a constant expression is returned as ``SX``/``MX`` of the type of ``x``).
        """
        value = _evaluate(self.tree, x)
        return value + 0 * x[0] if isinstance(value, float) else value


def parse_expression(text: str, n: int, params: dict, where: str = "expression") -> Expression:
    """Parse an expression over ``x1..xn`` and named parameters (one-line ``ValueError`` with the column).

    Parameters
    ----------
    text : str
        The expression, e.g. ``"-0.2*x2 - x1 - eps*x1^3"``.
    n : int
        The plant order (the names ``x1 .. xn`` exist).
    params : dict
        Parameter name -> number.
    where : str
        What to call the expression in messages, e.g. ``"plant.f"``.

    Returns
    -------
    Expression

    Examples
    --------
    >>> parse_expression("1 + 0.4*sin(x1)^2", n=2, params={}).tree[0]
    'bin'
    >>> parse_expression("x1 + y", n=2, params={}, where="plant.f")
    Traceback (most recent call last):
    ...
    ValueError: plant.f = 'x1 + y', column 6: unknown name 'y' (known: x1..x2, pi, sin(), cos(), tan(), exp(), log(), sqrt(), tanh(), abs())
    """
    if not isinstance(text, str):
        raise ValueError(f"{where} = {text!r}: must be a string expression over x1..x{n}")
    if len(text) > MAX_LENGTH:
        raise ValueError(f"{where} = {text[:40]!r}...: {len(text)} characters, longer than the {MAX_LENGTH} an "
                         f"expression may have")
    for name in params:
        if name in FUNCTIONS or name in _CONSTANTS or _STATE.match(name):
            raise ValueError(f"plant.params.{name}: the name is taken by a function, a constant or a state")
    return Expression(text, _Parser(text, where, n, params).parse())
