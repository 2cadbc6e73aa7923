"""All six baselines of one design on one scenario, in one run.

Each baseline is the design with one setting changed (``BASELINES``); everything else (plant,
gains, adaptation, reference, initial states, disturbance samples) is identical:

======================  =====================================================================
label                   change to the design
======================  =====================================================================
``delay-free ideal``    ``timing.T = 0`` (m = 0), same controller and predictor kind
``true model``          ``predictor.kind = "true_model"`` (oracle f, g; no learning)
``no compensation``     ``predictor.kind = "none"`` (x_p = xi_hat)
``classic Smith``       ``predictor.kind = "smith"``
``NN rollout``          ``predictor.kind = "rollout"``
``NN rollout + innov``  ``predictor.kind = "rollout_innovation"`` (innovation L y~ held)
======================  =====================================================================
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .networked import simulate_scenario, tracking_metrics
from .scenario import Scenario, scenario_from_design

__all__ = ["BASELINES", "baseline_design", "BaselineRun", "run_baselines", "baseline_table"]

BASELINES = (
    ("delay-free ideal", {"timing": {"T": 0.0}}),
    ("true model", {"predictor": {"kind": "true_model"}}),
    ("no compensation", {"predictor": {"kind": "none"}}),
    ("classic Smith", {"predictor": {"kind": "smith"}}),
    ("NN rollout", {"predictor": {"kind": "rollout"}}),
    ("NN rollout + innovation", {"predictor": {"kind": "rollout_innovation"}}),
)


def baseline_design(design, label: str):
    """The design of the baseline called ``label`` (see ``BASELINES``)."""
    for name, change in BASELINES:
        if name == label:
            return design.with_(**change)
    raise ValueError(f"baseline {label!r}: must be one of {[b for b, _ in BASELINES]}")


@dataclass(frozen=True)
class BaselineRun:
    """The trajectories of every baseline on one scenario, and steady-state metrics."""

    scenario: Scenario
    trajectories: dict  # label -> Trajectory
    metrics: dict  # label -> dict
    after: float

    def ordered(self, key: str = "rms_tracking") -> list:
        """Labels sorted by ``key`` (best first; diverged runs have inf)."""
        return sorted(self.metrics, key=lambda lab: self.metrics[lab][key])


def run_baselines(design, scenario: Scenario | None = None, after: float | None = None, labels=None,
                  backend: str = "vm", progress: bool = False) -> BaselineRun:
    """Simulate every baseline (or ``labels``) on the same ``scenario``.

    Parameters
    ----------
    design : Design
    scenario : Scenario, optional
        Defaults to the design's own scenario.
    after : float, optional
        Start of the steady-state window of the metrics (default half the horizon).
    labels : sequence of str, optional
        Subset of the ``BASELINES`` labels.
    backend : {"vm", "compiled"}
    progress : bool
        Show a tqdm bar (on stderr).
    """
    scenario = scenario_from_design(design) if scenario is None else scenario
    after = scenario.t_final / 2 if after is None else float(after)
    labels = [b for b, _ in BASELINES] if labels is None else list(labels)
    items = labels
    if progress:
        import sys

        from tqdm import tqdm

        items = tqdm(labels, desc="baselines", unit="run", file=sys.stderr)
    trajs, mets = {}, {}
    for label in items:
        tr = simulate_scenario(baseline_design(design, label), scenario, backend=backend)
        trajs[label] = tr
        mets[label] = tracking_metrics(tr, after)
    return BaselineRun(scenario=scenario, trajectories=trajs, metrics=mets, after=after)


def baseline_table(run: BaselineRun) -> str:
    """A fixed-width text table of the metrics (one row per baseline)."""
    head = (f"{'baseline':26s} {'max|e|':>10s} {'RMS e':>10s} {'max||x-xd||':>12s} {'max obs':>10s} "
            f"{'max pred':>10s} {'max|u|':>8s}")
    lines = [f"steady state t >= {run.after:g} s, e = y - y_d(t-T); scenario {run.scenario.name!r}", head,
             "-" * len(head)]
    for label, m in run.metrics.items():
        lines.append(f"{label:26s} {m['max_tracking']:10.4g} {m['rms_tracking']:10.4g} {m['max_tracking_norm']:12.4g} "
                     f"{m['max_observer']:10.4g} {m['max_prediction']:10.4g} {m['max_u']:8.3g}")
    return "\n".join(lines)
