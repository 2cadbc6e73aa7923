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


ESO = {"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]}
ESO3 = {"disturbance": "estimate", "poles": [-40.0, -46.0, -52.0, -58.0]}
D_LAW = {"law": "disturbance", "gamma": 10.0, "sigma": 0.0, "projection": "box", "rho": 1000.0}

VARIANTS = [
    ("pendulum", {}),
    ("pendulum", {"predictor": {"kind": "rollout_innovation"}}),
    ("pendulum", {"predictor": {"kind": "smith"}, "timing": {"T": 0.02}}),
    ("pendulum", {"predictor": {"kind": "none"}, "adaptation": {"learn": "f_and_g", "projection": "ball", "rho": 3.0}}),
    ("pendulum", {"predictor": {"kind": "true_model", "block": 1}, "timing": {"rk4_substeps": 2}}),
    ("pendulum", {"timing": {"T": 0.0}}),
    ("third_order", {"timing": {"T": 0.01}}),
    ("third_order", {"timing": {"T": 0.01}, "predictor": {"kind": "smith"}, "adaptation": {"learn": "f_and_g"}}),
    ("third_order", {"timing": {"T": 0.01}, "predictor": {"kind": "true_model"}}),
]
"""The paper's controller (start-up "fill"), driven open loop by a noisy y_m."""

V2_VARIANTS = [
    # the extended observer with each law; the shipped example's settings (hold, settle, shaping)
    ("pendulum", {"observer": ESO, "timing": {"startup": "hold"}}),
    ("pendulum", {"observer": ESO, "adaptation": D_LAW, "controller": {"lam": [15.0], "k": 15.0}}),
    ("pendulum", {"observer": ESO, "adaptation": D_LAW, "controller": {"lam": [15.0], "k": 15.0,
                                                                      "shaping_poles": [-3.0, -3.5]},
                  "timing": {"startup": "hold", "settle": 0.05}}),
    # d_max clipping and the rate limit acting, a ball projection, unequal delays
    ("pendulum", {"observer": {**ESO, "d_max": 0.05}, "timing": {"T_sc": 0.03, "T_ca": 0.012, "startup": "hold"},
                  "predictor": {"block": 7},
                  "adaptation": {**D_LAW, "gamma": 2e4, "rate_limit": 0.05, "projection": "ball", "rho": 2.0}}),
    # the normalized basis (learning from scratch), unequal delays, the innovation-held rollout with d_hat
    ("pendulum", {"basis": {"normalized": True}, "adaptation": {"prior": []},
                  "timing": {"T_sc": 0.01, "T_ca": 0.04}, "predictor": {"block": 10}}),
    ("pendulum", {"basis": {"normalized": True}, "observer": ESO, "predictor": {"kind": "rollout_innovation"},
                  "adaptation": {**D_LAW, "prior": [], "gamma": 500.0, "sigma": 1e-3}}),
    # every kind with the extended observer and a hold
    ("pendulum", {"observer": ESO, "predictor": {"kind": "smith"}, "timing": {"T": 0.02, "startup": "hold"},
                  "adaptation": D_LAW}),
    ("pendulum", {"observer": ESO, "predictor": {"kind": "none"}, "adaptation": D_LAW,
                  "timing": {"startup": "hold", "settle": 0.01}}),
    ("pendulum", {"observer": ESO, "predictor": {"kind": "true_model", "block": 2}, "timing": {"T_sc": 0.0}}),
    ("third_order", {"timing": {"T_sc": 0.01, "T_ca": 0.006, "startup": "hold", "settle": 0.004},
                     "observer": ESO3, "adaptation": {"law": "disturbance", "gamma": 50.0, "sigma": 1e-3},
                     "controller": {"shaping_poles": [-2.0, [-3.0, 1.0], [-3.0, -1.0]]}}),
    ("third_order", {"timing": {"T": 0.01, "startup": "hold"}, "basis": {"normalized": True}}),
]
"""The options of the extended controller, driven in closed loop by a numpy plant (the extended observer's
gains would make an open-loop noise drive diverge)."""

PLANTS = {"pendulum": (pendulum_f, pendulum_g), "third_order": (third_f, third_g)}


def _plant_rk4(f, g, x, u, d, h):
    def rhs(z):
        out = np.concatenate([z[1:], [f(z) + g(z) * u + d]])
        return out

    k1 = rhs(x)
    k2 = rhs(x + h / 2 * k1)
    k3 = rhs(x + h / 2 * k2)
    k4 = rhs(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _compare(design, f, g, inputs, steps=2000, resync=False):
    """Step both implementations on the same inputs; ``inputs(k, u_history)`` -> (y_m, valid).

    With ``resync`` every step starts both from the CasADi state (the comparison of one step, without the
    growth of rounding differences through the controller's own dynamics, which in open loop has slowly
    growing modes: the plant closes that loop only for the CasADi copy)."""
    ref_impl = NumpyController(design, f, g)
    step = controller_step(design)
    n = design.n
    s_ca = initial_controller_state(design, xhat0=0.02 * np.ones(n))
    s_np = s_ca.copy()
    assert s_ca.size == controller_layout(design).size
    worst_u, worst_s, us = 0.0, 0.0, []
    for k in range(steps):
        t = k * design.timing.h
        y_m, valid = inputs(k, us)
        r = design.reference.vector(t, n)
        u_ca, s_next, aux = step(y_m, r, valid, s_ca)
        u_np, s_np_next, xp_np = ref_impl.step(y_m, r, valid, s_np)
        u_ca = float(u_ca)
        us.append(u_ca)
        s_next = np.array(s_next).ravel()
        worst_u = max(worst_u, abs(u_ca - u_np) / (1 + abs(u_np)))
        worst_s = max(worst_s, np.max(np.abs(s_next - s_np_next) / (1 + np.abs(s_np_next))))
        np.testing.assert_allclose(np.array(aux).ravel()[:n], xp_np, rtol=1e-10, atol=1e-10)
        s_ca, s_np = s_next, (s_next.copy() if resync else s_np_next)
    assert worst_u <= 1e-10, worst_u
    assert worst_s <= 1e-10, worst_s
    # the run must exercise the controller, not sit at zero
    assert np.max(np.abs(s_ca)) > 1e-3
    return ref_impl, np.array(us), s_ca


@pytest.mark.parametrize("plant,changes", VARIANTS, ids=[f"{p}-{i}" for i, (p, _) in enumerate(VARIANTS)])
def test_controller_step_matches_numpy(plant, changes, pendulum, third_order):
    base = pendulum if plant == "pendulum" else third_order
    design = base.with_(**changes)
    rng = np.random.default_rng(7)

    def inputs(k, us):
        t = k * design.timing.h
        y_m = 0.1 * np.sin(1.3 * t) + 0.01 * rng.standard_normal()
        return y_m, (0.0 if k % 97 == 50 else 1.0)  # dropped measurements too

    _compare(design, *PLANTS[plant], inputs)


@pytest.mark.parametrize("plant,changes", V2_VARIANTS, ids=[f"{p}-v2-{i}" for i, (p, _) in enumerate(V2_VARIANTS)])
def test_extended_controller_step_matches_numpy(plant, changes, pendulum, third_order):
    base = pendulum if plant == "pendulum" else third_order
    design = base.with_(**changes)
    f, g = PLANTS[plant]
    tm = design.timing
    h, m_sc, m_ca = tm.h, tm.m_sc, tm.m_ca
    # the estimate starts at 0.02 (``_compare``): a velocity error the observer must take out
    x = 0.02 * np.ones(design.n) + 0.03 * np.eye(design.n)[1]
    ys = []

    def inputs(k, us):
        nonlocal x
        # the plant before step k: it has received u_{k-1-m_ca} over the last period
        if k > 0:
            u_applied = us[k - 1 - m_ca] if k - 1 - m_ca >= 0 else 0.0
            x = _plant_rk4(f, g, x, u_applied, 0.1 * np.sin(2.0 * (k - 1) * h), h)
        ys.append(x[0])
        y_m = ys[max(k - m_sc, 0)]  # the loop's sensor line starts filled with y(0) (ignored by a hold)
        # a hold design gets nothing for its first 30 steps (and its sensor line), then drops now and then
        arrived = (k >= m_sc + 30) if tm.startup == "hold" else True
        return y_m, (1.0 if arrived and k % 97 != 96 else 0.0)

    ref_impl, us, final = _compare(design, f, g, inputs, resync=True)
    assert np.all(np.isfinite(final)) and np.max(np.abs(x)) < 1.0, x  # a sane closed loop
    ev = ref_impl.events
    if tm.startup == "hold":
        assert ev["first"] == 1 and ev["held"] == m_sc + 30
        assert np.all(us[: m_sc + 30 + tm.settle_steps] == 0.0) and np.any(us != 0.0)
    if design.controller.shaping_poles:
        assert ev["shaping_started"] == 1
    if design.observer.d_max != np.inf:
        assert ev["d_clipped"] > 50, ev
    if design.adaptation.rate_limit != np.inf:
        assert ev["rate_limited"] > 50, ev


def test_every_registered_kind_is_checked_against_numpy(pendulum, third_order):
    """A kind added to the registry must get a numpy prediction here and a variant above."""
    assert set(PREDICTIONS) == set(registered_predictors())
    for variants in (VARIANTS, V2_VARIANTS):
        tested = {(pendulum if plant == "pendulum" else third_order).with_(**changes).predictor.kind
                  for plant, changes in variants}
        assert tested == set(registered_predictors())
