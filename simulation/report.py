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
    """The certificate to validate: the given one, else ``certify(design)``.

    Parameters
    ----------
    design : Design
    certificate : Certificate, optional
        Used as it is when given.

    Returns
    -------
    (Certificate, str)
        The certificate and a note on where it came from.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> get_certificate(pendulum_design(), "given")
    ('given', 'certificate given')
    """
    if certificate is not None:
        return certificate, "certificate given"
    from ncskit.verification import certify  # on use: the verification layer loads cvxpy

    return certify(design), "certificate from ncskit.verification.certify"


@dataclass(frozen=True)
class ValidationStep:
    """A run of the design's own scenario, the certificate used and the validation result.

    Parameters
    ----------
    trajectory : Trajectory
        The run (with controller states).
    certificate : Certificate
        The certificate validated.
    validation : Validation
        Its radii and Lyapunov decay checked on the run.
    note : str
        Where the certificate came from.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> cert = SimpleNamespace(design_hash=d.hash, passed=True, alpha=1.0, beta=1.0,
    ...                        radii={"observer": 1.0, "prediction": 1.0, "tracking": 1.0},
    ...                        lyapunov=lambda xi, ctrl: [0.0] * len(xi))
    >>> step = validation_step(d, cert, t_final=0.2)
    >>> step.lines()[0].startswith("[certificate passed] observer")
    True
    """

    trajectory: Trajectory
    certificate: object
    validation: Validation
    note: str

    def lines(self) -> list:
        """One line per certified radius (each containing "conservatism"), then the Lyapunov line.

        Returns
        -------
        list of str
        """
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
        As in ``simulate``.

    Returns
    -------
    ValidationStep

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> step = validation_step(pendulum_design(), t_final=1.0)  # doctest: +SKIP
    >>> step.validation.violated  # doctest: +SKIP
    False
    """
    scenario = scenario_from_design(design, t_final) if scenario is None else scenario
    traj = simulate_scenario(design, scenario, return_states=True, backend=backend)
    cert, note = get_certificate(design, certificate)
    return ValidationStep(trajectory=traj, certificate=cert, validation=validate(traj, cert), note=note)
