"""The Certificate: every check, the radii, alpha, beta and the Lyapunov function; versioned JSON."""
from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from .checks import Check
from .checks import _num as _f  # JSON-safe float: nan/inf as strings

__all__ = ["Certificate", "CERTIFICATE_FORMAT"]

CERTIFICATE_FORMAT = "ncskit-certificate/1"


@dataclass
class Certificate:
    """Result of ``certify``.

    Attributes
    ----------
    design_hash : str
    passed : bool
        True only when every check passed.
    checks : list of Check
    radii : dict
        "observer" (||x(t-T) - xi_hat(t)||), "prediction" (||x(t+T) - x_p(t)||), "tracking"
        (||x(t) - x_d(t-T)||), plus "output" (|y~|), "sliding" (|s|), "adaptive_output", "adaptive_weights";
        inf where the theorem's conditions fail.
    alpha, beta : float
        V' <= -alpha V + beta for V = lyapunov(...) (Theorem 1a, (T9)).
    P : ndarray
        The matrix of V_e(e) = e^T P e.
    xi_hat_slice : (start, stop)
        Where xi_hat sits in the controller state.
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
        return [c for c in self.checks if not c.passed]

    def check(self, name: str) -> Check:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def lyapunov(self, xi, ctrl_states) -> np.ndarray:
        """V_e = e^T P e with e = xi - xi_hat for each row (xi: (N, n), ctrl_states: (N, controller size))."""
        xi = np.atleast_2d(np.asarray(xi, float))
        cs = np.atleast_2d(np.asarray(ctrl_states, float))
        a, b = self.xi_hat_slice
        e = xi - cs[:, a:b]
        return np.einsum("ki,ij,kj->k", e, self.P, e)

    def digest(self) -> dict:
        return {"design_hash": self.design_hash, "passed": bool(self.passed),
                "radii": {k: _f(v) for k, v in self.radii.items()}}

    def to_dict(self) -> dict:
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
        return json.dumps(self.to_dict(), indent=2, sort_keys=False)

    @classmethod
    def from_json(cls, text: str, design=None) -> "Certificate":
        """Parse JSON; with ``design`` given, refuse (ValueError) a certificate for another design hash."""
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"certificate: not valid JSON ({exc})") from None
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
