"""The tuned LQR + Smith baseline of the demo: one formula, the package's (scipy) against the bench's (python-control).

``bench/peers_lqr.py`` builds the same baseline with python-control (``control.c2d``, ``control.place``,
``control.dlqr``) and runs it in the bench's own numpy loop of the pendulum, which ``bench/peers.py`` checks
against ncskit's loop. Here the package's matrices must equal the bench's and its run in the ncskit loop setting
must reproduce the bench's run on the nominal case of the bench.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from ncskit.design import load_design, pendulum_design
from ncskit.simulation import method_comparison
from ncskit.simulation.lqr_baseline import LQR_LABEL, TUNED_Q, lqr_smith, simulate_lqr_smith
from ncskit.simulation.networked import tracking_metrics
from ncskit.simulation.scenario import scenario_from_design

ROOT = Path(__file__).resolve().parents[2]
DESIGN_FILE = ROOT / "examples" / "pendulum.toml"


@pytest.fixture(scope="module")
def bench_modules():
    pytest.importorskip("control", reason="python-control (a test extra) builds the bench's version")
    sys.path.insert(0, str(ROOT / "bench"))
    import peers
    import peers_lqr

    return peers, peers_lqr


@pytest.fixture(scope="module")
def nominal(bench_modules):
    """The bench's nominal case (T = 50 ms, d = 0.1 sin 2t) over 4 s."""
    peers, _ = bench_modules
    return peers.bench_design(load_design(DESIGN_FILE), 4.0)


def test_matrices_equal_the_python_control_version(bench_modules, nominal):
    _, peers_lqr = bench_modules
    sm = peers_lqr.smith_model(nominal, 0.05)
    base = lqr_smith(nominal)
    for name in ("A", "Ad", "Bd", "Az", "Bz", "L", "P", "G"):
        np.testing.assert_allclose(getattr(base, name), getattr(sm, name), rtol=1e-12, atol=0, err_msg=name)
    assert base.b == pytest.approx(sm.b, rel=1e-15)
    np.testing.assert_allclose(base.K, peers_lqr.lqr_gain(sm, *TUNED_Q), rtol=1e-12, atol=0)
    assert base.m == 50 and base.u_max == nominal.plant.u_max


def test_run_reproduces_the_bench_run_on_the_nominal_case(bench_modules, nominal):
    peers, peers_lqr = bench_modules
    sm = peers_lqr.smith_model(nominal, 0.05)
    bench_run, ctl = peers_lqr.run_lqr(nominal, sm, peers_lqr.lqr_gain(sm, *TUNED_Q)[None, :], [{}], 4.0)
    traj = simulate_lqr_smith(nominal)
    np.testing.assert_allclose(traj.x, bench_run.x[:, :, 0], rtol=0, atol=1e-11)
    np.testing.assert_allclose(traj.u, bench_run.u[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(traj.u_applied[:50], 0.0)
    np.testing.assert_allclose(traj.y_m, bench_run.y_m[:, 0], rtol=0, atol=1e-11)
    bench_error = peers.steady_error(bench_run.t, bench_run.x[:, 0, 0],
                                     nominal.reference.vector(bench_run.t - 0.05, 2)[0], 2.0)
    assert tracking_metrics(traj, 2.0)["max_tracking"] == pytest.approx(float(bench_error), rel=1e-8)
    # the estimate of x(t - T) and the prediction of x(t + T) converge on the nominal plant
    assert tracking_metrics(traj, 2.0)["max_observer"] < 1e-3
    assert np.nanmax(traj.prediction_error[2000:]) < 1e-2


def test_without_delay_the_observer_is_driven_by_the_input_itself():
    design = pendulum_design().with_(timing={"T": 0.0}, scenario={"t_final": 2.0})
    traj = simulate_lqr_smith(design)
    assert traj.m == 0 and lqr_smith(design).G.shape == (3, 0)
    np.testing.assert_array_equal(traj.u_applied, traj.u)
    np.testing.assert_array_equal(traj.x_p, traj.xi_hat)
    assert tracking_metrics(traj, 1.0)["max_tracking"] < 1e-3


def test_demo_table_has_the_baseline_row_on_the_same_scenario():
    design = pendulum_design().with_(scenario={"t_final": 0.4})
    comparison = method_comparison(design)
    row = comparison.table().splitlines()[-1]
    assert row.startswith(LQR_LABEL)
    same = simulate_lqr_smith(design, scenario_from_design(design))
    np.testing.assert_array_equal(comparison.lqr.x, same.x)
    assert float(row[32:].split()[0]) == pytest.approx(tracking_metrics(same, 0.2)["max_tracking"], rel=1e-3)
    assert list(comparison.runs())[-1] == LQR_LABEL


@pytest.mark.parametrize("change, message", [
    ({"Q": (0.0, 1.0)}, "Q = "),
    ({"Q": (1.0, float("nan"))}, "Q = "),
])
def test_bad_weights_are_one_line(change, message):
    with pytest.raises(ValueError, match=message):
        lqr_smith(pendulum_design(), **change)


def test_a_plant_that_is_not_second_order_is_refused():
    from ncskit.design import BENCHMARK_DESIGNS

    third = BENCHMARK_DESIGNS["third_order"]()
    with pytest.raises(ValueError, match="plant.n = 3"):
        lqr_smith(third)
