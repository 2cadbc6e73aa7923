"""The reports of the simulation layer: what ``ncskit simulate`` and ``ncskit demo`` print and write.

- ``validation_step(design)`` -> ``ValidationStep``: simulate the design's scenario and check a certificate on
  it: one line per certified radius with its conservatism ratio, and one line for the Lyapunov decay. Without a
  certificate argument it asks ``ncskit.verification.certify`` for one.
- ``simulation_report(design, scenario)`` -> ``SimulationReport``: the baselines, the validation step, an
  optional CVODES cross-check and Monte Carlo; its text (``lines``), its ``table``, ``arrays`` and
  ``summary_markdown``, and ``write(out)`` for the npz, the plots, the validation JSON and the summary.
- ``method_comparison(design)`` -> ``MethodComparison``: every registered baseline predictor kind, and the tuned
  LQR + Smith baseline (``lqr_baseline``) for a second-order plant, on the design's own scenario, as the demo's
  table and figure.

The command line parses its arguments, calls these and prints what they return.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass

import numpy as np

from ncskit.design.budget import COPIES_PER_SIMULATION, check_disk, check_monte_carlo, check_simulation, check_stream
from ncskit.design.predictors import predictor_kind, predictor_kinds

from .baselines import BaselineRun, baseline_table, run_baselines
from .crosscheck import CrossCheck
from .lqr_baseline import LQR_LABEL, simulate_lqr_smith
from .monte_carlo import MonteCarloResult
from .networked import BACKENDS, Trajectory, simulate_scenario, tracking_metrics
from .scenario import Scenario, scenario_from_design
from .validation import Validation, validate

__all__ = ["ValidationStep", "validation_step", "get_certificate", "SimulationReport", "simulation_report",
           "simulation_heading", "TRAJECTORY_FIELDS", "MethodComparison", "method_comparison", "method_label"]

TRAJECTORY_FIELDS = ("t", "x", "xi_hat", "x_p", "u", "u_applied", "y_m", "y_tilde", "W_norm", "x_delayed_ref",
                     "disturbance")
"""The ``Trajectory`` fields a simulation report saves for every run (``<run>/<field>`` in the npz)."""


def get_certificate(design, certificate=None):
    """The certificate to validate: the given one, else ``certify(design)``.

    Parameters
    ----------
    design : Design
    certificate : Certificate, optional
        Used as it is when given.

    Returns
    -------
    (Certificate, str)
        The certificate and a note on where it came from.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> get_certificate(pendulum_design(), "given")
    ('given', 'certificate given')
    """
    if certificate is not None:
        return certificate, "certificate given"
    from ncskit.verification import certify  # on use: the verification layer loads cvxpy

    return certify(design), "certificate from ncskit.verification.certify"


@dataclass(frozen=True)
class ValidationStep:
    """A run of the design's own scenario, the certificate used and the validation result.

    Parameters
    ----------
    trajectory : Trajectory
        The run (with controller states).
    certificate : Certificate
        The certificate validated.
    validation : Validation
        Its radii and Lyapunov decay checked on the run.
    note : str
        Where the certificate came from.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> cert = SimpleNamespace(design_hash=d.hash, passed=True, alpha=1.0, beta=1.0,
    ...                        radii={"observer": 1.0, "prediction": 1.0, "tracking": 1.0},
    ...                        lyapunov=lambda xi, ctrl: [0.0] * len(xi))
    >>> step = validation_step(d, cert, t_final=0.2)
    >>> step.lines()[0].startswith("[certificate passed] observer")
    True
    """

    trajectory: Trajectory
    certificate: object
    validation: Validation
    note: str

    def lines(self) -> list:
        """One line per certified radius (each containing "conservatism"), then the Lyapunov line.

        Returns
        -------
        list of str
        """
        head = "certificate passed" if self.validation.certificate_passed else "certificate did NOT pass all checks"
        return [f"[{head}] " + line if i == 0 else line for i, line in enumerate(self.validation.lines())]


def validation_step(design, certificate=None, scenario: Scenario | None = None, t_final: float | None = None,
                    backend: str = "vm", store=None) -> ValidationStep:
    """Simulate ``design`` (controller states kept) and validate ``certificate`` on the run.

    Parameters
    ----------
    design : Design
    certificate : Certificate, optional
        Default: ``ncskit.verification.certify(design)``.
    scenario : Scenario, optional
        Default: the design's own scenario.
    t_final : float, optional
        Horizon override for the default scenario.
    backend : {"vm", "compiled"}
        As in ``simulate``.
    store : MemoryStore or DiskStore, optional
        Where the run's fields go; with a ``DiskStore`` the run is streamed and the certificate's Lyapunov
        function is evaluated on its states chunk by chunk (``simulate(..., lyapunov=...)``).

    Returns
    -------
    ValidationStep

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> step = validation_step(pendulum_design(), t_final=1.0)  # doctest: +SKIP
    >>> step.validation.violated  # doctest: +SKIP
    False
    """
    scenario = scenario_from_design(design, t_final) if scenario is None else scenario
    cert, note = get_certificate(design, certificate)
    if store is not None and store.streamed:
        traj = simulate_scenario(design, scenario, backend=backend, store=store, lyapunov=cert.lyapunov)
    else:
        traj = simulate_scenario(design, scenario, return_states=True, backend=backend, store=store)
    return ValidationStep(trajectory=traj, certificate=cert, validation=validate(traj, cert), note=note)


def _array_key(label: str) -> str:
    """A run's label as an npz key prefix: "NN rollout + innovation" -> "nn_rollout_innovation"."""
    return re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_")


