"""Scenarios and runs are reproducible from their seed; profiles respect |d| <= b_d."""
import numpy as np
import pytest

from ncskit.simulation.networked import simulate, simulate_scenario
from ncskit.simulation.scenario import Disturbance, Scenario, named_scenario, sample_initial_states


def test_random_disturbance_reproducible_bounded_and_band_limited(design):
    sc = named_scenario(design, "random", t_final=20.0, seed=7)
    d1, d2 = sc.disturbance_samples(design), sc.disturbance_samples(design)
    assert np.array_equal(d1, d2)
    assert not np.array_equal(d1, sc.with_(seed=8).disturbance_samples(design))
    b_d = design.plant.b_d
    assert np.max(np.abs(d1)) <= b_d + 1e-15
    assert np.max(np.abs(d1)) > 0.2 * b_d
    power = np.abs(np.fft.rfft((d1 - d1.mean()) * np.hanning(d1.size))) ** 2
    w = 2 * np.pi * np.fft.rfftfreq(d1.size, design.timing.h)
    assert power[w > 7.0].sum() < 1e-4 * power.sum()  # cut-off 5 rad/s; only window leakage beyond it


def test_sine_step_none_profiles(design):
    t = np.linspace(0, 4, 401)
    assert np.allclose(Disturbance("sine", 0.1, 2.0).samples(t), 0.1 * np.sin(2 * t))
    step = Disturbance("step", 0.05, t_step=1.0).samples(t)
    assert np.all(step[t < 1.0] == 0) and np.all(step[t >= 1.0] == 0.05)
    assert np.all(Disturbance("none", 1.0).samples(t) == 0)
    with pytest.raises(ValueError, match="kind"):
        Disturbance("triangle", 0.1)


def test_amplitude_above_b_d_is_refused(design):
    sc = named_scenario(design, "sine").with_(disturbance=Disturbance("sine", 10 * design.plant.b_d, 2.0))
    with pytest.raises(ValueError, match="exceeds"):
        sc.check(design)
    sc.with_(allow_exceeding_bd=True).check(design)


def test_initial_states_seeded_in_ball(design):
    a = sample_initial_states(design, 50, 0.05, seed=3)
    assert np.array_equal(a, sample_initial_states(design, 50, 0.05, seed=3))
    assert np.all(np.linalg.norm(a - design.x0, axis=1) <= 0.05 + 1e-15)


def test_run_reproducible_from_seed(design):
    sc = named_scenario(design, "random", t_final=0.5, seed=11)
    a, b = simulate_scenario(design, sc), simulate_scenario(design, sc)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    c = simulate_scenario(design, sc.with_(seed=12))
    assert not np.array_equal(a.x, c.x)


def test_default_scenario_matches_legacy_simulate(design):
    sc = named_scenario(design, "default", t_final=0.3)
    assert np.array_equal(simulate_scenario(design, sc).x, simulate(design, 0.3).x)


def test_scenario_validation():
    from ncskit.design.settings import ReferenceSettings

    with pytest.raises(ValueError, match="t_final"):
        Scenario("x", -1.0, (0, 0), (0, 0), ReferenceSettings(0.1, 1.0))


ESO = {"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]}


def test_dropped_samples_from_a_validity_sequence(design):
    """valid[k] = 0 drops the measurement of step k: the innovation is 0 there, and only there (after the
    line filled); VM and compiled C agree bit for bit, with the validity row going through the compiled loop."""
    N = 400
    valid = (np.arange(N) % 7 != 3).astype(float)
    vm = simulate(design, N * design.timing.h, valid=valid)
    compiled = simulate(design, N * design.timing.h, valid=valid, backend="compiled")
    assert np.all(vm.y_tilde[valid == 0] == 0.0) and np.all(vm.y_tilde[1:][valid[1:] == 1] != 0.0)  # y~(0) = 0
    for name in ("x", "u", "x_p", "xi_hat", "y_tilde"):
        np.testing.assert_array_equal(getattr(vm, name), getattr(compiled, name))
    plain = simulate(design, N * design.timing.h)
    assert not np.array_equal(plain.x, vm.x)
    np.testing.assert_array_equal(simulate(design, N * design.timing.h, valid=np.ones(N, bool)).x, plain.x)
    with pytest.raises(ValueError, match="valid: need 400 flags, each 0 or 1"):
        simulate(design, N * design.timing.h, valid=np.full(N, 0.5))


def test_hold_start_up_in_the_loop_vm_and_compiled(design):
    """startup = "hold": nothing arrives before step m_sc, the controller sends 0 until then (and settle/h steps
    more); unequal delays; VM and compiled C agree bit for bit."""
    d = design.with_(timing={"startup": "hold", "settle": 0.01, "T_sc": 0.03, "T_ca": 0.02}, observer=ESO,
                     adaptation={"law": "disturbance", "gamma": 10.0, "sigma": 0.0, "projection": "box", "rho": 1e3},
                     controller={"lam": [15.0], "k": 15.0, "shaping_poles": [-3.0, -3.5]}, predictor={"block": 10})
    vm = simulate(d, 1.0, x0=[0.1, 0.2], xhat0=[0.1, 0.0])
    compiled = simulate(d, 1.0, x0=[0.1, 0.2], xhat0=[0.1, 0.0], backend="compiled")
    start = d.timing.m_sc + d.timing.settle_steps
    assert np.all(vm.u[:start] == 0.0) and vm.u[start] != 0.0
    assert (vm.m_sc, vm.m_ca) == (30, 20)
    for name in ("x", "u", "x_p", "xi_hat", "y_tilde"):
        np.testing.assert_array_equal(getattr(vm, name), getattr(compiled, name))
    with pytest.raises(ValueError, match="no single one-way delay"):
        vm.m
    # the target lags by T_ca: x(t) tracks x_d(t - T_ca)
    np.testing.assert_array_equal(vm.x_delayed_ref, d.reference.vector(vm.t - 0.02, 2)[:2].T)
