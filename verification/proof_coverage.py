"""Which design variants the theorems cover (T0): the ``covered_by_proof`` check."""
from __future__ import annotations

import math
from dataclasses import MISSING, fields

from ncskit.design.predictors import predictor_kind, predictor_kinds

from .checks import Check

__all__ = ["covered_by_proof", "COVERED", "KNOWN_FIELDS", "UNANALYSED_SETTINGS"]

COVERED = {
    "adaptation.learn": ("f_only", "f_and_g"),
    "adaptation.projection": ("box", "ball"),
}
"""Values of these settings the proofs cover; everything else is empirical only. Which predictor kinds they cover
is said by each kind's registry entry (``ncskit.design.predictors``)."""

KNOWN_FIELDS = {
    "plant_settings": {"name", "u_max", "b_d", "omega_lo", "omega_hi", "params", "source", "f", "g", "g_d", "g_sign", "g0",
                       "positive", "nonnegative"},  # the last two only refuse values, they change no dynamics
    # startup: with "hold" the analysis starts at the first measurement with e_1 = 0 (design.startup.estimate_at_start)
    "timing": {"h", "T", "rk4_substeps", "startup"},
    "companion": {"poles"},
    "basis_settings": {"lo", "hi", "points", "widths"},
    "observer": {"filter_roots", "alpha0"},
    "adaptation": {"learn", "g_c", "gamma", "sigma", "projection", "rho", "prior"},
    "predictor": {"kind", "block"},
    "controller": {"lam", "k", "g_lo"},
    "reference": {"amplitude", "omega", "offset"},
    "scenario": {"t_final", "x0", "xhat0", "disturbance", "d_amplitude", "d_omega", "initial_radius", "seed"},
}
"""The settings fields whose meaning the proofs account for, by design attribute. A field added later (e.g. a new
controller variant) is covered only while it keeps its default value: a new setting's default must keep the analysed
behaviour (docs/design.md §7)."""


UNANALYSED_SETTINGS = {
    ("timing", "settle"): (0.0, "the settling interval (observer on, control off) is not analysed"),
    ("controller", "shaping_poles"): ((), "the shaped reference x_d + o is not the reference of Theorem 2"),
    ("observer", "disturbance"): ("none", "the extended-state observer (d_hat in the observer, the rollout and "
                                          "the control law) is not the observer of Lemma 1 and Theorem 1"),
    ("observer", "d_max"): (math.inf, "the clip of d_hat is part of the extended-state observer, not analysed"),
    ("adaptation", "law"): ("observer_error", "the d-driven learning law is not the update law of Theorem 2"),
    ("adaptation", "rate_limit"): (math.inf, "the rate limit of the learning step is not in Theorem 2"),
    ("basis_settings", "normalized"): (False, "the normalized basis is not the Gaussian basis of the approximation "
                                              "assumptions"),
}
"""(design attribute, field) -> (the only value the theorems cover, why another one is not). These controller
features are implemented and tested (docs/theory.md, the controller of the code) but no theorem of the certificate
covers them, so a design that uses any of them fails ``covered_by_proof`` naming it. Unequal constant delays
(T_sc != T_ca) are covered: the theorems hold with the prediction horizon M h = T_sc + T_ca."""


_DELAYS = {("timing", "T_sc"), ("timing", "T_ca")}
"""The two delay fields (one spelling per design: set only when the delays differ); both are covered."""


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
    >>> covered_by_proof(d.with_(network={"sc_loss": 0.1})).passed, covered_by_proof(d.with_(network={})).passed
    (False, True)
    """
    reasons = []
    kind = predictor_kind(design.predictor.kind)
    if not kind.covered:
        reasons.append(f"predictor.kind = {kind.name!r}: {kind.reason}")
    values = {"adaptation.learn": design.adaptation.learn, "adaptation.projection": design.adaptation.projection}
    for key, allowed in COVERED.items():
        if values[key] not in allowed:
            reasons.append(f"{key} = {values[key]!r}: not analysed")
    for (attr, name), (covered, why) in UNANALYSED_SETTINGS.items():
        part = getattr(design, attr)
        if getattr(part, name) != covered:
            reasons.append(f"{part.section}.{name} = {getattr(part, name)!r}: {why} (covered only at {covered!r})")
    # unequal constant delays are covered: the theorems hold with the horizon M h = T_sc + T_ca (docs/theory.md §4)
    net = design.network
    if net is not None:
        tm = design.timing
        if net.bound_samples(tm) != (tm.m_sc, tm.m_ca):
            reasons.append(f"network.T_sc_max/T_ca_max = {net.T_sc_max!r}/{net.T_ca_max!r}: time-varying delays (and "
                           "the time-stamped controller that follows them) are not in the theorems, which assume "
                           "constant delays (empirical only, bench/network.py)")
        if net.lossy:
            reasons.append(f"network.sc_loss/ca_loss = {net.sc_loss!r}/{net.ca_loss!r}: packet loss is not in the "
                           "theorems (empirical only, bench/network.py)")
    for attr, known in KNOWN_FIELDS.items():
        part = getattr(design, attr)
        for f in fields(part):
            if f.name in known or (attr, f.name) in UNANALYSED_SETTINGS or (attr, f.name) in _DELAYS:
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