def simulation_heading(design, scenario: Scenario) -> str:
    """The first line of ``ncskit simulate``: the design, its predictor, the scenario and the timing.

    Parameters
    ----------
    design : Design
    scenario : Scenario

    Returns
    -------
    str

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.scenario import named_scenario
    >>> d = pendulum_design()
    >>> simulation_heading(d, named_scenario(d, "none")).split(", ")[2]
    "scenario 'none' (none disturbance"
    """
    return (f"ncskit simulate: design {design.hash[:12]} ({design.plant.name}, predictor {design.predictor.kind}), "
            f"scenario {scenario.name!r} ({scenario.disturbance.kind} disturbance, seed {scenario.seed}), "
            f"{scenario.t_final:g} s, {design.timing.delays_text}, h = {design.timing.h * 1e3:g} ms")


@dataclass(frozen=True)
class SimulationReport:
    """One design on one scenario: the baselines, the certificate's validation, a cross-check and a Monte Carlo.

    Built by ``simulation_report``; ``lines()`` is the text ``ncskit simulate`` prints after its heading and
    ``write(out)`` writes its files.

    Parameters
    ----------
    design : Design
        The simulated design.
    scenario : Scenario
        The scenario of the design's run and of every baseline.
    step : ValidationStep
        The design's run and the certificate validated on it.
    baselines : BaselineRun
        Every baseline on the scenario.
    crosscheck : CrossCheck or None
        The CVODES cross-check of the design's run, when asked for.
    monte_carlo : MonteCarloResult or None
        The Monte Carlo, when asked for.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design().with_(scenario={"t_final": 0.2})
    >>> cert = SimpleNamespace(design_hash=d.hash, passed=True, alpha=1.0, beta=1.0,
    ...                        radii={"observer": 1.0, "prediction": 1.0, "tracking": 1.0},
    ...                        lyapunov=lambda xi, ctrl: [0.0] * len(xi))
    >>> report = simulation_report(d, certificate=cert, progress=False)
    >>> report.lines()[1].startswith("steady state t >= 0.1 s"), report.arrays()["design/x"].shape
    (True, (200, 2))
    """

    design: object
    scenario: Scenario
    step: ValidationStep
    baselines: BaselineRun
    crosscheck: CrossCheck | None = None
    monte_carlo: MonteCarloResult | None = None

    def heading(self) -> str:
        """The first line (``simulation_heading``).

        Returns
        -------
        str
        """
        return simulation_heading(self.design, self.scenario)

    def table(self) -> str:
        """The steady-state metrics of every baseline (``baseline_table``).

        Returns
        -------
        str
        """
        return baseline_table(self.baselines)

    def monte_carlo_description(self) -> str:
        """What the Monte Carlo drew: the initial ball, the disturbance and the seeds ("" without one).

        Returns
        -------
        str
        """
        mc = self.monte_carlo
        if mc is None:
            return ""
        dist = mc.disturbance
        centre = [float(v) for v in self.design.x0]
        return (f"x0 uniform in the ball of radius {self.design.scenario.initial_radius:g} around {centre}, "
                f"{dist['kind']} disturbance |d| <= {dist['amplitude']:g} (cut-off {dist['omega']:g} rad/s), "
                f"one seed per run from seed {self.scenario.seed}")

    def monte_carlo_lines(self) -> list:
        """One line per certified error radius: the worst empirical bound over the runs against the radius.

        Returns
        -------
        list of str
            Empty without a Monte Carlo.
        """
        if self.monte_carlo is None:
            return []
        from .monte_carlo import validate_monte_carlo

        return [r.line() for r in validate_monte_carlo(self.monte_carlo, self.step.certificate).values()]

    def lines(self) -> list:
        """The text after the heading: the table, the validation, the cross-check and the Monte Carlo lines.

        Returns
        -------
        list of str
        """
        out = ["", self.table(), "", "certificate validation on the design's own run (" + self.step.note + "):"]
        out += ["  " + line for line in self.step.lines()]
        if self.crosscheck is not None:
            out += ["", self.crosscheck.summary()]
        mc = self.monte_carlo
        if mc is not None:
            out += ["", f"Monte Carlo: {mc.runs} runs ({int(mc.diverged.sum())} diverged), {mc.wall_time:.1f} s wall "
                        f"on {mc.threads} threads ({mc.backend}); {self.monte_carlo_description()}"]
            out += ["  " + line for line in self.monte_carlo_lines()]
        return out

    def arrays(self) -> dict:
        """Every saved array by npz key: ``<run>/<field>`` of each run, V and its bound, and ``mc/...``.

        Returns
        -------
        dict
            Key -> ndarray.
        """
        arrays = {}
        for label, tr in [("design", self.step.trajectory)] + list(self.baselines.trajectories.items()):
            key = _array_key(label)
            for field in TRAJECTORY_FIELDS:
                arrays[f"{key}/{field}"] = getattr(tr, field)
        validation = self.step.validation
        if validation is not None and validation.lyapunov.applicable:
            arrays["design/V"] = validation.lyapunov.V
            arrays["design/V_bound"] = validation.lyapunov.bound
        mc = self.monte_carlo
        if mc is not None:
            arrays.update({"mc/t": mc.t, "mc/x0": mc.x0, "mc/seeds": mc.seeds, "mc/diverged": mc.diverged})
            arrays.update({f"mc/{name}": env for name, env in mc.envelopes.items()})
        return arrays

    def summary_markdown(self, files=()) -> str:
        """The summary as Markdown: scenario, baselines, validation, cross-check, Monte Carlo and the files.

        Parameters
        ----------
        files : sequence of str
            Names of the files written beside the summary (listed, then ``summary.md`` itself).

        Returns
        -------
        str
        """
        d, step = self.design, self.step
        out = [f"# ncskit simulate: {d.plant.name}, design {d.hash[:12]}", "",
               f"scenario: `{json.dumps(self.scenario.to_dict())}`", "", "## Baselines", "", "```", self.table(),
               "```", "", "## Certificate validation (" + step.note + ")", "", "```", *step.lines(), "```", ""]
        if self.crosscheck is not None:
            out += ["## CVODES cross-check", "", self.crosscheck.summary(), ""]
        mc = self.monte_carlo
        if mc is not None:
            out += ["## Monte Carlo", "", f"{mc.runs} runs, {int(mc.diverged.sum())} diverged, "
                    f"{mc.wall_time:.1f} s on {mc.threads} threads; {self.monte_carlo_description()}", "", "```",
                    *self.monte_carlo_lines(), "```", ""]
        out += ["## Files", ""] + [f"- {name}" for name in files] + ["- summary.md"]
        return "\n".join(out) + "\n"

    def write(self, out) -> list:
        """Write the Monte Carlo envelope plot, ``trajectories.npz``, the run and baseline plots,
        ``validation.json`` and ``summary.md``.

        Parameters
        ----------
        out : OutputDir
            Where to write (``ncskit.export.OutputDir``, or anything whose ``claim(name)`` returns a path).

        Returns
        -------
        list of Path
            The files written, in that order.
        """
        from .plots import plot_comparison, plot_mc_envelope, plot_run, write_output

        step = self.step
        written = []
        if self.monte_carlo is not None:
            radii = {k: float(v) for k, v in step.certificate.radii.items()}
            written += plot_mc_envelope(self.monte_carlo, out, radii)
        arrays = self.arrays()
        written.append(write_output(out, "trajectories.npz", lambda p: np.savez_compressed(p, **arrays)))
        written += plot_run(step.trajectory, out, "run", step.validation)
        written += plot_comparison(self.baselines.trajectories, out, "baselines", formats=("png", "pdf"))
        if step.validation is not None:
            text = json.dumps(step.validation.to_dict(), indent=1, default=float)
            written.append(write_output(out, "validation.json", lambda p: p.write_text(text)))
        summary = self.summary_markdown([p.name for p in written])
        written.append(write_output(out, "summary.md", lambda p: p.write_text(summary)))
        return written


