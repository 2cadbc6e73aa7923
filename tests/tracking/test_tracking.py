"""Tracking variants: the shipped variants beat what they replace, and the benchmark's margin search is right.

Short seeded runs only (a few seconds of simulated time each); no timing assertions.
"""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from ncskit.design import pendulum_design, third_order_design, van_der_pol_design
from ncskit.design.benchmarks import pendulum_fast_design
from ncskit.simulation.networked import simulate

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_tracking", ROOT / "bench" / "tracking.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _late_max(design, t_final, after):
    tr = simulate(design, t_final=t_final)
    assert np.all(np.isfinite(tr.x))
    return float(np.max(np.abs(tr.tracking_error[tr.t >= after])))


def test_fast_pendulum_is_the_certified_design_with_the_held_innovation():
    fast, cert = pendulum_fast_design(), pendulum_design()
    assert fast.predictor.kind == "rollout_innovation"
    assert fast.with_(predictor={"kind": cert.predictor.kind}).hash == cert.hash


def test_example_file_matches_fast_design():
    from ncskit.design import load_design

    assert load_design(ROOT / "examples" / "pendulum_fast.toml").hash == pendulum_fast_design().hash


def test_held_innovation_beats_plain_rollout_on_a_short_run():
    # seeded, deterministic: the default scenario (x0, d = 0.1 sin 2t) over 6 s, steady part t >= 3 s
    fast = _late_max(pendulum_fast_design(), 6.0, 3.0)
    plain = _late_max(pendulum_design(), 6.0, 3.0)
    oracle = _late_max(pendulum_design().with_(predictor={"kind": "true_model"}), 6.0, 3.0)
    assert fast < 0.6 * plain
    assert fast < 0.6 * oracle  # it rejects the disturbance the oracle does not model
    assert plain < 1.5 * oracle  # the certified default is within 1.5x of the oracle


def test_fast_design_is_not_covered_by_the_proof():
    from ncskit.verification.proof_coverage import covered_by_proof

    check = covered_by_proof(pendulum_fast_design())
    assert not check.passed
    assert "rollout_innovation" in check.explanation
    assert covered_by_proof(pendulum_design()).passed


@pytest.mark.parametrize("factory,old", [
    (van_der_pol_design, {"companion": {"poles": [-2.0, -2.0]},
                          "adaptation": {"g_c": 1.15, "gamma": 1e4, "sigma": 1e-4, "prior": []}}),
    (third_order_design, {"companion": {"poles": [-0.5, -0.5, -0.5]}, "predictor": {"kind": "rollout"},
                          "adaptation": {"g_c": 2.2, "gamma": 5e3, "sigma": 1e-4}}),
])
def test_retuned_designs_beat_the_old_tuning(factory, old):
    new = factory()
    before = _late_max(new.with_(**old), 8.0, 5.0)
    after = _late_max(new, 8.0, 5.0)
    assert after < 0.5 * before


def test_at_delay_keeps_the_substep_length():
    bench = _bench()
    d = pendulum_design()
    r = bench.substep_samples(d)
    for T in (0.02, 0.1, 0.25):
        dT = bench.at_delay(d, T)
        assert dT.timing.m == round(T / d.timing.h)
        assert bench.substep_samples(dT) == r
    assert bench.at_delay(d, 0.0).timing.m == 0
    with pytest.raises(ValueError):
        bench.at_delay(d, 0.051)  # 2m = 102 is not a multiple of 5


def test_tube_room_is_the_distance_from_the_tube_to_omega():
    bench = _bench()
    d = pendulum_design()
    assert bench.tube_room(d) == pytest.approx(0.6 - math.pi / 30)


@pytest.mark.parametrize("threshold", [0.013, 0.047, 0.3, 0.9, 2.0])
def test_delay_margin_bisection_finds_the_last_bounded_grid_point(monkeypatch, threshold):
    bench = _bench()
    seen = []

    def fake_bounded(design, runs, t_final, seed=0, threads=2):
        seen.append(design.timing.T)
        return design.timing.T <= threshold + 1e-12, 0.0

    monkeypatch.setattr(bench, "bounded", fake_bounded)
    d = pendulum_design()
    margin, found = bench.delay_margin(d, runs=1, t_final=1.0, resolution=0.01, t_max=1.0)
    # grid: multiples of 10 ms (2m a multiple of the 5-sample rollout block)
    expected = min(math.floor(threshold / 0.01 + 1e-9) * 0.01, 1.0)
    assert margin == pytest.approx(expected)
    assert found == (threshold < 1.0)
    assert len(seen) == len(set(seen))  # every delay evaluated once


def test_van_der_pol_prior_is_the_identified_one():
    from ncskit.design.benchmarks import VAN_DER_POL_PRIOR
    from ncskit.verification.identification import identify_prior, record_experiment

    d = van_der_pol_design()
    W = identify_prior(d, record_experiment(d))
    np.testing.assert_allclose(W, VAN_DER_POL_PRIOR, rtol=1e-7, atol=1e-9)


def test_third_order_held_innovation_beats_plain_rollout():
    d = third_order_design()
    assert d.predictor.kind == "rollout_innovation"
    assert _late_max(d, 8.0, 5.0) < _late_max(d.with_(predictor={"kind": "rollout"}), 8.0, 5.0)


def test_monte_carlo_boundedness_separates_compensation_from_none():
    # the margin criterion on real runs: at T = 0.1 s the NN rollout stays in the tube ball, no compensation falls
    bench = _bench()
    d = bench.at_delay(pendulum_design(), 0.1)
    ok_nn, worst_nn = bench.bounded(d, runs=2, t_final=4.0, threads=1)
    ok_none, worst_none = bench.bounded(d.with_(predictor={"kind": "none"}), runs=2, t_final=4.0, threads=1)
    assert ok_nn and worst_nn < 0.1 * bench.tube_room(d)
    assert not ok_none and worst_none > bench.tube_room(d)
