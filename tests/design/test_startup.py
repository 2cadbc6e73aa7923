"""Start-up hold, settling and reference shaping of the controller step, and the loop's empty sensor line."""
import numpy as np
import pytest

from ncskit.design import (
    aux_layout,
    controller_layout,
    controller_step,
    diag_layout,
    initial_controller_state,
    initial_loop_state,
    loop_layout,
    loop_rollout,
)

ESO = {"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]}


def _step(design, y_m, t, valid, state):
    u, nxt, aux = controller_step(design)(y_m, design.reference.vector(t, design.n), valid, state)
    return float(u), np.array(nxt).ravel(), np.array(aux).ravel()


@pytest.mark.parametrize("changes", [{}, {"observer": ESO, "adaptation": {"law": "disturbance", "gamma": 10.0}}])
def test_hold_sends_zero_and_keeps_its_state_until_the_first_valid_sample(pendulum, changes):
    hold = pendulum.with_(timing={"startup": "hold"}, **changes)
    fill = pendulum.with_(**changes)
    lay = controller_layout(hold)
    assert lay.names[-1] == "started" and ("d_hat" in lay.names) == bool(changes)
    s = initial_controller_state(hold, xhat0=[0.01, 0.2])
    s[lay.slice("ubuf")] = np.linspace(-1.0, 1.0, hold.timing.M)  # a buffer to watch shifting
    for k in range(5):
        u, nxt, _ = _step(hold, 0.3, k * 1e-3, 0.0, s)
        assert u == 0.0
        expected = s.copy()
        expected[lay.slice("ubuf")] = np.concatenate([[0.0], s[lay.slice("ubuf")][:-1]])
        np.testing.assert_array_equal(nxt, expected)
        s = nxt
    # the first valid sample: xi_hat_1 <- y_m, then the normal step, which is the fill design's step from there
    y_m, t = 0.04, 5e-3
    u, nxt, aux = _step(hold, y_m, t, 1.0, s)
    flay = controller_layout(fill)
    start = np.concatenate([s[lay.slice(name)] for name in flay.names])
    start[0] = y_m
    u_f, nxt_f, aux_f = _step(fill, y_m, t, 1.0, start)
    assert u == u_f and u != 0.0
    assert aux_layout(2).get(aux, "y_tilde") == 0.0
    np.testing.assert_array_equal(aux, aux_f)
    np.testing.assert_array_equal(np.concatenate([nxt[lay.slice(name)] for name in flay.names]), nxt_f)
    assert nxt[lay.slice("started")] == 1.0
    # once started, an invalid sample is a dropped one: the observer runs open loop, u keeps coming
    u2, nxt2, aux2 = _step(hold, 0.0, t + 1e-3, 0.0, nxt)
    assert u2 != 0.0 and aux_layout(2).get(aux2, "y_tilde") == 0.0 and nxt2[lay.slice("started")] == 1.0


def test_settle_runs_the_observer_without_control_or_learning(pendulum):
    d = pendulum.with_(timing={"startup": "hold", "settle": 0.004}, observer=ESO,
                       adaptation={"law": "disturbance", "gamma": 1e3, "sigma": 0.0, "projection": "box", "rho": 1e3})
    lay = controller_layout(d)
    assert ("started", "age") == lay.names[-2:]
    s = initial_controller_state(d, xhat0=[0.0, 0.0])
    us = []
    for k in range(10):
        y_m = 0.02 + 0.01 * k if k >= 3 else 0.0
        u, nxt, _ = _step(d, y_m, k * 1e-3, 1.0 if k >= 3 else 0.0, s)
        us.append(u)
        if k < 3 + 4:  # not started, then 4 steps of settling: no control, no learning
            np.testing.assert_array_equal(nxt[lay.slice("W")], d.prior)
        if k == 3:
            assert nxt[lay.slice("xi_hat")][0] != 0.0  # the observer started
        # age counts the steps since the first valid sample, saturating at settle/h + 1
        assert nxt[lay.slice("age")][0] == (0 if k < 3 else min(k - 2, 5))
        s = nxt
    assert us[:7] == [0.0] * 7 and all(u != 0.0 for u in us[7:])
    assert np.any(s[lay.slice("W")] != d.prior)  # learning once control is on


def test_shaping_starts_from_the_prediction_and_decays(pendulum):
    d = pendulum.with_(timing={"startup": "hold"}, observer=ESO, controller={"shaping_poles": [-3.0, -3.5]})
    lay = controller_layout(d)
    assert lay.names[-2:] == ("started", "offset")
    shaping = d.shaping
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(shaping.A).real), [-3.5, -3.0])
    s = initial_controller_state(d, xhat0=[0.0, 0.3])
    assert np.all(s[lay.slice("offset")] == 0.0)
    u0, s, _ = _step(d, 0.0, 0.0, 0.0, s)  # nothing yet: the offset stays 0
    assert u0 == 0.0 and np.all(s[lay.slice("offset")] == 0.0)
    t = 1e-3
    u, nxt, aux = _step(d, 0.1, t, 1.0, s)
    x_p = aux_layout(2).get(aux, "x_p")
    o = x_p - d.reference.vector(t, 2)[:2]
    np.testing.assert_allclose(nxt[lay.slice("offset")], shaping.Phi @ o, rtol=1e-14, atol=1e-16)
    assert abs(aux_layout(2).get(aux, "s")[0]) < 1e-14  # the shaped reference starts at x_p: s = 0
    # later steps only decay the offset
    u2, nxt2, _ = _step(d, 0.1, t + 1e-3, 1.0, nxt)
    np.testing.assert_allclose(nxt2[lay.slice("offset")], shaping.Phi @ nxt[lay.slice("offset")], rtol=1e-14)


def test_the_loop_starts_with_an_empty_sensor_line(pendulum):
    d = pendulum.with_(timing={"startup": "hold", "T_sc": 0.02, "T_ca": 0.03}, observer=ESO, predictor={"block": 10},
                       adaptation={"law": "disturbance", "gamma": 10.0, "sigma": 0.0})
    m_sc, m_ca = d.timing.m_sc, d.timing.m_ca
    lay = loop_layout(d)
    s0 = initial_loop_state(d, x0=[0.1, 0.0], xhat0=[0.0, 0.0])
    assert lay.get(s0, "yfilled") == 0.0 and np.all(lay.get(s0, "yline") == 0.0)
    N = 200
    t = np.arange(N) * d.timing.h
    states, diags = loop_rollout(d, N)(s0, d.reference.vector(t, 2), np.zeros((1, N)))
    G = diag_layout(2)
    u, x, xi_hat = G.get(diags.T, "u")[:, 0], G.get(diags.T, "x"), G.get(diags.T, "xi_hat")
    assert np.all(u[:m_sc] == 0.0) and u[m_sc] != 0.0  # the first sample arrives at step m_sc
    assert np.all(xi_hat[: m_sc + 1] == 0.0)  # held, and the step m_sc starts from it
    # after step m_sc the estimate's first coordinate came from y(0)
    assert lay.get(states[:, m_sc], "ctrl")[0] != 0.0
    np.testing.assert_array_equal(G.get(diags.T, "u_applied")[:, 0][: m_sc + m_ca], 0.0)
    assert np.all(lay.get(states.T, "yfilled")[:, 0] == np.minimum(np.arange(1, N + 1), m_sc))
