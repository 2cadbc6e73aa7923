"""The CasADi controller step equals an independent numpy implementation to 1e-10 over 2000 steps."""
import numpy as np
import pytest

from ncskit.design import controller_layout, controller_step, initial_controller_state, registered_predictors

from design.reference_numpy import PREDICTIONS, NumpyController


def pendulum_f(x, ga=9.8, mc=1.0, m=0.1, l=0.5):
    S = l * (4 / 3 - m * np.cos(x[0]) ** 2 / (mc + m))
    return (ga * np.sin(x[0]) - m * l * x[1] ** 2 * np.cos(x[0]) * np.sin(x[0]) / (mc + m)) / S


def pendulum_g(x, mc=1.0, m=0.1, l=0.5):
    S = l * (4 / 3 - m * np.cos(x[0]) ** 2 / (mc + m))
    return np.cos(x[0]) / (mc + m) / S


def third_f(x, a=1.0, b=0.5, c=0.3):
    return -a * x[0] + b * np.sin(x[0]) * x[1] - c * x[2] + 0.2 * np.tanh(x[1] * x[2])


def third_g(x):
    return 2.0 + 0.5 * np.cos(x[0])


VARIANTS = [
    ("pendulum", {}),
    ("pendulum", {"predictor": {"kind": "rollout_innovation"}}),
    ("pendulum", {"predictor": {"kind": "smith"}, "timing": {"T": 0.02}}),
    ("pendulum", {"predictor": {"kind": "none"}, "adaptation": {"learn": "f_and_g", "projection": "ball", "rho": 3.0}}),
    ("pendulum", {"predictor": {"kind": "true_model", "blocks": 100}, "timing": {"rk4_substeps": 2}}),
    ("pendulum", {"timing": {"T": 0.0}}),
    ("third_order", {"timing": {"T": 0.01}}),
    ("third_order", {"timing": {"T": 0.01}, "predictor": {"kind": "smith"}, "adaptation": {"learn": "f_and_g"}}),
    ("third_order", {"timing": {"T": 0.01}, "predictor": {"kind": "true_model"}}),
]


@pytest.mark.parametrize("plant,changes", VARIANTS, ids=[f"{p}-{i}" for i, (p, _) in enumerate(VARIANTS)])
def test_controller_step_matches_numpy(plant, changes, pendulum, third_order):
    base = pendulum if plant == "pendulum" else third_order
    design = base.with_(**changes)
    f, g = (pendulum_f, pendulum_g) if plant == "pendulum" else (third_f, third_g)
    ref_impl = NumpyController(design, f, g)
    step = controller_step(design)
    n = design.n
    rng = np.random.default_rng(7)
    s_ca = initial_controller_state(design, xhat0=0.02 * np.ones(n))
    s_np = s_ca.copy()
    assert s_ca.size == controller_layout(design).size
    worst_u, worst_s = 0.0, 0.0
    for k in range(2000):
        t = k * design.timing.h
        y_m = 0.1 * np.sin(1.3 * t) + 0.01 * rng.standard_normal()
        r = design.reference.vector(t, n)
        valid = 0.0 if k % 97 == 50 else 1.0  # dropped measurements too
        u_ca, s_next, aux = step(y_m, r, valid, s_ca)
        u_np, s_np_next, xp_np = ref_impl.step(y_m, r, valid, s_np)
        u_ca = float(u_ca)
        s_next = np.array(s_next).ravel()
        worst_u = max(worst_u, abs(u_ca - u_np) / (1 + abs(u_np)))
        worst_s = max(worst_s, np.max(np.abs(s_next - s_np_next) / (1 + np.abs(s_np_next))))
        np.testing.assert_allclose(np.array(aux).ravel()[:n], xp_np, rtol=1e-10, atol=1e-10)
        s_ca, s_np = s_next, s_np_next
    assert worst_u <= 1e-10, worst_u
    assert worst_s <= 1e-10, worst_s
    # the run must exercise the controller, not sit at zero
    assert np.max(np.abs(s_ca)) > 1e-3


def test_every_registered_kind_is_checked_against_numpy(pendulum, third_order):
    """A kind added to the registry must get a numpy prediction here and a variant above."""
    assert set(PREDICTIONS) == set(registered_predictors())
    tested = {(pendulum if plant == "pendulum" else third_order).with_(**changes).predictor.kind
              for plant, changes in VARIANTS}
    assert tested == set(registered_predictors())
