"""Which design variants the theorems cover (T0): the ``covered_by_proof`` check."""
from __future__ import annotations

from dataclasses import MISSING, fields

from .checks import Check

__all__ = ["covered_by_proof", "COVERED", "KNOWN_FIELDS"]

COVERED = {
    "predictor.kind": ("rollout",),
    "adaptation.learn": ("f_only", "f_and_g"),
    "adaptation.projection": ("box", "ball"),
}
"""Values the proofs cover; everything else is empirical only."""

NOT_COVERED_REASON = {
    "rollout_innovation": "the held innovation L y~ over the horizon is not in Lemma 2 (empirical only)",
    "smith": "the classic additive Smith predictor is not analysed (empirical only)",
    "none": "no delay compensation: Theorem 2 needs the rollout prediction",
    "true_model": "the oracle baseline uses the unknown f, g: it is a comparison, not a controller the theorems cover",
}

# The settings fields whose meaning the proofs account for. A field added later (e.g. a new controller variant)
# is covered only while it keeps its default value, which by the team contract keeps the current behaviour.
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


def covered_by_proof(design) -> Check:
    """Fail, with the reason, when the design uses a variant outside Theorems 1-2."""
    reasons = []
    values = {"predictor.kind": design.predictor.kind, "adaptation.learn": design.adaptation.learn,
              "adaptation.projection": design.adaptation.projection}
    for key, allowed in COVERED.items():
        if values[key] not in allowed:
            reasons.append(f"{key} = {values[key]!r}: " + NOT_COVERED_REASON.get(values[key], "not analysed"))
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
    return Check("covered_by_proof", ok, 0.0 if ok else float(len(reasons)), 0.0,
                 "predictor 'rollout', learn f_only/f_and_g, box/ball projection: covered by Theorems 1-2"
                 if ok else "; ".join(reasons), "(T0)", "<=", {"reasons": reasons})
