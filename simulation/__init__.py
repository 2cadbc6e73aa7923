"""ncskit.simulation: the networked loop, baselines, Monte Carlo and UUB validation.

One concept per module:

- ``networked``: ``simulate`` / ``simulate_scenario`` -> ``Trajectory`` (exact shift-register delays,
  zero-order hold), ``tracking_metrics``;
- ``stream``: where a run's arrays live (``MemoryStore``, or ``DiskStore`` for a run streamed to disk);
- ``compiled``: the same loop as gcc-compiled C (CasADi-generated loop step driven by a C loop,
  cached by design hash);
- ``network``: seeded network models (bounded time-varying delays, Bernoulli and Gilbert-Elliott loss on each
  channel, ``NetworkModel``) and their realisations (``NetworkRealisation``), run by ``simulate(..., network=)``;
- ``scenario``: seeded scenarios built from a design's ``[scenario]`` (``Scenario``, ``named_scenario``);
- ``baselines``: every baseline of one design on one scenario (the delay-free ideal and the
  registered baseline predictor kinds);
- ``lqr_baseline``: the textbook design a control engineer would write instead (discrete LQR +
  disturbance observer + exact linear prediction over 2T, Q tuned by ``bench/peers.py``) in the same loop;
- ``crosscheck``: CVODES (``casadi.integrator``) against the RK4-stepped plant;
- ``monte_carlo``: runs over initial states and disturbances, in lockstep batches (``compiled.BatchedLoop``);
- ``engine``: where independent tasks run (``Engine``: this process, local workers or a Dask cluster);
- ``campaign``: the Monte Carlo of a grid of designs x conditions as one table (``Condition``, ``Campaign``);
- ``synthesis``: the search of certified gains by differential evolution through an ``Engine``
  (``synthesize``, ``SearchSpace``, ``Synthesis``, ``pareto_front``, ``front_table``);
- ``validation``: a Certificate's radii and Lyapunov decay checked on trajectories;
- ``report``: what the command line prints and writes: ``validation_step`` (a certificate checked on the
  design's run), ``simulation_report`` (``ncskit simulate``) and ``method_comparison`` (``ncskit demo``);
- ``plots``: PNG/PDF figures (matplotlib is loaded when a plot function is first used).

The functions ``monte_carlo.monte_carlo``, ``campaign.campaign`` and ``crosscheck.crosscheck`` are reached
through their modules: a package attribute of the same name would hide the module.
"""
from .baselines import BaselineRun, baseline_design, baseline_labels, baseline_table, baseline_variants, run_baselines
from .campaign import CAMPAIGN_COLUMNS, Campaign, Condition
from .crosscheck import CrossCheck, cvodes_plant_step
from .engine import Engine, task_seeds
from .lqr_baseline import TUNED_Q, LQRSmith, lqr_smith, simulate_lqr_smith
from .monte_carlo import MonteCarloRadius, MonteCarloResult, validate_monte_carlo
from .network import (
    BernoulliLoss,
    BoundedDelay,
    Channel,
    GilbertElliottLoss,
    NetworkModel,
    NetworkRealisation,
    newest_packets,
)
from .networked import BACKENDS, Trajectory, error_norms, simulate, simulate_scenario, tracking_metrics
from .report import (
    MethodComparison,
    SimulationReport,
    ValidationStep,
    method_comparison,
    simulation_heading,
    simulation_report,
    validation_step,
)
from .stream import MEMORY, DiskStore, MemoryStore
from .scenario import SCENARIO_NAMES, Scenario, named_scenario, sample_initial_states, scenario_from_design
from .synthesis import (
    OBJECTIVES,
    Candidate,
    SearchBound,
    SearchSpace,
    Synthesis,
    front_table,
    pareto_front,
    search_table,
    step_instructions,
    synthesize,
)
from .validation import LyapunovCheck, RadiusCheck, Validation, check_lyapunov, check_radius, validate

_PLOTS = ("plot_run", "plot_comparison", "plot_mc_envelope", "plot_synthesis")

__all__ = [
    # one run
    "simulate",
    "simulate_scenario",
    "Trajectory",
    "tracking_metrics",
    "error_norms",
    "BACKENDS",
    "DiskStore",
    "MemoryStore",
    "MEMORY",
    # the network: delays, loss, realisations
    "NetworkModel",
    "NetworkRealisation",
    "Channel",
    "BoundedDelay",
    "BernoulliLoss",
    "GilbertElliottLoss",
    "newest_packets",
    # scenarios
    "Scenario",
    "scenario_from_design",
    "named_scenario",
    "sample_initial_states",
    "SCENARIO_NAMES",
    # baselines
    "baseline_variants",
    "baseline_labels",
    "baseline_design",
    "run_baselines",
    "BaselineRun",
    "baseline_table",
    # the textbook peer
    "simulate_lqr_smith",
    "lqr_smith",
    "LQRSmith",
    "TUNED_Q",
    # ensembles and the continuous-time cross-check
    "MonteCarloResult",
    "validate_monte_carlo",
    "MonteCarloRadius",
    "CrossCheck",
    "cvodes_plant_step",
    # where tasks run, and campaigns over designs x conditions
    "Engine",
    "task_seeds",
    "Condition",
    "Campaign",
    "CAMPAIGN_COLUMNS",
    # synthesis of certified gains
    "synthesize",
    "Synthesis",
    "SearchSpace",
    "SearchBound",
    "Candidate",
    "OBJECTIVES",
    "pareto_front",
    "front_table",
    "search_table",
    "step_instructions",
    # validation of a certificate
    "validate",
    "Validation",
    "RadiusCheck",
    "LyapunovCheck",
    "check_radius",
    "check_lyapunov",
    "validation_step",
    "ValidationStep",
    # reports of the command line
    "simulation_report",
    "SimulationReport",
    "simulation_heading",
    "method_comparison",
    "MethodComparison",
    # figures
    *_PLOTS,
]


def __getattr__(name):
    if name in _PLOTS:
        from . import plots

        return getattr(plots, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
