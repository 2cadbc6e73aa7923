"""Every cvxpy answer re-verified independently here with numpy/scipy (not with the code under test)."""
import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov


def test_eq4_against_scipy(pendulum):
    from ncskit.verification.lyapunov import lyapunov_check

    A = pendulum.gains.A_s
    chk, P = lyapunov_check(A)
    assert chk.passed
    assert np.allclose(P, solve_continuous_lyapunov(A.T, -np.eye(2)), atol=1e-7)
    assert np.linalg.norm(A.T @ P + P @ A + np.eye(2)) < 1e-7
    assert np.min(np.linalg.eigvalsh(P)) > 0


def test_kyp_lemma1_numpy(pendulum):
    from ncskit.verification.kyp import kyp_check

    g = pendulum.gains
    chk, P, Q = kyp_check(g.A_o, g.b0, g.c)
    assert np.linalg.norm(P @ g.b0 - g.c) < 1e-8
    assert np.min(np.linalg.eigvalsh(P)) > 0
    assert np.min(np.linalg.eigvalsh(-(g.A_o.T @ P + P @ g.A_o))) > 0
    assert np.allclose(Q, -(g.A_o.T @ P + P @ g.A_o))
    # N/D = 1/(s + alpha0): the transfer function the lemma is about
    for s in (0.0, 1j, 10j, 1000j):
        assert g.transfer(s) == pytest.approx(1.0 / (s + pendulum.observer.alpha0))


def test_bounded_real_against_frequency_sweep(pendulum, cert):
    from ncskit.verification.bounded_real import hinf_norm_sdp

    g = pendulum.gains
    K = np.array(cert.constants["assumptions"]["K"])
    A_K = g.A_o + np.outer(g.b, K)
    bound, P = hinf_norm_sdp(A_K, g.b)
    w = np.concatenate([[0.0], np.logspace(-3, 5, 20000)])
    sweep = max(np.linalg.norm(np.linalg.solve(1j * wi * np.eye(2) - A_K, g.b)) for wi in w)
    assert sweep <= bound * (1 + 1e-6)
    assert bound <= sweep * 1.01
    M = np.block([[A_K.T @ P + P @ A_K + np.eye(2), (P @ g.b)[:, None]], [(P @ g.b)[None, :], -np.array([[bound**2]])]])
    assert np.max(np.linalg.eigvalsh(M)) <= 1e-12


def test_robust_observer_lmi_numpy(pendulum, cert):
    """(T8) with the certificate's own P, tau, mu, a: negative semidefinite by numpy; radius recomputed."""
    rob = cert.constants["robust"]
    asm = cert.constants["assumptions"]
    g = pendulum.gains
    P, tau, mu, a = np.array(rob["P"]), rob["tau"], rob["mu"], rob["a"]
    A_K = g.A_o + np.outer(g.b, asm["K"])
    Lh = asm["L_h"]
    Pb = (P @ g.b)[:, None]
    M = np.block([[A_K.T @ P + P @ A_K + 2 * a * P + tau * Lh**2 * np.eye(2), Pb, Pb],
                  [Pb.T, -np.array([[tau]]), np.zeros((1, 1))],
                  [Pb.T, np.zeros((1, 1)), -np.array([[mu]])]])
    assert np.max(np.linalg.eigvalsh(0.5 * (M + M.T))) <= 0
    assert np.min(np.linalg.eigvalsh(P)) >= 1 - 1e-7
    dbar = cert.constants["delta_bar"]
    assert dbar == pytest.approx(asm["eps_bar"] + asm["delta_W"] + asm["b_d"])
    r = dbar * np.sqrt(mu / (2 * a * np.min(np.linalg.eigvalsh(P))))
    assert cert.radii["observer"] == pytest.approx(r, rel=1e-9)
    assert cert.alpha == pytest.approx(2 * a) and cert.beta == pytest.approx(mu * dbar**2)
    # the Lyapunov function of the certificate is this P
    assert np.allclose(cert.P, P)


def test_lognorm_lmi_numpy(pendulum, cert):
    from itertools import product

    pred = cert.constants["prediction"]
    asm = cert.constants["assumptions"]
    P, nu = np.array(pred["P"]), pred["nu"]
    A = pendulum.gains.A_s
    b = pendulum.gains.b
    for th in product(*zip(asm["J_lo"], asm["J_hi"])):
        J = A + np.outer(b, th)
        S = J.T @ P + P @ J - 2 * nu * P
        assert np.max(np.linalg.eigvalsh(0.5 * (S + S.T))) <= 1e-9 * np.max(np.linalg.eigvalsh(P))


