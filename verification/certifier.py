"""``certify(design)``: every condition of docs/theory.md as a named check, the radii, alpha and beta.

The certifier runs the steps of the proof in the order of docs/theory.md; each step is a function that returns
its checks and a typed bound, which the later steps read.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ncskit.design.budget import check_code
from ncskit.design.closed_loop import controller_layout

from .adaptive import AdaptiveBound, theorem1b_adaptive
from .assumptions import Assumptions, assumption_checks, compute_assumptions
from .bounded_real import ObserverBound, theorem1a_observer
from .certificate import Certificate, jsonable_fields
from .checks import Check
from .containment import containment_checks, error_boxes
from .counterexample import controller_counterexample, observer_counterexample
from .proof_coverage import covered_by_proof
from .discrete import discrete_checks
from .filters import filter_gains
from .kyp import kyp_check
from .lyapunov import lyapunov_check
from .prediction import PredictionBound, lemma2_prediction
from .saturation import saturation_checks
from .tracking import TrackingBound, theorem2_tracking, tracking_gain
from .transient_search import transient_counterexample

__all__ = ["certify", "certified_radii"]


def certified_radii(observer: ObserverBound | None, prediction: PredictionBound | None,
                    tracking: TrackingBound | None, adaptive: AdaptiveBound) -> dict:
    """The radii of the certificate from the bounds of each theorem step (inf where a step failed).

    Parameters
    ----------
    observer : ObserverBound or None
        Theorem 1 (a).
    prediction : PredictionBound or None
        Lemma 2.
    tracking : TrackingBound or None
        Theorem 2.
    adaptive : AdaptiveBound
        Theorem 1 (b).

    Returns
    -------
    dict
        "observer", "observer_all_time", "output", "prediction", "sliding", "tracking", "adaptive_output",
        "adaptive_weights".

    Examples
    --------
    >>> from ncskit.verification.adaptive import AdaptiveBound
    >>> radii = certified_radii(None, None, None, AdaptiveBound(2.5e-4, 8e-3, 20.0, 2.6e-3))
    >>> radii["observer"], radii["adaptive_output"]  # without Theorem 1 (a) every radius it gives is inf
    (inf, 0.00025)
    """
    inf = math.inf
    return {
        "observer": observer.r_e if observer else inf,
        "observer_all_time": observer.r_e_all if observer else inf,
        "output": min(observer.y_e, adaptive.adaptive_output) if observer else inf,
        "prediction": prediction.r_p if prediction else inf,
        "sliding": tracking.r_s if tracking else inf,
        "tracking": tracking.r_track if tracking else inf,
        "adaptive_output": adaptive.adaptive_output,
        "adaptive_weights": adaptive.adaptive_weights,
    }


def certify(design, assumptions: Assumptions | None = None, starts: int = 10) -> Certificate:
    """Check every condition of Theorems 1-2 (docs/theory.md) for ``design``.

    BLAS runs single-threaded inside (on a shared 2-core machine the threaded BLAS is two orders of magnitude
    slower for these small problems).

    Parameters
    ----------
    design : ncskit.design.Design
    assumptions : Assumptions, optional
        What the proof takes as given. Default: ``compute_assumptions(design)`` from the true f, g.
    starts : int
        IPOPT starts per counterexample search.

    Returns
    -------
    Certificate
        ``passed`` is True only when every check passes. Radii are inf where a theorem's conditions fail.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> cert = certify(pendulum_design(), starts=2)
    >>> cert.passed, cert.failed()
    (True, [])
    """
    from threadpoolctl import threadpool_limits

    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise ValueError(f"starts = {starts!r}: need an integer >= 1 IPOPT start per counterexample search")
    check_code(design)
    with threadpool_limits(limits=1, user_api="blas"):
        try:
            return _certify(design, assumptions, starts)
        except (OverflowError, FloatingPointError, np.linalg.LinAlgError) as exc:
            raise ValueError(f"certify: numerical overflow ({exc}) in a bound of the design; its largest "
                             f"settings: {_largest_settings(design)}") from None


def _largest_settings(design, count: int = 3) -> str:
    """The ``count`` settings of largest magnitude, as ``name = value`` (what an overflow comes from)."""
    found = []
    for section, table in design.to_dict().items():
        for key, value in table.items() if isinstance(table, dict) else ():
            values = value if isinstance(value, list) else [value]
            numbers = [abs(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
            if numbers and key != "prior":
                found.append((max(numbers), f"{section}.{key} = {value if len(values) == 1 else max(numbers)}"))
    return ", ".join(text for _, text in sorted(found, reverse=True)[:count])


def _certify(design, assumptions: Assumptions | None, starts: int) -> Certificate:
    t0 = time.perf_counter()
    coverage = covered_by_proof(design)                                         # (T0)
    if not design.observer.has_filter:
        # no paper observer (the extended-state observer alone): the theorems' objects do not exist
        return _uncovered_certificate(design, coverage, t0)
    asm = compute_assumptions(design) if assumptions is None else assumptions
    g = design.gains
    checks = [coverage]
    checks += assumption_checks(design, asm)                                    # (T2b), (T3)
    checks.append(lyapunov_check(g.A_s)[0])                                     # (T1)
    checks.append(kyp_check(g.A_o, g.b0, g.c)[0])                               # (T5), Lemma 1
    observer_checks, observer = theorem1a_observer(design, asm)                 # (T7)-(T9)
    checks += observer_checks
    filt = filter_gains(design)                                                 # (T11a), (T12)
    adaptive_checks, adaptive = theorem1b_adaptive(design, asm, observer, filt)  # (T10)-(T12)
    checks += adaptive_checks
    prediction_check, prediction = lemma2_prediction(design, asm, observer)     # (T13), (T14)
    checks.append(prediction_check)
    tracking = theorem2_tracking(design, asm, prediction)                      # (T15), (T16)
    checks += saturation_checks(design, asm, tracking, prediction)              # (T18)
    radii = certified_radii(observer, prediction, tracking, adaptive)
    checks += containment_checks(design, error_boxes(design, observer, prediction, tracking))  # (T17)
    checks += discrete_checks(design, asm, filt)                                # (T19)
    checks.append(observer_counterexample(design, observer, starts=starts))     # (T20)
    checks.append(controller_counterexample(design, tracking, prediction, starts=starts))
    if design.timing.startup == "hold":
        # the hold start-up is modelled ((H2) by construction), so every sample of the code's run from the initial
        # set is one the theorems speak about: a run that leaves Omega or saturates refutes a premise (T20c).
        # With "fill" the code's first T runs on the fill data, outside the theorems (docs/theory.md section 7).
        checks.append(transient_counterexample(design))
    # every radius finite is part of the verdict through the checks above
    sl = controller_layout(design).slice("xi_hat")
    ctl = design.controller
    constants = {
        "assumptions": {k: v for k, v in asm.to_dict().items() if k != "W_star"},
        "delta_bar": asm.delta_bar,
        "filter": jsonable_fields(filt),
        "robust": jsonable_fields(observer) if observer else {},
        "prediction": jsonable_fields(prediction) if prediction else {},
        "controller": jsonable_fields(tracking) if tracking else {},
        "tracking_gain": tracking_gain(ctl.lam, ctl.k).tolist(),
        "adaptive": jsonable_fields(adaptive),
    }
    return Certificate(
        design_hash=design.hash, passed=all(c.passed for c in checks), checks=checks, radii=radii,
        alpha=observer.alpha if observer else 0.0, beta=observer.beta if observer else math.inf,
        P=observer.P if observer else np.full((design.n, design.n), np.nan), xi_hat_slice=(sl.start, sl.stop),
        constants=constants, wall_time=time.perf_counter() - t0)


def _uncovered_certificate(design, coverage: Check, t0: float) -> Certificate:
    """The certificate of a design the theorems cannot even be stated for: ``covered_by_proof`` only, failed, and
    every radius infinite."""
    sl = controller_layout(design).slice("xi_hat")
    return Certificate(
        design_hash=design.hash, passed=False, checks=[coverage], radii=certified_radii(None, None, None, AdaptiveBound(math.inf, math.inf, 0.0, math.inf)),
        alpha=0.0, beta=math.inf, P=np.full((design.n, design.n), np.nan), xi_hat_slice=(sl.start, sl.stop),
        constants={}, wall_time=time.perf_counter() - t0)
