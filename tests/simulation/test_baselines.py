"""Every baseline on one scenario; the expected order on the benchmark.

On the shipped (certifiable) pendulum design the NN model has learned the open-loop-unstable
pendulum, and the classic Smith predictor x_p = z_k + xi_hat - z_{k-2m} runs that model open loop,
so z and z_{k-2m} grow like exp(4 t) and Smith diverges: the textbook limitation of the Smith
predictor for unstable plants. There no compensation is the worst of the *other* baselines and
Smith is asserted to diverge. On the earlier pendulum design (stable model polynomial
(s+2)^2, W0 = 0, observer poles -20/-40), no compensation is the worst of all.
"""
import math

import numpy as np
import pytest

from ncskit.design import Design
from ncskit.simulation.baselines import baseline_labels, baseline_table, run_baselines
from ncskit.simulation.scenario import named_scenario

EARLIER_PENDULUM = {
    "plant": {"name": "pendulum", "u_max": 50.0, "b_d": 0.1, "omega_lo": [-0.6, -1.5], "omega_hi": [0.6, 1.5],
              "params": {"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5, "g_d": 2.0, "g0": 1.15}},
    "timing": {"h": 0.001, "T": 0.05, "rk4_substeps": 1},
    "companion": {"poles": [-2.0, -2.0]},
    "basis": {"lo": [-0.6, -1.5], "hi": [0.6, 1.5], "points": [5, 5], "widths": [0.3, 0.75]},
    "observer": {"filter_roots": [-20.0], "alpha0": 40.0},
    "adaptation": {"learn": "f_only", "g_c": 1.35, "gamma": 2e4, "sigma": 1e-4, "projection": "box", "rho": 50.0},
    "predictor": {"kind": "rollout", "block": 5},
    "controller": {"lam": [10.0], "k": 10.0, "g_lo": 0.5},
    "reference": {"amplitude": math.pi / 30, "omega": 1.0},
    "scenario": {"t_final": 20.0, "x0": [0.05, 0.0], "xhat0": [0.0, 0.0], "disturbance": "sine",
                 "d_amplitude": 0.1, "d_omega": 2.0, "initial_radius": 0.05},
}


def _run(design):
    sc = named_scenario(design, "default", t_final=5.0)
    run = run_baselines(design, sc, after=2.5)
    assert list(run.trajectories) == baseline_labels()
    first = next(iter(run.trajectories.values()))
    for label, tr in run.trajectories.items():
        assert np.array_equal(tr.disturbance, first.disturbance), label
        assert np.array_equal(tr.x[0], first.x[0]), label
    assert run.trajectories["delay-free ideal"].m == 0 and run.trajectories["NN rollout"].m == design.timing.m
    assert all(label in baseline_table(run) for label in run.metrics)
    return run, {k: v["rms_tracking"] for k, v in run.metrics.items()}


@pytest.mark.parametrize("which", ["shipped", "earlier"])
def test_baselines_same_scenario_expected_order(design, which):
    run, rms = _run(design if which == "shipped" else Design.from_dict(EARLIER_PENDULUM))
    assert rms["true model"] <= rms["NN rollout"]
    others = {k: v for k, v in rms.items() if k != "classic Smith"}
    assert rms["no compensation"] == max(others.values())
    if which == "earlier":
        assert rms["no compensation"] == max(rms.values()) and run.ordered()[-1] == "no compensation"
    else:
        assert rms["classic Smith"] > 10 * rms["no compensation"]  # diverging, see the module docstring
