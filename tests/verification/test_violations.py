"""For every condition: a design (or, where no valid design can violate it, an input) that violates that
condition is rejected, and the failure names it."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ncskit.verification import certify

STARTS = 1


def failed_names(design, **kw):
    cert = certify(design, starts=STARTS, **kw)
    assert not cert.passed
    return cert, [c.name for c in cert.failed()]


# (label, changes, the check that must fail, whether it must be the only failure)
CASES = [
    ("observer poles -5,-10", dict(observer={"filter_roots": [-5.0], "alpha0": 10.0}), "gain_condition", False),
    ("rollout_innovation", dict(predictor={"kind": "rollout_innovation"}), "covered_by_proof", True),
    ("true_model oracle", dict(predictor={"kind": "true_model"}), "covered_by_proof", True),
    ("classic smith", dict(predictor={"kind": "smith"}), "covered_by_proof", True),
    ("sigma 1e-6", dict(adaptation={"sigma": 1e-6}), "learning_rate_swap", True),
    ("gamma 5e3", dict(adaptation={"gamma": 5000.0}), "discrete_gradient_step", True),
    ("h sigma gamma > 1", dict(adaptation={"sigma": 0.6}), "discrete_leakage", True),
    ("u_max 10", dict(plant={"u_max": 10.0}), "saturation_inactive", True),
    ("g_lo above g_hat", dict(controller={"g_lo": 1.2}), "clip_inactive", True),
    ("tube near the edge", dict(reference={"offset": 0.42}, plant={"u_max": 25.0}, adaptation={"gamma": 1000.0}),
     "containment_ultimate", True),
    ("x0 near the edge", dict(scenario={"x0": [0.58, 0.0], "xhat0": [0.58, 0.0]}), "containment_initial", True),
    ("g0 above min g", dict(plant={"params": {"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5, "g_d": 2.0, "g0": 1.3}}),
     "assumption_g_bounds", True),
    ("h = 12 ms", dict(timing={"h": 0.012, "T": 0.048}, predictor={"block": 1}, adaptation={"gamma": 100.0}),
     "discrete_observer_stable", True),
]


@pytest.mark.parametrize("label,changes,name,only", CASES, ids=[c[0] for c in CASES])
def test_violation_is_named(pendulum, label, changes, name, only):
    cert, names = failed_names(pendulum.with_(**changes))
    assert name in names
    if only:
        assert names == [name], names
    c = cert.check(name)
    assert not c.passed and c.explanation and c.equation


def test_gain_failure_propagates_to_the_dependent_theorems(pendulum):
    cert, names = failed_names(pendulum.with_(observer={"filter_roots": [-5.0], "alpha0": 10.0}))
    c = cert.check("gain_condition")
    assert c.value > c.threshold                      # L_h above the tolerated Lipschitz constant
    for dep in ("robust_observer_lmi", "prediction_lognorm", "counterexample_observer"):
        assert dep in names
    assert cert.radii["observer"] == float("inf") and cert.radii["tracking"] == float("inf")
    # the conditions that do not depend on the observer gain still pass
    for ok in ("covered_by_proof", "kyp_lemma1", "lyapunov_eq4", "discrete_leakage"):
        assert cert.check(ok).passed


def test_covered_by_proof_gives_the_reason(pendulum):
    cert = certify(pendulum.with_(predictor={"kind": "rollout_innovation"}), starts=STARTS)
    c = cert.check("covered_by_proof")
    assert "rollout_innovation" in c.explanation and "empirical" in c.explanation


def test_sigma_zero_fails_adaptive_leakage(pendulum):
    cert, names = failed_names(pendulum.with_(adaptation={"sigma": 0.0}))
    assert "adaptive_leakage" in names


def _bogus(asm, **changes):
    return dataclasses.replace(asm, **changes)


def test_counterexample_found_with_understated_model_error(pendulum):
    """If the assumptions understate the model error, the IPOPT search finds points violating the claimed
    inequalities; the certificate fails and reports the point."""
    from ncskit.verification import compute_assumptions

    asm = _bogus(compute_assumptions(pendulum), eps_bar=0.0, eps_f=0.0, eps_g=0.0, delta_W=0.0, b_d=0.0)
    cert = certify(pendulum, assumptions=asm, starts=6)
    names = [c.name for c in cert.failed()]
    assert "counterexample_observer" in names
    c = cert.check("counterexample_observer")
    assert c.value > 0 and "counterexample at" in c.explanation
    assert len(c.data["point"]["xi"]) == 2 and len(c.data["point"]["xi_hat"]) == 2


def test_projection_must_contain_W_star(pendulum):
    from ncskit.verification import compute_assumptions

    asm = _bogus(compute_assumptions(pendulum), rho_star=0.01)
    cert = certify(pendulum, assumptions=asm, starts=STARTS)
    assert "projection_contains_W_star" in [c.name for c in cert.failed()]


def test_lyapunov_eq4_rejects_non_hurwitz():
    from ncskit.verification.lyapunov import lyapunov_check

    good, P = lyapunov_check(np.array([[0.0, 1.0], [-4.0, -4.0]]))
    assert good.passed and good.name == "lyapunov_eq4"
    bad, _ = lyapunov_check(np.array([[0.0, 1.0], [4.0, -1.0]]))
    assert not bad.passed and bad.name == "lyapunov_eq4"


def test_kyp_rejects_non_spr_vector(pendulum):
    from ncskit.verification.kyp import kyp_check

    g = pendulum.gains
    ok, P, Q = kyp_check(g.A_o, g.b0, g.c)
    assert ok.passed
    # c^T (sI - A_o)^-1 b has relative degree 2: not SPR, no P with P b = c
    bad, _, _ = kyp_check(g.A_o, g.b, g.c)
    assert not bad.passed and bad.name == "kyp_lemma1"


def test_discrete_filter_unstable():
    from types import SimpleNamespace

    from ncskit.design import design_observer
    from ncskit.verification import FilterGains
    from ncskit.verification.discrete import discrete_checks

    gains = design_observer(np.array([1.0, 0.2, 0.01]), [-2500.0], 10.0)
    design = SimpleNamespace(gains=gains, n=2, timing=SimpleNamespace(h=1e-3, rk4_substeps=1),
                             adaptation=SimpleNamespace(sigma=1e-2, gamma=1.0))
    asm = SimpleNamespace(psi_sup=1.0)
    checks = {c.name: c for c in discrete_checks(design, asm, FilterGains(N1=1 / 2500, Z1=0.0, C1=0.0))}
    assert not checks["discrete_filter_stable"].passed
    assert checks["discrete_filter_stable"].value == pytest.approx(1.5)


def test_adaptive_lmi_infeasible_for_unstable_A_o():
    from ncskit.verification.adaptive import adaptive_lmi

    nu, P = adaptive_lmi(np.array([[1.0, 1.0], [0.0, -1.0]]), np.array([1.0, 1.0]), np.array([1.0, 0.0]), 1.0)
    assert P is None and nu == float("inf")


def test_unknown_new_setting_is_not_covered(pendulum):
    """A settings field added later (a new variant) is covered only at its default value."""
    from ncskit.design import PredictorSettings
    from ncskit.verification.proof_coverage import covered_by_proof

    @dataclasses.dataclass(frozen=True)
    class WithVariant(PredictorSettings):
        innovation_gain: float = 0.0

    base = dataclasses.replace(pendulum, predictor=WithVariant(kind="rollout", block=20))
    assert covered_by_proof(base).passed
    new = dataclasses.replace(pendulum, predictor=WithVariant(kind="rollout", block=20, innovation_gain=0.5))
    c = covered_by_proof(new)
    assert not c.passed and "innovation_gain" in c.explanation


ESO = {"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]}
UNANALYSED = [
    ("observer.disturbance", dict(observer=ESO)),
    ("observer.d_max", dict(observer={**ESO, "d_max": 1.0})),
    ("adaptation.law", dict(observer=ESO, adaptation={"law": "disturbance"})),
    ("adaptation.rate_limit", dict(observer=ESO, adaptation={"law": "disturbance", "rate_limit": 5.0})),
    ("basis.normalized", dict(basis={"normalized": True})),
    ("timing.settle", dict(timing={"startup": "hold", "settle": 0.05})),
    ("controller.shaping_poles", dict(timing={"startup": "hold"}, controller={"shaping_poles": [-3.0, -3.5]})),
]
# unequal constant delays are covered (horizon T_sc + T_ca): tests/verification/test_unequal_delays.py


@pytest.mark.parametrize("setting,change", UNANALYSED, ids=[u[0] for u in UNANALYSED])
def test_controller_v2_settings_are_not_covered(pendulum, setting, change):
    """Each feature of the v2 controller fails covered_by_proof on its own, with a reason that names it."""
    from ncskit.verification.proof_coverage import covered_by_proof

    assert covered_by_proof(pendulum).passed
    c = covered_by_proof(pendulum.with_(**change))
    assert not c.passed
    assert any(reason.startswith(setting + " = ") for reason in c.data["reasons"]), c.data["reasons"]


def test_shipped_eso_example_is_not_covered():
    from ncskit.design import load_design
    from ncskit.verification.proof_coverage import covered_by_proof

    design = load_design(Path(__file__).parents[2] / "examples" / "pendulum_eso.toml")
    c = covered_by_proof(design)
    named = {reason.split(" = ")[0] for reason in c.data["reasons"]}
    assert not c.passed and {"observer.disturbance", "adaptation.law", "timing.settle",
                             "controller.shaping_poles"} <= named
    assert "timing.startup" not in named  # the hold alone is covered (docs/theory.md §0, (H2))
    # without the paper's observer the theorems cannot be stated: the certificate is that check alone, failed
    cert = certify(design)
    assert not cert.passed and [k.name for k in cert.checks] == ["covered_by_proof"]
    assert all(r == float("inf") for r in cert.radii.values())
