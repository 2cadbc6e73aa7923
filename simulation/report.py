"""The validation step as one call: simulate the design's scenario and check a certificate on it.

``validation_step(design)`` is what ``ncskit demo`` and ``ncskit simulate`` print: one line per
certified radius with its conservatism ratio, and one line for the Lyapunov decay. Without a
certificate argument it asks ``ncskit.verification.certify`` for one.
"""
from __future__ import annotations

from dataclasses import dataclass

from .networked import Trajectory, simulate_scenario
from .scenario import Scenario, scenario_from_design
from .validation import Validation, validate

__all__ = ["ValidationStep", "validation_step", "get_certificate"]


def get_certificate(design, certificate=None):
    """``(certificate, note)``: the given one, else ``certify(design)``."""
    if certificate is not None:
        return certificate, "certificate given"
    from ncskit.verification import certify  # on use: the verification layer loads cvxpy

    return certify(design), "certificate from ncskit.verification.certify"


@dataclass(frozen=True)
class ValidationStep:
    """A run of the design's own scenario, the certificate used and the validation result."""

    trajectory: Trajectory
    certificate: object
    validation: Validation
    note: str

    def lines(self) -> list:
        """One line per certified radius (each containing "conservatism"), then the Lyapunov line."""
        head = "certificate passed" if self.validation.certificate_passed else "certificate did NOT pass all checks"
        return [f"[{head}] " + line if i == 0 else line for i, line in enumerate(self.validation.lines())]


def validation_step(design, certificate=None, scenario: Scenario | None = None, t_final: float | None = None,
                    backend: str = "vm") -> ValidationStep:
    """Simulate ``design`` (controller states kept) and validate ``certificate`` on the run.

    Parameters
    ----------
    design : Design
    certificate : Certificate, optional
        Default: ``ncskit.verification.certify(design)``.
    scenario : Scenario, optional
        Default: the design's own scenario.
    t_final : float, optional
        Horizon override for the default scenario.
    backend : {"vm", "compiled"}
    """
    scenario = scenario_from_design(design, t_final) if scenario is None else scenario
    traj = simulate_scenario(design, scenario, return_states=True, backend=backend)
    cert, note = get_certificate(design, certificate)
    return ValidationStep(trajectory=traj, certificate=cert, validation=validate(traj, cert), note=note)
