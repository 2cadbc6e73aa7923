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
