"""All six baselines on one scenario; the expected order on the benchmark."""
import numpy as np

from ncskit.simulation.baselines import BASELINES, baseline_table, run_baselines
from ncskit.simulation.scenario import named_scenario


def test_six_baselines_same_scenario_expected_order(design):
    sc = named_scenario(design, "default", t_final=5.0)
    run = run_baselines(design, sc, after=2.5)
    assert list(run.trajectories) == [label for label, _ in BASELINES]
    first = next(iter(run.trajectories.values()))
    for label, tr in run.trajectories.items():
        assert np.array_equal(tr.disturbance, first.disturbance), label
        assert np.array_equal(tr.x[0], first.x[0]), label
    assert run.trajectories["delay-free ideal"].m == 0 and run.trajectories["NN rollout"].m == design.timing.m
    rms = {k: v["rms_tracking"] for k, v in run.metrics.items()}
    assert rms["true model"] <= rms["NN rollout"]
    assert rms["no compensation"] == max(rms.values())
    assert run.ordered()[-1] == "no compensation"
    text = baseline_table(run)
    assert all(label in text for label in rms)