def simulation_report(design, scenario: Scenario | None = None, *, certificate=None, backend: str = "auto",
                      crosscheck: bool = False, mc_runs: int = 0, threads: int = 2, processes: int = 1,
                      progress: bool = True, client=None, store=None) -> SimulationReport:
    """Simulate ``design`` on ``scenario`` with every baseline, validate a certificate, and optionally cross-check
    with CVODES and run a Monte Carlo.

    Parameters
    ----------
    design : Design
    scenario : Scenario, optional
        Default: the design's own scenario.
    certificate : Certificate, optional
        Default: ``ncskit.verification.certify(design)``.
    backend : {"auto", "vm", "compiled"}
        ``auto``: the CasADi VM for the single runs (compiled C when they are streamed) and the compiled C loop
        for the Monte Carlo.
    crosscheck : bool
        Compare the design's run with CVODES (a Python loop: use short horizons).
    mc_runs : int
        Monte Carlo runs (0: none), from the scenario's seed over its horizon.
    threads, processes : int
        Monte Carlo threads and worker processes.
    progress : bool
        tqdm bars on stderr.
    client : distributed.Client, optional
        Run the Monte Carlo on this Dask cluster (``processes`` is then unused).
    store : MemoryStore or DiskStore, optional
        Where the runs' fields go. A run too long for the memory budget (``should_stream``) needs a
        ``DiskStore``, which streams every run to disk (the command line puts it in its output folder);
        the caller closes it after writing the report.

    Returns
    -------
    SimulationReport

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> report = simulation_report(pendulum_design().with_(scenario={"t_final": 1.0}), mc_runs=2)  # doctest: +SKIP
    >>> report.monte_carlo.runs  # doctest: +SKIP
    2
    """
    if backend != "auto" and backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: must be 'auto' or one of {list(BACKENDS)}")
    if int(mc_runs) != mc_runs or mc_runs < 0:
        raise ValueError(f"mc_runs = {mc_runs!r}: the number of Monte Carlo runs must be an integer >= 0")
    for name, value in (("threads", threads), ("processes", processes)):
        if isinstance(value, bool) or int(value) != value or value < 1:
            raise ValueError(f"{name} = {value!r}: need an integer >= 1")
    scenario = scenario_from_design(design) if scenario is None else scenario
    scenario.check(design)
    timing = design.timing
    shortest = (2 * max(timing.m_sc, timing.m_ca) + 2) * timing.h
    if scenario.t_final < shortest - 1e-12:
        # the validated errors are defined only between T_sc and t_final - T_ca; the tail is the second half
        raise ValueError(f"t_final = {scenario.t_final:g} s: a simulation report needs at least "
                         f"2 max(T_sc, T_ca) + 2 h = {shortest:g} s (the observer error is defined only after T_sc, "
                         f"the prediction error only until t_final - T_ca)")
    # every run this report holds, and the Monte Carlo, are checked against the budget before any starts
    if store is not None and store.streamed:
        check_stream(design, scenario.t_final, COPIES_PER_SIMULATION, with_states=1)
        check_disk(design, scenario.t_final, COPIES_PER_SIMULATION, store.directory)
        if crosscheck:
            raise ValueError("crosscheck: the CVODES cross-check holds the whole run in memory; not for a streamed "
                             "run (shorten --t-final)")
    else:
        check_simulation(design, scenario.t_final, COPIES_PER_SIMULATION, with_states=1)
    if mc_runs:
        check_monte_carlo(design, int(mc_runs), scenario.t_final, threads * processes)
    # a streamed run is long: compiling its loop costs less than the virtual machine's ~20x slower steps
    single = ("compiled" if store is not None and store.streamed else "vm") if backend == "auto" else backend
    step = validation_step(design, certificate, scenario=scenario, backend=single, store=store)
    base = run_baselines(design, scenario, backend=single, progress=progress, store=store)
    cc = None
    if crosscheck:
        from .crosscheck import crosscheck as cvodes_crosscheck

        cc = cvodes_crosscheck(design, step.trajectory, closed_loop=True, reference=scenario.reference)
    mc = None
    if mc_runs:
        from .monte_carlo import monte_carlo

        mc = monte_carlo(design, int(mc_runs), t_final=scenario.t_final, seed=scenario.seed, threads=threads,
                         backend="compiled" if backend == "auto" else backend, processes=processes,
                         progress=progress, client=client)
    return SimulationReport(design=design, scenario=scenario, step=step, baselines=base, crosscheck=cc,
                            monte_carlo=mc)


