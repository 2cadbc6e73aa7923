"""The named check: one condition of the proof, its computed value, its threshold and the verdict."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["Check", "make_check", "compare"]


@dataclass(frozen=True)
class Check:
    """One condition of docs/theory.md.

    Parameters
    ----------
    name : str
        Stable identifier (used by tests, JSON and the CLI table).
    passed : bool
        Verdict of the condition as the code checks it.
    value, threshold : float
        The computed quantity and the bound it is compared with (``relation`` says how).
    explanation : str
        One line: what was computed and why it passes or fails.
    equation : str
        Equation label in docs/theory.md, e.g. ``"(T5)"``.
    relation : str
        ``"<"``, ``"<="``, ``">"`` or ``">="``: passed means ``value relation threshold`` (plus side conditions).
    data : dict
        Extra numbers (e.g. a counterexample point); JSON-serializable.

    Examples
    --------
    >>> Check("demo", True, 0.5, 1.0, "0.5 < 1", "(T0)").relation
    '<'
    """

    name: str
    passed: bool
    value: float
    threshold: float
    explanation: str
    equation: str
    relation: str = "<"
    data: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The check as JSON types (inf and nan as the strings "inf", "-inf", "nan").

        Returns
        -------
        dict
        """
        return {
            "name": self.name,
            "passed": bool(self.passed),
            "value": _num(self.value),
            "threshold": _num(self.threshold),
            "relation": self.relation,
            "explanation": self.explanation,
            "equation": self.equation,
            "data": self.data,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Check":
        """The check written by ``to_dict``.

        Parameters
        ----------
        d : dict
            As ``to_dict`` returns it.

        Returns
        -------
        Check

        Examples
        --------
        >>> c = make_check("demo", 0.5, 1.0, "<", "0.5 < 1", "(T0)")
        >>> Check.from_dict(c.to_dict()) == c
        True
        """
        return cls(name=d["name"], passed=bool(d["passed"]), value=_unnum(d["value"]),
                   threshold=_unnum(d["threshold"]), explanation=d.get("explanation", ""),
                   equation=d.get("equation", ""), relation=d.get("relation", "<"), data=d.get("data", {}))


def _num(v):
    """A JSON-safe float: nan and +-inf as strings."""
    v = float(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _unnum(v):
    """The inverse of ``_num``."""
    return float(v)


def compare(value: float, threshold: float, relation: str) -> bool:
    """``value relation threshold`` with NaN counted as a failure.

    Parameters
    ----------
    value, threshold : float
    relation : str
        ``"<"``, ``"<="``, ``">"`` or ``">="``.

    Returns
    -------
    bool

    Examples
    --------
    >>> compare(1.0, 2.0, "<"), compare(float("nan"), 2.0, "<")
    (True, False)
    """
    if math.isnan(value) or math.isnan(threshold):
        return False
    return {"<": value < threshold, "<=": value <= threshold, ">": value > threshold,
            ">=": value >= threshold}[relation]


def make_check(name, value, threshold, relation, explanation, equation, extra_ok=True, data=None) -> Check:
    """Build a Check whose verdict is ``compare(value, threshold, relation) and extra_ok``.

    Parameters
    ----------
    name : str
        Stable identifier of the condition.
    value, threshold : float
        The computed quantity and its bound.
    relation : str
        ``"<"``, ``"<="``, ``">"`` or ``">="``.
    explanation : str
        One line: what was computed.
    equation : str
        Label in docs/theory.md, e.g. ``"(T7)"``.
    extra_ok : bool
        A side condition the verdict also needs (e.g. a numpy re-check).
    data : dict, optional
        Extra JSON-serializable numbers.

    Returns
    -------
    Check

    Examples
    --------
    >>> make_check("demo", 0.5, 1.0, "<", "0.5 < 1", "(T0)").passed
    True
    """
    ok = compare(float(value), float(threshold), relation) and bool(extra_ok)
    return Check(name, ok, float(value), float(threshold), explanation, equation, relation, dict(data or {}))
