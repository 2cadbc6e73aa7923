"""The predictor registry: a kind registered here, in the test only, runs end to end without editing any module."""
import casadi as ca
import numpy as np
import pytest

from ncskit.design import (
    PredictorKind,
    aux_layout,
    controller_layout,
    controller_step,
    initial_controller_state,
    predictor_kind,
    predictor_kinds,
    register_predictor,
    registered_predictors,
    unregister_predictor,
)
from ncskit.design.predictors import rollout
from ncskit.simulation.networked import simulate, tracking_metrics


def _smoothed(step):
    """x_p = (rollout + previous prediction) / 2: a toy that keeps one state field of its own."""
    return 0.5 * (rollout(step.design, step.model, step.xi_hat, step.u_chrono) + step.fields["x_prev"])


TOY = PredictorKind(
    "toy_smoothed", "toy smoothed rollout", _smoothed, baseline=True,
    reason="a test kind, not analysed",
    state_fields=lambda design: (("x_prev", design.n),),
    update=lambda step, u: {"x_prev": _smoothed(step)},
    initial=lambda design, xhat0: {"x_prev": np.asarray(xhat0, float)},
)
OFFSET = np.array([0.01, 0.0])
SHIFTED = PredictorKind("toy_offset", "toy offset", lambda step: step.xi_hat + ca.DM(OFFSET),
                        reason="a test kind, not analysed")


@pytest.fixture
def toys():
    register_predictor(TOY)
    register_predictor(SHIFTED)
    yield
    unregister_predictor(TOY.name)
    unregister_predictor(SHIFTED.name)
    assert TOY.name not in registered_predictors()


def test_a_registered_toy_kind_simulates_end_to_end(pendulum, toys):
    design = pendulum.with_(predictor={"kind": "toy_smoothed"})
    lay = controller_layout(design)
    assert lay.names[-1] == "x_prev" and lay.get(initial_controller_state(design), "x_prev").tolist() == [0.05, 0.0]
    tr = simulate(design, t_final=3.0)
    assert np.all(np.isfinite(tr.x)) and tracking_metrics(tr, after=1.5)["max_tracking"] < 0.05
    # the prediction is the kind's own formula: half the rollout plus half the previous prediction
    shipped = controller_step(pendulum)
    step = controller_step(design)
    state = initial_controller_state(design)
    ref = design.reference.vector(0.0, design.n)
    prev = lay.get(state, "x_prev")
    for k in range(3):
        _, nxt, aux = step(0.05, ref, 1.0, state)
        x_p = aux_layout(design.n).get(np.array(aux).ravel(), "x_p")
        plain = initial_controller_state(pendulum, xhat0=lay.get(state, "xi_hat"))
        plain[controller_layout(pendulum).slice("W")] = lay.get(state, "W")
        plain[controller_layout(pendulum).slice("ubuf")] = lay.get(state, "ubuf")
        x_roll = aux_layout(design.n).get(np.array(shipped(0.05, ref, 1.0, plain)[2]).ravel(), "x_p")
        np.testing.assert_allclose(x_p, 0.5 * (x_roll + prev), rtol=1e-14, atol=1e-15)
        state = np.array(nxt).ravel()
        prev = lay.get(state, "x_prev")
        np.testing.assert_allclose(prev, x_p, rtol=1e-14, atol=1e-15)


def test_a_toy_kind_without_state_fields(pendulum, toys):
    design = pendulum.with_(predictor={"kind": "toy_offset"})
    assert controller_layout(design) == controller_layout(pendulum.with_(predictor={"kind": "none"}))
    tr = simulate(design, t_final=1.0)
    np.testing.assert_allclose(tr.x_p, tr.xi_hat + OFFSET, rtol=0, atol=1e-15)


def test_a_toy_kind_is_a_baseline_and_not_covered(pendulum, toys):
    from ncskit.simulation.baselines import baseline_labels
    from ncskit.verification.proof_coverage import covered_by_proof

    assert TOY.label in baseline_labels() and SHIFTED.label not in baseline_labels()
    check = covered_by_proof(pendulum.with_(predictor={"kind": "toy_smoothed"}))
    assert not check.passed and "toy_smoothed" in check.explanation and TOY.reason in check.explanation


def test_registry_refuses_bad_entries():
    with pytest.raises(ValueError, match="already registered"):
        register_predictor(predictor_kind("rollout"))
    with pytest.raises(ValueError, match="reason"):
        PredictorKind("toy_no_reason", "toy", lambda step: step.xi_hat)
    with pytest.raises(ValueError, match="must be one of"):
        predictor_kind("no_such_kind")


def test_shipped_registry():
    kinds = {k.name: k for k in predictor_kinds()}
    assert list(kinds) == ["rollout", "rollout_innovation", "smith", "none", "true_model"]
    assert [k for k in kinds if kinds[k].covered] == ["rollout"]
    assert [k for k in kinds if kinds[k].oracle] == ["true_model"]
    assert all(kinds[k].baseline for k in kinds)


def test_estimate_copies_refuses_a_state_that_is_not_a_copy(pendulum):
    from ncskit.design import estimate_copies

    doubled = PredictorKind("toy_doubled", "toy", lambda step: step.xi_hat, reason="a test kind",
                            state_fields=lambda design: (("x_twice", design.n),),
                            update=lambda step, u: {"x_twice": step.fields["x_twice"]},
                            initial=lambda design, xhat0: {"x_twice": 2 * np.asarray(xhat0, float)})
    register_predictor(doubled)
    try:
        with pytest.raises(ValueError, match="not a copy of xhat0"):
            estimate_copies(pendulum.with_(predictor={"kind": "toy_doubled"}))
    finally:
        unregister_predictor("toy_doubled")