def method_label(kind: str) -> str:
    """The demo's label of a predictor kind: its registry label, with "(oracle baseline)" for an oracle.

    Parameters
    ----------
    kind : str
        A registered predictor kind.

    Returns
    -------
    str

    Examples
    --------
    >>> method_label("rollout"), method_label("true_model")
    ('NN rollout', 'true model (oracle baseline)')
    """
    k = predictor_kind(kind)
    return k.label + (" (oracle baseline)" if k.oracle else "")


@dataclass(frozen=True)
class MethodComparison:
    """Every registered baseline predictor kind and the tuned LQR + Smith baseline on one scenario (``ncskit demo``).

    Parameters
    ----------
    baselines : BaselineRun
        The runs, labelled with each kind's registry label.
    kinds : tuple of str
        The predictor kind of each run, in table order.
    lqr : Trajectory, optional
        The tuned LQR + Smith baseline (``lqr_baseline.simulate_lqr_smith``) on the same scenario, the last row;
        None for a plant it is not written for (not second-order).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> comparison = method_comparison(pendulum_design().with_(scenario={"t_final": 0.2}))
    >>> comparison.kinds[0], list(comparison.runs())[-2:]
    ('rollout', ['true model (oracle baseline)', 'tuned LQR + Smith predictor'])
    """

    baselines: BaselineRun
    kinds: tuple
    lqr: Trajectory | None = None

    def runs(self) -> dict:
        """The trajectories by the demo's labels (``method_label``), in table order.

        Returns
        -------
        dict
            Label -> Trajectory.
        """
        runs = {method_label(kind): self.baselines.trajectories[predictor_kind(kind).label] for kind in self.kinds}
        return runs | ({LQR_LABEL: self.lqr} if self.lqr is not None else {})

    def table(self) -> str:
        """The steady-state errors, the largest input and the wall time of each run.

        Returns
        -------
        str
        """
        after = self.baselines.after
        header = f"{'method':32s} {'max|e|':>10s} {'RMS e':>10s} {'max obs err':>12s} {'max|u|':>8s} {'wall [s]':>9s}"
        lines = [f"steady state (t >= {after:g} s), e = y - y_d(t-T):", header, "-" * len(header)]
        rows = [(method_label(kind), self.baselines.metrics[predictor_kind(kind).label]) for kind in self.kinds]
        if self.lqr is not None:
            rows.append((LQR_LABEL, tracking_metrics(self.lqr, after)))
        for label, m in rows:
            lines.append(f"{label:32s} {m['max_tracking']:10.4g} {m['rms_tracking']:10.4g} "
                         f"{m['max_observer']:12.4g} {m['max_u']:8.3g} {m['wall_time']:9.2f}")
        return "\n".join(lines)

    def write(self, out) -> list:
        """Plot the runs into ``demo_tracking.png``.

        Parameters
        ----------
        out : OutputDir
            Where to write.

        Returns
        -------
        list of Path
        """
        from .plots import plot_comparison

        return plot_comparison(self.runs(), out, stem="demo_tracking")


def method_comparison(design, progress: bool = False) -> MethodComparison:
    """Run every registered baseline predictor kind and the tuned LQR + Smith baseline on the design's scenario.

    The steady-state window starts at min(10 s, half the horizon). The LQR + Smith baseline runs for a
    second-order plant only (``lqr_baseline``).

    Parameters
    ----------
    design : Design
    progress : bool
        A tqdm bar on stderr.

    Returns
    -------
    MethodComparison

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> comparison = method_comparison(pendulum_design().with_(scenario={"t_final": 0.2}))
    >>> comparison.table().splitlines()[0]
    'steady state (t >= 0.1 s), e = y - y_d(t-T):'
    """
    kinds = tuple(k.name for k in predictor_kinds() if k.baseline)
    run = run_baselines(design, labels=[predictor_kind(k).label for k in kinds],
                        after=min(10.0, design.scenario.t_final / 2), progress=progress)
    lqr = simulate_lqr_smith(design, run.scenario) if design.n == 2 else None
    return MethodComparison(baselines=run, kinds=kinds, lqr=lqr)
