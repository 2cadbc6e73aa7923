"""The Certificate: every check, the radii, alpha, beta and the Lyapunov function; versioned JSON."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields

import numpy as np

from .checks import Check
from .checks import _num as _f  # JSON-safe float: nan/inf as strings

__all__ = ["Certificate", "CERTIFICATE_FORMAT", "ERROR_RADII", "jsonable_fields", "format_number"]

CERTIFICATE_FORMAT = "ncskit-certificate/1"
"""The ``format`` of the certificate's JSON; ``Certificate.from_json`` reads only this one."""

ERROR_RADII = ("observer", "prediction", "tracking")
"""The radii of the three state errors a simulation measures: observer ||x(t-T) - xi_hat(t)||, prediction
||x(t+T) - x_p(t)|| and tracking ||x(t) - x_d(t-T)|| (keys of ``Certificate.radii``, which holds more)."""


def format_number(value) -> str:
    """A number as the certificate's tables print it: 5 significant digits; inf and nan as they are.

    Parameters
    ----------
    value : float

    Returns
    -------
    str

    Examples
    --------
    >>> format_number(0.0214728), format_number(float("inf"))
    ('0.021473', 'inf')
    """
    if isinstance(value, float) and (math.isinf(value) or math.isnan(value)):
        return str(value)
    return f"{value:.5g}"


def jsonable_fields(record) -> dict:
    """The fields of a dataclass as JSON types (arrays as nested lists), in field order.

    Parameters
    ----------
    record : dataclass instance

    Returns
    -------
    dict

    Examples
    --------
    >>> @dataclass(frozen=True)
    ... class Bound:
    ...     r: float
    ...     P: np.ndarray
    >>> jsonable_fields(Bound(r=1.0, P=np.eye(1)))
    {'r': 1.0, 'P': [[1.0]]}
    """
    return {f.name: _jsonable(getattr(record, f.name)) for f in fields(record)}


def _jsonable(v):
    return v.tolist() if isinstance(v, np.ndarray) else v


