"""ncskit.verification: cvxpy certificates of the proof conditions (docs/theory.md).

``certify(design) -> Certificate``; ``certified_delay_margin(design)``; ``radius_curve(design, rhos)``.
"""
from .assumptions import Assumptions, compute_assumptions
from .certificate import CERTIFICATE_FORMAT, Certificate
from .certifier import certify
from .checks import Check
from .delay_margin import certified_delay_margin
from .rho_curve import radius_curve

__all__ = ["certify", "Certificate", "Check", "Assumptions", "compute_assumptions", "certified_delay_margin",
           "radius_curve", "CERTIFICATE_FORMAT"]
