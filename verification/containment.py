"""Set containment (T17): the ultimate set and the initial set lie inside Omega."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ncskit.design.startup import estimate_at_start

from .checks import make_check

__all__ = ["ErrorBoxes", "error_boxes", "tube_room", "containment_checks"]


@dataclass(frozen=True)
class ErrorBoxes:
    """Componentwise bounds of the errors (T17); inf where a theorem's conditions fail.

    Parameters
    ----------
    observer : ndarray
        Ultimate |e_i|, e = x(t-T) - xi_hat(t) (Theorem 1 a).
    observer_all_time : ndarray
        |e_i| for all t >= t0 (T9b).
    prediction : ndarray
        Ultimate |e_p,i|, e_p = x(t+T) - x_p(t) (Lemma 2).
    tracking : ndarray
        Ultimate |eps_i|, eps = x(t+T) - x_d(t) (T16).

    Examples
    --------
    >>> import numpy as np
    >>> boxes = ErrorBoxes(observer=np.full(2, 0.01), observer_all_time=np.full(2, 0.1),
    ...                    prediction=np.full(2, 0.05), tracking=np.full(2, 0.2))
    >>> boxes.tracking.tolist()
    [0.2, 0.2]
    """

    observer: np.ndarray
    observer_all_time: np.ndarray
    prediction: np.ndarray
    tracking: np.ndarray


def error_boxes(design, observer, prediction, tracking) -> ErrorBoxes:
    """Componentwise bounds |e_i|, |e_p,i|, |eps_i| from the ellipsoids and the L1 gains (T17).

    Parameters
    ----------
    design : ncskit.design.Design
    observer : ObserverBound or None
    prediction : PredictionBound or None
    tracking : TrackingBound or None

    Returns
    -------
    ErrorBoxes

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> boxes = error_boxes(pendulum_design(), None, None, None)  # no bounds: every box is infinite
    >>> boxes.observer.tolist()
    [inf, inf]
    """
    inf = np.full(design.n, math.inf)
    return ErrorBoxes(
        observer=observer.box if observer is not None else inf,
        observer_all_time=np.asarray(observer.box_all) if observer is not None else inf,
        prediction=prediction.box if prediction is not None else inf,
        tracking=np.asarray(tracking.track_box) if tracking is not None else inf)


def tube_room(design) -> np.ndarray:
    """Per-coordinate distance from the reference tube {x_d(t)} to the boundary of Omega.

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    (n,) ndarray

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> tube_room(pendulum_design()).round(4).tolist()  # Omega = +-0.6 x +-1.5 around y_d = (pi/30) sin t
    [0.4953, 1.3953]
    """
    n = design.n
    ref = design.reference
    b = ref.derivative_bounds(n)[:n]
    off = np.zeros(n)
    off[0] = ref.offset
    amp = b - np.abs(off)
    lo, hi = np.array(design.plant.omega.lo), np.array(design.plant.omega.hi)
    return np.minimum(hi - (off + amp), (off - amp) - lo)


def containment_checks(design, boxes: ErrorBoxes) -> list:
    """(T17a): tube + |eps| + max(|e|, |e_p|) inside Omega per coordinate; (T17b): the initial set and the
    all-time observer bound inside Omega. Values are the worst ratio need/room (pass when < 1).

    Parameters
    ----------
    design : ncskit.design.Design
    boxes : ErrorBoxes

    Returns
    -------
    list of Check
        ``containment_ultimate`` and ``containment_initial``.

    Examples
    --------
    >>> import numpy as np
    >>> from ncskit.design import pendulum_design
    >>> small = np.full(2, 0.01)
    >>> checks = containment_checks(pendulum_design(), ErrorBoxes(small, small, small, small))
    >>> [(c.name, c.passed) for c in checks]
    [('containment_ultimate', True), ('containment_initial', True)]
    """
    room = tube_room(design)
    need = boxes.tracking + np.maximum(boxes.observer, boxes.prediction)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = need / room if np.all(room > 0) else np.full_like(need, np.inf)
    worst = float(np.max(ratio)) if np.all(np.isfinite(ratio)) else float("inf")
    out = [make_check(
        "containment_ultimate", worst, 1.0, "<",
        f"per coordinate |eps_i| + max(|e_i|, |e_p,i|) = {np.round(need, 4).tolist()} vs room "
        f"{np.round(room, 4).tolist()} between the reference tube and the boundary of Omega", "(T17a)",
        data={"need": need.tolist(), "room": room.tolist()})]
    x0 = design.x0
    lo, hi = np.array(design.plant.omega.lo), np.array(design.plant.omega.hi)
    room0 = np.minimum(hi - x0, x0 - lo)
    r0 = design.scenario.initial_radius
    need0 = r0 + boxes.observer_all_time
    xh_in = design.plant.omega.contains(estimate_at_start(design, x0))  # xi_hat(t0); its x1 lies in x0 +- r0
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio0 = need0 / room0
    worst0 = float(np.max(ratio0)) if np.all(np.isfinite(ratio0)) and np.all(room0 > 0) else float("inf")
    out.append(make_check(
        "containment_initial", worst0, 1.0, "<",
        f"initial radius {r0:g} + all-time observer bound per coordinate "
        f"{np.round(boxes.observer_all_time, 4).tolist()} vs room {np.round(room0, 4).tolist()} around x0 "
        f"(xi_hat(0) in Omega: {xh_in})", "(T17b)", extra_ok=xh_in,
        data={"need": need0.tolist(), "room": room0.tolist()}))
    return out