@dataclass
class Certificate:
    """Result of ``certify``: every check, the radii, the Lyapunov function of Theorem 1 (a) and the constants.

    Parameters
    ----------
    design_hash : str
        ``Design.hash`` of the certified design.
    passed : bool
        True only when every check passed.
    checks : list of Check
        In the order of docs/theory.md.
    radii : dict
        "observer" (||x(t-T) - xi_hat(t)||), "prediction" (||x(t+T) - x_p(t)||), "tracking"
        (||x(t) - x_d(t-T)||) (the ``ERROR_RADII``), plus "observer_all_time" (T9b), "output" (|y~|),
        "sliding" (|s|), "adaptive_output", "adaptive_weights"; inf where the theorem's conditions fail.
    alpha, beta : float
        V' <= -alpha V + beta for V = lyapunov(...) (Theorem 1a, (T9)).
    P : ndarray
        The matrix of V_e(e) = e^T P e.
    xi_hat_slice : (start, stop)
        Where xi_hat sits in the controller state.
    constants : dict
        The numbers of every stage (assumptions, bounds of each theorem step) as JSON types.
    wall_time : float
        Seconds ``certify`` took.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.verification import certify
    >>> cert = certify(pendulum_design(), starts=2)
    >>> cert.passed, len(cert.checks)
    (True, 21)
    """

    design_hash: str
    passed: bool
    checks: list
    radii: dict
    alpha: float
    beta: float
    P: np.ndarray
    xi_hat_slice: tuple
    constants: dict = field(default_factory=dict)
    wall_time: float = 0.0

    def failed(self) -> list:
        """The checks that failed.

        Returns
        -------
        list of Check
        """
        return [c for c in self.checks if not c.passed]

    def table(self) -> str:
        """Every check as a fixed-width row (name, pass/FAIL, value, relation, threshold, equation).

        A feasibility check (``value < inf``: the value is finite exactly when its LMI was solved) reads
        ``(feasible)``; a failed check is followed by its explanation.

        Returns
        -------
        str

        Examples
        --------
        >>> from ncskit.verification.checks import Check
        >>> cert = Certificate("0" * 64, True, [Check("lmi", True, 2.0, math.inf, "solved", "(T10)")], {}, 1.0,
        ...                    0.0, np.eye(1), (0, 1))
        >>> [line.split() for line in cert.table().splitlines()[::2]]
        [['check', 'result', 'value', 'threshold', 'eq.'], ['lmi', 'pass', '2', '(feasible)', '(T10)']]
        """
        header = f"{'check':28s} {'result':6s} {'value':>12s}    {'threshold':<12s} {'eq.':7s}"
        lines = [header, "-" * len(header)]
        for c in self.checks:
            relation, threshold = ("", "(feasible)") if c.threshold == math.inf and c.relation == "<" else \
                (c.relation, format_number(c.threshold))
            lines.append(f"{c.name:28s} {'pass' if c.passed else 'FAIL':6s} {format_number(c.value):>12s} "
                         f"{relation:2s} {threshold:<12s} {c.equation:7s}")
            if not c.passed:
                lines.append(f"    {c.explanation}")
        return "\n".join(lines)

    def summary(self) -> str:
        """The radii, alpha and beta, and the verdict with the count of checks that pass.

        Returns
        -------
        str

        Examples
        --------
        >>> from ncskit.verification.checks import Check
        >>> cert = Certificate("0" * 64, False, [Check("gain_condition", False, 2.0, 1.0, "too large", "(T7)")],
        ...                    {"observer": math.inf}, 0.0, math.inf, np.eye(1), (0, 1))
        >>> print(cert.summary())
        radii: observer inf
        V' <= -alpha V + beta with alpha = 0, beta = inf; certify took 0.00 s
        <BLANKLINE>
        FAILED: 0/1 checks pass (failed: gain_condition)
        """
        failed = self.failed()
        verdict = f"{'PASSED' if self.passed else 'FAILED'}: {len(self.checks) - len(failed)}/{len(self.checks)} " \
                  "checks pass" + ("" if self.passed else " (failed: " + ", ".join(c.name for c in failed) + ")")
        return "\n".join([
            "radii: " + ", ".join(f"{k} {format_number(v)}" for k, v in self.radii.items()),
            f"V' <= -alpha V + beta with alpha = {format_number(self.alpha)}, beta = {format_number(self.beta)}; "
            f"certify took {self.wall_time:.2f} s", "", verdict])

    def check(self, name: str) -> Check:
        """The check called ``name`` (KeyError when there is none).

        Parameters
        ----------
        name : str
            E.g. ``"gain_condition"``.

        Returns
        -------
        Check
        """
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def lyapunov(self, xi, ctrl_states) -> np.ndarray:
        """V_e = e^T P e with e = xi - xi_hat for each row.

        Parameters
        ----------
        xi : (N, n) array
            The delayed plant states x(t - T).
        ctrl_states : (N, controller state size) array
            The controller states (xi_hat at ``xi_hat_slice``).

        Returns
        -------
        (N,) ndarray
        """
        xi = np.atleast_2d(np.asarray(xi, float))
        cs = np.atleast_2d(np.asarray(ctrl_states, float))
        a, b = self.xi_hat_slice
        e = xi - cs[:, a:b]
        return np.einsum("ki,ij,kj->k", e, self.P, e)

    def digest(self) -> dict:
        """What an export carries: the design hash, the verdict and the radii (JSON types).

        Returns
        -------
        dict
            ``{"design_hash", "passed", "radii"}``.
        """
        return {"design_hash": self.design_hash, "passed": bool(self.passed),
                "radii": {k: _f(v) for k, v in self.radii.items()}}

    def to_dict(self) -> dict:
        """The certificate as JSON types (format ``CERTIFICATE_FORMAT``).

        Returns
        -------
        dict
        """
        return {
            "format": CERTIFICATE_FORMAT,
            "design_hash": self.design_hash,
            "passed": bool(self.passed),
            "checks": [c.to_dict() for c in self.checks],
            "radii": {k: _f(v) for k, v in self.radii.items()},
            "alpha": _f(self.alpha),
            "beta": _f(self.beta),
            "lyapunov": {"P": np.asarray(self.P).tolist(), "xi_hat_slice": list(self.xi_hat_slice),
                         "form": "V = (xi - xi_hat)^T P (xi - xi_hat)"},
            "constants": self.constants,
            "wall_time": self.wall_time,
        }

    def to_json(self) -> str:
        """``to_dict`` as indented JSON text.

        Returns
        -------
        str
        """
        return json.dumps(self.to_dict(), indent=2, sort_keys=False)

    @classmethod
    def from_json(cls, text: str, design=None) -> "Certificate":
        """Parse the JSON text of ``to_json``; see ``from_dict``.

        Parameters
        ----------
        text : str
        design : ncskit.design.Design, optional
            When given, a certificate for another design hash is refused (ValueError).

        Returns
        -------
        Certificate
        """
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"certificate: not valid JSON ({exc})") from None
        return cls.from_dict(d, design)

    @classmethod
    def from_dict(cls, d: dict, design=None) -> "Certificate":
        """The certificate of a ``to_dict`` mapping; ValueError (one line) for another format, for a verdict that
        disagrees with its checks, or (``design`` given) for another design hash.

        Parameters
        ----------
        d : dict
        design : ncskit.design.Design, optional

        Returns
        -------
        Certificate
        """
        if not isinstance(d, dict) or d.get("format") != CERTIFICATE_FORMAT:
            fmt = d.get("format") if isinstance(d, dict) else None
            raise ValueError(f"certificate: format = {fmt!r}, this ncskit reads {CERTIFICATE_FORMAT!r}")
        if design is not None and d.get("design_hash") != design.hash:
            raise ValueError(f"certificate is for design {str(d.get('design_hash'))[:12]}, "
                             f"not for this design {design.hash[:12]}")
        checks = [Check.from_dict(c) for c in d["checks"]]
        passed = bool(d["passed"])
        if passed != all(c.passed for c in checks):
            raise ValueError("certificate: 'passed' disagrees with its checks")
        lyap = d["lyapunov"]
        return cls(design_hash=d["design_hash"], passed=passed, checks=checks,
                   radii={k: float(v) for k, v in d["radii"].items()}, alpha=float(d["alpha"]),
                   beta=float(d["beta"]), P=np.array(lyap["P"], float), xi_hat_slice=tuple(lyap["xi_hat_slice"]),
                   constants=d.get("constants", {}), wall_time=float(d.get("wall_time", 0.0)))
