"""Delay bookkeeping: with the true-model predictor, a perfect estimate and d = 0, x_p(t) = x(t + T)."""
import numpy as np
import pytest

from ncskit.design import diag_layout, initial_loop_state, loop_layout, loop_rollout


def _run(design, steps):
    t = np.arange(steps) * design.timing.h
    R = design.reference.vector(t, design.n)
    D = np.zeros((1, steps))
    # x0 = 0 is an equilibrium with u = 0, so the history before t = 0 is consistent with the
    # zero-filled buffers and a perfect initial estimate xi_hat(0) = x(-T) = 0.
    state0 = initial_loop_state(design, x0=np.zeros(design.n), xhat0=np.zeros(design.n))
    states, diags = loop_rollout(design, steps)(state0, R, D)
    lay = diag_layout(design.n)
    return lay.get(diags.T, "x"), lay.get(diags.T, "x_p"), lay.get(diags.T, "xi_hat")


@pytest.mark.parametrize("T", [0.01, 0.05])
def test_true_model_prediction_is_exact_per_sample(pendulum, T):
    m = int(round(T / pendulum.timing.h))
    design = pendulum.with_(predictor={"kind": "true_model", "blocks": 2 * m}, timing={"T": T})
    x, x_p, xi_hat = _run(design, 3000)
    N = x.shape[0]
    # x_p at step k predicts x at step k + m, xi_hat at step k estimates x at step k - m
    err_pred = np.max(np.abs(x_p[: N - m] - x[m:]))
    err_obs = np.max(np.abs(xi_hat[m:] - x[: N - m]))
    assert np.max(np.abs(x[:, 0])) > 0.05  # the loop really moves
    assert err_pred < 1e-11, err_pred
    assert err_obs < 1e-11, err_obs
    # off by one sample the error is orders of magnitude larger: the test sees the bookkeeping
    assert np.max(np.abs(x_p[: N - m - 1] - x[m + 1:])) > 1e-5


def test_true_model_prediction_with_coarse_blocks_is_within_rk4_accuracy(pendulum):
    design = pendulum.with_(predictor={"kind": "true_model", "blocks": 20})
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
