"""Which design variants the theorems cover (T0): the ``covered_by_proof`` check."""
from __future__ import annotations

from dataclasses import MISSING, fields

from ncskit.design.predictors import predictor_kind, predictor_kinds

from .checks import Check

__all__ = ["covered_by_proof", "COVERED", "KNOWN_FIELDS"]

COVERED = {
    "adaptation.learn": ("f_only", "f_and_g"),
    "adaptation.projection": ("box", "ball"),
}
"""Values of these settings the proofs cover; everything else is empirical only. Which predictor kinds they cover
is said by each kind's registry entry (``ncskit.design.predictors``)."""

KNOWN_FIELDS = {
    "plant_settings": {"name", "u_max", "b_d", "omega_lo", "omega_hi", "params"},
    "timing": {"h", "T", "rk4_substeps"},
    "companion": {"poles"},
    "basis_settings": {"lo", "hi", "points", "widths"},
    "observer": {"filter_roots", "alpha0"},
    "adaptation": {"learn", "g_c", "gamma", "sigma", "projection", "rho", "prior"},
    "predictor": {"kind", "blocks"},
    "controller": {"lam", "k", "g_lo"},
    "reference": {"amplitude", "omega", "offset"},
    "scenario": {"t_final", "x0", "xhat0", "disturbance", "d_amplitude", "d_omega", "initial_radius", "seed"},
}
"""The settings fields whose meaning the proofs account for, by design attribute. A field added later (e.g. a new
controller variant) is covered only while it keeps its default value: a new setting's default must keep the analysed
behaviour (docs/design.md §7)."""


def covered_by_proof(design) -> Check:
    """Check ``covered_by_proof`` (T0): fail, naming each reason, when the design uses a variant outside Theorems 1-2.

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    Check
        Its value is the number of reasons (0 when the design is covered).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> covered_by_proof(d).passed
    True
    >>> check = covered_by_proof(d.with_(predictor={"kind": "smith"}))
    >>> check.passed, check.value
    (False, 1.0)
    """
    reasons = []
    kind = predictor_kind(design.predictor.kind)
    if not kind.covered:
        reasons.append(f"predictor.kind = {kind.name!r}: {kind.reason}")
    values = {"adaptation.learn": design.adaptation.learn, "adaptation.projection": design.adaptation.projection}
    for key, allowed in COVERED.items():
        if values[key] not in allowed:
            reasons.append(f"{key} = {values[key]!r}: not analysed")
    for attr, known in KNOWN_FIELDS.items():
        part = getattr(design, attr)
        for f in fields(part):
            if f.name in known:
                continue
            if f.default is not MISSING:
                default = f.default
            elif f.default_factory is not MISSING:
                default = f.default_factory()
            else:
                default = None
            if getattr(part, f.name) != default:
                reasons.append(f"{part.section}.{f.name} = {getattr(part, f.name)!r}: a variant the theorems do "
                               f"not cover (only its default {default!r} keeps the analysed behaviour)")
    ok = not reasons
    kinds = "/".join(repr(k.name) for k in predictor_kinds() if k.covered)
    return Check("covered_by_proof", ok, 0.0 if ok else float(len(reasons)), 0.0,
                 f"predictor {kinds}, learn f_only/f_and_g, box/ball projection: covered by Theorems 1-2"
                 if ok else "; ".join(reasons), "(T0)", "<=", {"reasons": reasons})