def test_adaptive_lmi_numpy(pendulum, cert):
    from ncskit.verification.adaptive import adaptive_lmi

    g = pendulum.gains
    alpha = cert.constants["adaptive"]["alpha_b"]
    nu, P = adaptive_lmi(g.A_o, g.b0, g.c, alpha)
    assert np.linalg.norm(P @ g.b0 - g.c) < 1e-7
    M = np.block([[g.A_o.T @ P + P @ g.A_o + alpha * P, (P @ g.b0)[:, None]],
                  [(P @ g.b0)[None, :], -np.array([[nu]])]])
    assert np.max(np.linalg.eigvalsh(0.5 * (M + M.T))) <= 0
    assert nu == pytest.approx(cert.constants["adaptive"]["nu_b"])


def test_l1_gain_closed_form():
    from ncskit.verification.tracking import tracking_gain
    from ncskit.verification.filters import l1_gain

    # 1/(s+20): L1 = 1/20
    g20 = l1_gain(np.array([[-20.0]]), np.array([1.0]), np.array([[1.0]]))[0]
    assert 0.05 <= g20 <= 0.05 * 1.01
    # (s+10)^-2 and s (s+10)^-2: 1/100 and 2/(10 e)
    gains = tracking_gain([10.0], 10.0)
    assert gains[0] == pytest.approx(0.01, rel=1e-2)
    assert gains[1] == pytest.approx(2 / (10 * np.e), rel=1e-2)
    assert np.all(gains >= [0.01, 2 / (10 * np.e)])  # an upper Riemann sum never under-estimates


def test_all_time_observer_bound_numpy(pendulum, cert):
    """(T9b): the all-time SDP's P satisfies (T8) at the chosen a and bounds V_e at the initial-box vertices."""
    from itertools import product

    from ncskit.verification.bounded_real import _all_time_lmi

    rob = cert.constants["robust"]
    asm = cert.constants["assumptions"]
    g = pendulum.gains
    A_K = g.A_o + np.outer(g.b, asm["K"])
    e0 = pendulum.x0 - pendulum.xhat0
    r0 = pendulum.scenario.initial_radius
    t, P = _all_time_lmi(A_K, g.b, asm["L_h"], rob["a"], cert.constants["delta_bar"], e0, r0)
    assert P is not None and np.min(np.linalg.eigvalsh(P)) >= 1 - 1e-7
    for v in product(*zip(e0 - r0, e0 + r0)):
        v = np.array(v)
        assert v @ P @ v <= t * (1 + 1e-9)
    box = np.sqrt(t) * np.sqrt(np.diag(np.linalg.inv(P)))
    assert np.all(box <= np.array(rob["box_all"]) * (1 + 1e-6))


def _third_order_observer():
    """A_K of a third-order observer with poles -100, -120, -150 (observer form, b = e3): its bounded-real P
    has condition about 1e8, where the SDP solver's own answer is several per cent loose."""
    l1, l2, l3 = np.poly([-100.0, -120.0, -150.0])[1:]
    A = np.array([[-l1, 1.0, 0.0], [-l2, 0.0, 1.0], [-l3, -3.0, -3.0]])
    return A, np.array([0.0, 0.0, 1.0])


def test_bounded_real_ill_conditioned_third_order():
    """The proven bound sits within 0.1 % above a dense frequency sweep, and its P satisfies the LMI (checked
    here in the coordinates where P has a unit diagonal, with numpy)."""
    from ncskit.verification.bounded_real import hinf_norm_sdp

    A, b = _third_order_observer()
    bound, P = hinf_norm_sdp(A, b)
    w = np.concatenate([[0.0], np.logspace(-3, 6, 40000)])
    sweep = max(np.linalg.norm(np.linalg.solve(1j * wi * np.eye(3) - A, b)) for wi in w)
    assert sweep <= bound <= sweep * 1.001
    d = 1.0 / np.sqrt(np.diag(P))
    T = np.diag(np.append(d, 1.0))
    M = np.block([[A.T @ P + P @ A + np.eye(3), (P @ b)[:, None]], [(P @ b)[None, :], -np.array([[bound**2]])]])
    assert np.max(np.linalg.eigvalsh(T @ M @ T)) < 0
    assert np.min(np.linalg.eigvalsh(P * np.outer(d, d))) > 0


def test_bounded_real_proof_rejects_a_level_below_the_norm():
    """The interval proof of (T7a) fails for a level 0.1 % below the true norm, whatever P is offered."""
    from ncskit.verification.bounded_real import _brl_riccati, _proven_brl, hinf_norm_sweep

    A, b = _third_order_observer()
    true = hinf_norm_sweep(A, b, points=40000)
    P = _brl_riccati(A, b, true * 1.01, 1e-2)
    d = 1.0 / np.sqrt(np.diag(P))
    assert _proven_brl(A, b, d, P * np.outer(d, d), (true * 1.01) ** 2) is not None
    assert _proven_brl(A, b, d, P * np.outer(d, d), (true * 0.999) ** 2) is None
