"""Shared fixtures of the simulation tests: the pendulum benchmark and Certificate test doubles.

``FakeCertificate`` has what ``ncskit.verification.Certificate`` offers (the
attributes and methods simulation consumes, plus JSON and digest), so the validation is tested
independently of the verification layer; the real ``certify`` is exercised in
test_validation.py as well.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import pytest

from ncskit.design import controller_layout, pendulum_design


@dataclass
class FakeCheck:
    name: str
    passed: bool
    value: float
    threshold: float
    explanation: str = ""
    equation: str = ""


@dataclass
class FakeCertificate:
    """A certificate of the Certificate's shape; V = (xi - xi_hat)^T P (xi - xi_hat) with P = I."""

    design_hash: str
    radii: dict
    alpha: float
    beta: float
    passed: bool = True
    checks: list = field(default_factory=list)
    xi_hat_slice: tuple = (0, 2)

    def failed(self):
        return [c for c in self.checks if not c.passed]

    def lyapunov(self, xi, ctrl_states):
        xi = np.atleast_2d(np.asarray(xi, float))
        cs = np.atleast_2d(np.asarray(ctrl_states, float))
        e = xi - cs[:, self.xi_hat_slice[0]:self.xi_hat_slice[1]]
        return np.sum(e * e, axis=1)

    def to_json(self):
        return json.dumps({"format": "fake-certificate/1", "design_hash": self.design_hash, "passed": self.passed,
                           "checks": [c.__dict__ for c in self.checks], "radii": self.radii,
                           "alpha": self.alpha, "beta": self.beta})

    @classmethod
    def from_json(cls, text, design=None):
        d = json.loads(text)
        if design is not None and d["design_hash"] != design.hash:
            raise ValueError("certificate is for another design")
        return cls(d["design_hash"], d["radii"], d["alpha"], d["beta"], d["passed"],
                   [FakeCheck(**c) for c in d["checks"]])

    def digest(self):
        return {"design_hash": self.design_hash, "passed": self.passed, "radii": self.radii}


@pytest.fixture(scope="session")
def design():
    return pendulum_design()


@pytest.fixture(scope="session")
def short_run(design):
    """3 s of the benchmark with the controller states (CasADi VM)."""
    from ncskit.simulation.networked import simulate

    return simulate(design, 3.0, return_states=True)


@pytest.fixture
def make_certificate(design):
    def make(radii, alpha=0.01, beta=1e3, passed=True):
        assert controller_layout(design).slice("xi_hat") == slice(0, 2)
        return FakeCertificate(design.hash, dict(radii), alpha, beta, passed,
                               [FakeCheck("fake", passed, 0.0, 1.0)])

    return make
