"""The pendulum benchmark (design.benchmarks): the oracle tracks, no compensation loses stability."""
import casadi as ca
import numpy as np
import pytest

from ncskit.design import controller_layout, initial_loop_state, loop_layout, loop_step
from ncskit.simulation.networked import simulate, tracking_metrics


@pytest.fixture(scope="module")
def runs(pendulum):
    return {kind: simulate(pendulum.with_(predictor={"kind": kind})) for kind in ("true_model", "none")}


def test_true_model_baseline_tracks_within_0_02(runs):
    m = tracking_metrics(runs["true_model"], after=10.0)
    assert m["max_tracking"] < 0.02, m


def _spectral_radius_at_rest(design):
    """Spectral radius of the loop-step Jacobian at the origin, weights excluded (frozen modes)."""
    step = loop_step(design)
    lay = loop_layout(design)
    s = ca.SX.sym("s", lay.size)
    J = ca.Function("J", [s], [ca.jacobian(step(s, ca.DM.zeros(design.n + 1), 0)[0], s)])
    A = np.array(J(initial_loop_state(design, x0=np.zeros(design.n), xhat0=np.zeros(design.n))))
    ctrl = lay.slice("ctrl")
    w = controller_layout(design).slice("W")
    drop = np.arange(ctrl.start + w.start, ctrl.start + w.stop)
    keep = np.setdiff1d(np.arange(lay.size), drop)
    return float(np.max(np.abs(np.linalg.eigvals(A[np.ix_(keep, keep)]))))


def test_no_compensation_loses_stability(pendulum, runs):
    """At lambda = k = 10 the uncompensated loop is unstable at the origin; saturation then holds it
    in a large oscillation far outside the oracle's tube."""
    rho_none = _spectral_radius_at_rest(pendulum.with_(predictor={"kind": "none"}))
    rho_true = _spectral_radius_at_rest(pendulum.with_(predictor={"kind": "true_model"}))
    assert rho_none > 1.0, f"no compensation: linearised loop spectral radius {rho_none} should exceed 1"
    assert rho_true < 1.0, f"true model: linearised loop spectral radius {rho_true} should be below 1"
    m_none = tracking_metrics(runs["none"], after=10.0)
    m_true = tracking_metrics(runs["true_model"], after=10.0)
    assert m_none["max_tracking"] > 10 * m_true["max_tracking"], (m_none, m_true)
    assert m_none["max_u"] == pytest.approx(pendulum.plant.u_max)  # the actuator saturates


def test_the_extended_controller_example():
    """examples/pendulum_eso.toml: tracks the nominal pendulum to 3e-4 after 10 s (the paper's controller: 4e-3),
    and from a large initial error (|x1| = 0.18, |x2| = 0.45, estimate velocity off by 0.45) its start-up hold,
    settling and shaped reference keep u off the saturation."""
    from pathlib import Path

    from ncskit.design import load_design, pendulum_eso_design

    design = pendulum_eso_design()
    assert load_design(Path(__file__).resolve().parents[2] / "examples" / "pendulum_eso.toml") == design
    nominal = tracking_metrics(simulate(design), after=10.0)
    assert nominal["max_tracking"] < 3e-4, nominal
    far = simulate(design, x0=[0.18, 0.45], xhat0=[0.18, 0.0])
    m = tracking_metrics(far, after=10.0)
    assert m["max_tracking"] < 3e-4 and 5.0 < m["max_u"] < 0.8 * design.plant.u_max, m
