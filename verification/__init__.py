"""ncskit.verification: cvxpy certificates of the proof conditions (docs/theory.md).

``certify(design) -> Certificate`` runs every step of the proof; ``certified_delay_margin(design)`` bisects on the
delay; ``radius_curve(design, rhos)`` certifies over projection radii. The steps, each a function returning its
checks and a typed bound: ``compute_assumptions`` (T2-T6), ``theorem1a_observer`` (T7-T9),
``theorem1b_adaptive`` (T10-T12), ``lemma2_prediction`` (T13, T14), ``theorem2_tracking`` (T15, T16),
``saturation_checks`` (T18), ``containment_checks`` (T17), ``discrete_checks`` (T19) and the counterexample
searches (T20).
"""
from .adaptive import AdaptiveBound, theorem1b_adaptive
from .assumptions import Assumptions, compute_assumptions
from .bounded_real import ObserverBound, theorem1a_observer
from .certificate import CERTIFICATE_FORMAT, ERROR_RADII, Certificate
from .certifier import certified_radii, certify
from .checks import Check
from .containment import ErrorBoxes
from .delay_margin import certified_delay_margin
from .filters import FilterGains
from .prediction import PredictionBound, lemma2_prediction
from .radius_curve import radius_curve, radius_curve_table
from .saturation import SaturationBound
from .tracking import TrackingBound, theorem2_tracking

__all__ = [
    "certify", "Certificate", "CERTIFICATE_FORMAT", "ERROR_RADII", "Check",
    "certified_delay_margin", "radius_curve", "radius_curve_table",
    "Assumptions", "compute_assumptions",
    "ObserverBound", "theorem1a_observer",
    "AdaptiveBound", "theorem1b_adaptive", "FilterGains",
    "PredictionBound", "lemma2_prediction",
    "TrackingBound", "theorem2_tracking",
    "SaturationBound", "ErrorBoxes", "certified_radii",
]
