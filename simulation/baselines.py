"""Every baseline of one design on one scenario, in one run.

Each baseline is the design with one setting changed (``baseline_variants()``); everything else (plant,
gains, adaptation, reference, initial states, disturbance samples) is identical:

- ``delay-free ideal``: ``timing.T = 0`` (m = 0), same controller and predictor kind;
- one baseline per registered predictor kind marked ``baseline`` (``ncskit.design.predictors``), labelled
  with the kind's label: ``predictor.kind`` set to that kind. The shipped ones are ``NN rollout``,
  ``NN rollout + innovation`` (innovation L y~ held), ``classic Smith``, ``no compensation``
  (x_p = xi_hat) and ``true model`` (oracle f, g; no learning).
"""
from __future__ import annotations

from dataclasses import dataclass

from ncskit.design.predictors import predictor_kinds

from .networked import simulate_scenario, tracking_metrics
from .scenario import Scenario, scenario_from_design

__all__ = ["IDEAL", "baseline_variants", "baseline_labels", "baseline_design", "BaselineRun", "run_baselines",
           "baseline_table"]

IDEAL = "delay-free ideal"
"""The label of the baseline without delay (T = 0)."""


def baseline_variants() -> tuple[tuple[str, dict], ...]:
    """Every baseline as (label, change to the design): the delay-free ideal, then the registered baseline kinds.

    Returns
    -------
    tuple of (str, dict)
        The label and the ``Design.with_`` arguments of each baseline, in table order.

    Examples
    --------
    >>> baseline_variants()[0]
    ('delay-free ideal', {'timing': {'T': 0.0}})
    >>> baseline_variants()[1]
    ('NN rollout', {'predictor': {'kind': 'rollout'}})
    """
    kinds = tuple((k.label, {"predictor": {"kind": k.name}}) for k in predictor_kinds() if k.baseline)
    return ((IDEAL, {"timing": {"T": 0.0}}),) + kinds


def baseline_labels() -> list[str]:
    """The labels of ``baseline_variants()``, in table order.

    Returns
    -------
    list of str

    Examples
    --------
    >>> baseline_labels()[-1]
    'true model'
    """
    return [label for label, _ in baseline_variants()]


def baseline_design(design, label: str):
    """The design of the baseline called ``label``.

    Parameters
    ----------
    design : Design
        The design the baselines vary.
    label : str
        One of ``baseline_labels()``.

    Returns
    -------
    Design

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> baseline_design(pendulum_design(), "classic Smith").predictor.kind
    'smith'
    >>> baseline_design(pendulum_design().with_(network={"sc_loss": 0.1}), "delay-free ideal").network is None
    True
    """
    for name, change in baseline_variants():
        if name == label:
            if name == IDEAL and design.network is not None:
                change = {**change, "network": None}  # delay-free: no jitter and no loss either
            return design.with_(**change)
    raise ValueError(f"baseline {label!r}: must be one of {baseline_labels()}")


@dataclass(frozen=True)
class BaselineRun:
    """The trajectories of every baseline on one scenario, and steady-state metrics (``run_baselines``).

    Parameters
    ----------
    scenario : Scenario
        The scenario every baseline ran.
    trajectories : dict
        Label -> Trajectory.
    metrics : dict
        Label -> ``tracking_metrics`` of the run.
    after : float
        Start of the steady-state window of the metrics [s].

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.scenario import named_scenario
    >>> d = pendulum_design()
    >>> run = run_baselines(d, named_scenario(d, t_final=0.2), labels=["NN rollout", "no compensation"])
    >>> sorted(run.ordered())
    ['NN rollout', 'no compensation']
    """

    scenario: Scenario
    trajectories: dict  # label -> Trajectory
    metrics: dict  # label -> dict
    after: float

    def ordered(self, key: str = "rms_tracking") -> list:
        """Labels sorted by a metric, best first (diverged runs have inf).

        Parameters
        ----------
        key : str
            A ``tracking_metrics`` name.

        Returns
        -------
        list of str
        """
        return sorted(self.metrics, key=lambda lab: self.metrics[lab][key])


def run_baselines(design, scenario: Scenario | None = None, after: float | None = None, labels=None,
                  backend: str = "vm", progress: bool = False, store=None) -> BaselineRun:
    """Simulate every baseline (or ``labels``) on the same ``scenario``.

    Parameters
    ----------
    design : Design
    scenario : Scenario, optional
        Defaults to the design's own scenario.
    after : float, optional
        Start of the steady-state window of the metrics (default half the horizon).
    labels : sequence of str, optional
        Subset of ``baseline_labels()``.
    backend : {"vm", "compiled"}
        As in ``simulate``.
    progress : bool
        Show a tqdm bar (on stderr).
    store : MemoryStore or DiskStore, optional
        Where the runs' fields go (``simulate``; a ``DiskStore`` streams them to disk).

    Returns
    -------
    BaselineRun

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> run = run_baselines(pendulum_design().with_(scenario={"t_final": 0.2}), labels=["delay-free ideal"])
    >>> run.trajectories["delay-free ideal"].m
    0
    """
    scenario = scenario_from_design(design) if scenario is None else scenario
    after = scenario.t_final / 2 if after is None else float(after)
    labels = baseline_labels() if labels is None else list(labels)
    items = labels
    if progress:
        import sys

        from tqdm import tqdm

        items = tqdm(labels, desc="baselines", unit="run", file=sys.stderr)
    trajs, mets = {}, {}
    for label in items:
        tr = simulate_scenario(baseline_design(design, label), scenario, backend=backend, store=store)
        trajs[label] = tr
        mets[label] = tracking_metrics(tr, after)
    return BaselineRun(scenario=scenario, trajectories=trajs, metrics=mets, after=after)


def baseline_table(run: BaselineRun) -> str:
    """A fixed-width text table of the metrics (one row per baseline).

    Parameters
    ----------
    run : BaselineRun

    Returns
    -------
    str

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> run = run_baselines(pendulum_design().with_(scenario={"t_final": 0.2}), labels=["NN rollout"])
    >>> baseline_table(run).splitlines()[1].split()[:2]
    ['baseline', 'max|e|']
    """
    head = (f"{'baseline':26s} {'max|e|':>10s} {'RMS e':>10s} {'max||x-xd||':>12s} {'max obs':>10s} "
            f"{'max pred':>10s} {'max|u|':>8s}")
    lines = [f"steady state t >= {run.after:g} s, e = y - y_d(t-T); scenario {run.scenario.name!r}", head,
             "-" * len(head)]
    for label, m in run.metrics.items():
        lines.append(f"{label:26s} {m['max_tracking']:10.4g} {m['rms_tracking']:10.4g} {m['max_tracking_norm']:12.4g} "
                     f"{m['max_observer']:10.4g} {m['max_prediction']:10.4g} {m['max_u']:8.3g}")
    return "\n".join(lines)
