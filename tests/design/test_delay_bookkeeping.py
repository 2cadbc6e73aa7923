"""Delay bookkeeping: with the true-model predictor, a perfect estimate and d = 0, x_p(t) = x(t + T_ca)."""
import numpy as np
import pytest

from ncskit.design import diag_layout, initial_loop_state, loop_layout, loop_rollout


def _run(design, steps):
    t = np.arange(steps) * design.timing.h
    R = design.reference.vector(t, design.n)
    D = np.zeros((1, steps))
    # x0 = 0 is an equilibrium with u = 0, so the history before t = 0 is consistent with the
    # zero-filled buffers and a perfect initial estimate xi_hat(0) = x(-T_sc) = 0.
    state0 = initial_loop_state(design, x0=np.zeros(design.n), xhat0=np.zeros(design.n))
    states, diags = loop_rollout(design, steps)(state0, R, D)
    lay = diag_layout(design.n)
    return lay.get(diags.T, "x"), lay.get(diags.T, "x_p"), lay.get(diags.T, "xi_hat")


def _check_exact(design, m_sc, m_ca):
    x, x_p, xi_hat = _run(design, 3000)
    N = x.shape[0]
    # x_p at step k predicts x at step k + m_ca, xi_hat at step k estimates x at step k - m_sc
    err_pred = np.max(np.abs(x_p[: N - m_ca] - x[m_ca:]))
    err_obs = np.max(np.abs(xi_hat[m_sc:] - x[: N - m_sc]))
    assert np.max(np.abs(x[:, 0])) > 0.05  # the loop really moves
    assert err_pred < 1e-11, err_pred
    assert err_obs < 1e-11, err_obs
    # off by one sample the errors are orders of magnitude larger: the test sees the bookkeeping
    assert np.max(np.abs(x_p[: N - m_ca - 1] - x[m_ca + 1:])) > 1e-5
    assert np.max(np.abs(xi_hat[m_sc + 1:] - x[: N - m_sc - 1])) > 1e-5


@pytest.mark.parametrize("T", [0.01, 0.05])
def test_true_model_prediction_is_exact_per_sample(pendulum, T):
    m = int(round(T / pendulum.timing.h))
    design = pendulum.with_(predictor={"kind": "true_model", "block": 1}, timing={"T": T})
    _check_exact(design, m, m)


@pytest.mark.parametrize("T_sc,T_ca", [(0.012, 0.031), (0.04, 0.007), (0.0, 0.02), (0.02, 0.0)])
def test_unequal_delays_predict_x_at_t_plus_T_ca(pendulum, T_sc, T_ca):
    """The rollout over M = m_sc + m_ca stored inputs from x(t_k - T_sc) lands on x(t_k + T_ca)."""
    design = pendulum.with_(predictor={"kind": "true_model", "block": 1}, timing={"T_sc": T_sc, "T_ca": T_ca})
    tm = design.timing
    assert (tm.m_sc, tm.m_ca, tm.M) == (round(T_sc * 1000), round(T_ca * 1000), round((T_sc + T_ca) * 1000))
    lay = loop_layout(design)
    assert lay.sizes[2:4] == (tm.m_sc, tm.m_ca)
    _check_exact(design, tm.m_sc, tm.m_ca)


def test_unequal_delays_with_the_disturbance_estimate_are_exact_too(pendulum):
    """With d = 0 and an exact model, d_hat stays 0 and the extended observer changes nothing."""
    design = pendulum.with_(predictor={"kind": "true_model", "block": 1}, timing={"T_sc": 0.013, "T_ca": 0.021},
                            observer={"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]})
    _check_exact(design, 13, 21)


def test_true_model_prediction_with_coarse_blocks_is_within_rk4_accuracy(pendulum):
    design = pendulum.with_(predictor={"kind": "true_model", "block": 5})
    m = design.timing.m
    x, x_p, _ = _run(design, 3000)
    N = x.shape[0]
    err = np.max(np.abs(x_p[: N - m] - x[m:]))
    # 20 RK4 steps of 5 ms over the horizon with the mean input of each block: the error is the
    # input-averaging error (first order in the block length) plus the RK4 error.
    assert err < 1e-4, err
    assert err > 1e-12  # and it is not the exact per-sample case


def test_loop_layout_names(pendulum):
    lay = loop_layout(pendulum)
    assert lay.names == ("x", "ctrl", "yline", "uline")
    assert lay.sizes[2] == lay.sizes[3] == pendulum.timing.m
    hold = loop_layout(pendulum.with_(timing={"startup": "hold"}))
    assert hold.names == ("x", "ctrl", "yline", "uline", "yfilled") and hold.sizes[-1] == 1
