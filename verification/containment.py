"""Set containment (T17): the ultimate set and the initial set lie inside Omega."""
from __future__ import annotations


import numpy as np

from .checks import make_check

__all__ = ["tube_room", "containment_checks"]


def tube_room(design) -> np.ndarray:
    """Per-coordinate distance from the reference tube {x_d(t)} to the boundary of Omega."""
    n = design.n
    ref = design.reference
    b = ref.derivative_bounds(n)[:n]
    off = np.zeros(n)
    off[0] = ref.offset
    amp = b - np.abs(off)
    lo, hi = np.array(design.plant.omega.lo), np.array(design.plant.omega.hi)
    return np.minimum(hi - (off + amp), (off - amp) - lo)


def containment_checks(design, radii, box):
    """(T17a): tube + |eps| + max(|e|, |e_p|) inside Omega per coordinate; (T17b): the initial set and the
    all-time observer bound inside Omega. Values are the worst ratio need/room (pass when < 1)."""
    room = tube_room(design)
    need = box["tracking"] + np.maximum(box["observer"], box["prediction"])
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
    need0 = design.scenario.initial_radius + box["observer_all_time"]
    xh_in = design.plant.omega.contains(design.xhat0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio0 = need0 / room0
    worst0 = float(np.max(ratio0)) if np.all(np.isfinite(ratio0)) and np.all(room0 > 0) else float("inf")
    out.append(make_check(
        "containment_initial", worst0, 1.0, "<",
        f"initial radius {design.scenario.initial_radius:g} + all-time observer bound per coordinate "
        f"{np.round(box['observer_all_time'], 4).tolist()} vs room {np.round(room0, 4).tolist()} around x0 "
        f"(xi_hat(0) in Omega: {xh_in})", "(T17b)", extra_ok=xh_in,
        data={"need": need0.tolist(), "room": room0.tolist()}))
    return out
