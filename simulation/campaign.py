"""A campaign: the Monte Carlo of every design under every condition, as one tidy table.

``campaign(designs, conditions, runs)`` runs ``monte_carlo`` for each pair (design, condition) of
the grid, all through one ``Engine`` (this process, local workers or a Dask cluster), and returns
one row per run: the design, the condition, the run's initial state and seed, its divergence and
the maxima of its three certified errors over the whole horizon and over the ultimate window
(``t >= t_ultimate``). A tqdm bar counts the cells of the grid. The table writes itself as CSV, or
as Parquet when pyarrow is installed and the file name ends in ``.parquet``; ``to_pandas`` gives a
DataFrame when pandas is installed.

A ``Condition`` changes the disturbance amplitude, the radius of the initial ball, the network delay T
(a design with another T; the delay in samples m = T / h must stay an integer) and the network itself (a
``[network]`` table: delay bounds and packet loss, each run drawing its own realisation). Every cell uses the same ``seed``, so the
designs and conditions meet the same random draws (common random numbers).
"""
from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ncskit.verification.certificate import ERROR_RADII

from .engine import Engine
from .monte_carlo import monte_carlo
from .scenario import Disturbance

__all__ = ["Condition", "Campaign", "campaign", "CAMPAIGN_COLUMNS"]

CAMPAIGN_COLUMNS = ("design", "design_hash", "condition", "T", "d_amplitude", "x0_radius", "network", "run", "seed",
                    "x0",
                    "diverged", *(f"max_{name}" for name in ERROR_RADII),
                    *(f"ultimate_{name}" for name in ERROR_RADII))
"""Columns of a campaign's table, in order (``x0`` is the run's initial plant state, as text)."""


@dataclass(frozen=True)
class Condition:
    """One condition of a campaign: what it changes in a design's Monte Carlo (None: the design's own).

    Parameters
    ----------
    name : str
        Label in the table.
    d_amplitude : float, optional
        Amplitude of the random band-limited disturbance (at most the design's b_d).
    x0_radius : float, optional
        Radius of the initial ball around the design's x0.
    T : float, optional
        Network delay in seconds (the design with ``timing.T = T``).
    network : dict, optional
        A ``[network]`` table (delay bounds, loss rates and model, ``design.NetworkSettings``): the design with
        ``network = network``, whose runs each draw their own realisation (empirical, as docs/theory.md §13 says).

    Raises
    ------
    ValueError
        When a value is negative or not finite.

    Examples
    --------
    >>> Condition("slow network", T=0.1).T
    0.1
    """

    name: str
    d_amplitude: float | None = None
    x0_radius: float | None = None
    T: float | None = None
    network: dict | None = None

    def __post_init__(self):
        for field in ("d_amplitude", "x0_radius", "T"):
            value = getattr(self, field)
            if value is not None and (not math.isfinite(value) or value < 0):
                raise ValueError(f"Condition {self.name!r}: {field} = {value!r} must be finite and >= 0")
        if self.network is not None and not isinstance(self.network, dict):
            raise ValueError(f"Condition {self.name!r}: network = {self.network!r} must be a [network] table (a dict)")

    def apply(self, design):
        """The design under this condition (a new delay T, a network, or the design itself).

        Parameters
        ----------
        design : Design

        Returns
        -------
        Design

        Examples
        --------
        >>> from ncskit.design import pendulum_design
        >>> Condition("T 20 ms", T=0.02).apply(pendulum_design()).timing.T
        0.02
        >>> Condition("lossy", network={"sc_loss": 0.1}).apply(pendulum_design()).network.sc_loss
        0.1
        """
        if self.T is not None:
            design = design.with_(timing={"T": self.T})
        return design if self.network is None else design.with_(network=dict(self.network))


@dataclass(frozen=True)
class Campaign:
    """A campaign's table: one row per (design, condition, run), columns ``CAMPAIGN_COLUMNS``.

    Parameters
    ----------
    rows : tuple of dict
        The rows.
    wall_time : float
        Seconds the campaign took.
    engine : str
        Where it ran (``Engine.describe``).

    Examples
    --------
    >>> Campaign(({"design": "a", "run": 0},), 0.1, "this process").column("design")
    ['a']
    """

    rows: tuple
    wall_time: float
    engine: str

    def column(self, name: str) -> list:
        """One column, in row order.

        Parameters
        ----------
        name : str

        Returns
        -------
        list
        """
        return [row[name] for row in self.rows]

    def to_pandas(self):
        """The table as a pandas DataFrame.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            When pandas is not installed.
        """
        import pandas as pd

        return pd.DataFrame(list(self.rows), columns=list(CAMPAIGN_COLUMNS))

    def write(self, path, overwrite: bool = False) -> Path:
        """Write the table: Parquet for a ``.parquet`` name (needs pyarrow), CSV otherwise.

        Parameters
        ----------
        path : str or Path
        overwrite : bool
            Replace an existing file.

        Returns
        -------
        Path

        Raises
        ------
        ValueError
            When the file exists and ``overwrite`` is false, or Parquet is asked for without pyarrow.

        Examples
        --------
        >>> import tempfile
        >>> c = Campaign(({k: 0 for k in CAMPAIGN_COLUMNS},), 0.0, "this process")
        >>> c.write(Path(tempfile.mkdtemp()) / "grid.csv").read_text().splitlines()[0].split(",")[:3]
        ['design', 'design_hash', 'condition']
        """
        path = Path(path)
        if path.exists() and not overwrite:
            raise ValueError(f"campaign table {str(path)!r}: the file exists (pass overwrite=True to replace it)")
        if path.suffix == ".parquet":
            try:
                import pyarrow as pa
                import pyarrow.parquet as pq
            except ImportError:
                raise ValueError(f"campaign table {str(path)!r}: Parquet needs pyarrow (pip install pyarrow); "
                                 f"use a .csv name") from None
            pq.write_table(pa.Table.from_pylist(list(self.rows)), path)
            return path
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(CAMPAIGN_COLUMNS))
            writer.writeheader()
            writer.writerows(self.rows)
        return path


def campaign(designs, conditions, runs: int, engine: Engine | None = None, t_final: float | None = None,
             seed: int = 0, t_ultimate: float | None = None, progress: bool = True, **mc_options) -> Campaign:
    """The Monte Carlo of every design under every condition, as one table.

    Parameters
    ----------
    designs : dict or sequence
        Label -> Design, or Designs (labelled by the first 12 characters of their hash).
    conditions : sequence of Condition
    runs : int
        Runs per cell (design, condition).
    engine : Engine, optional
        Where every cell's tasks run (default this process).
    t_final : float, optional
        Horizon (default each design's scenario horizon).
    seed : int
        The seed of every cell (common random numbers).
    t_ultimate : float, optional
        Start of the window of the ``ultimate_*`` columns (default half the horizon).
    progress : bool
        tqdm bar over the cells.
    **mc_options
        Passed to ``monte_carlo`` (``batch``, ``threads``, ``backend``, ``chunk``, ``stride``).

    Returns
    -------
    Campaign

    Raises
    ------
    ValueError
        When there is no design or no condition, two labels repeat, or a condition does not fit a design.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> grid = campaign({"shipped": pendulum_design()}, [Condition("calm", d_amplitude=0.0)], 2, t_final=0.1,
    ...                 backend="vm", progress=False)
    >>> len(grid.rows), grid.rows[0]["condition"], grid.rows[0]["diverged"]
    (2, 'calm', False)
    """
    if isinstance(designs, dict):
        labelled = list(designs.items())
    else:
        labelled = [(d.hash[:12], d) for d in designs]
    conditions = list(conditions)
    if not labelled or not conditions:
        raise ValueError(f"campaign: need at least one design and one condition (got {len(labelled)} designs, "
                         f"{len(conditions)} conditions)")
    for what, names in (("design", [k for k, _ in labelled]), ("condition", [c.name for c in conditions])):
        if len(set(names)) != len(names):
            raise ValueError(f"campaign: {what} labels repeat: {names}")
    engine = Engine(progress=False) if engine is None else engine
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(labelled) * len(conditions), desc=f"campaign ({engine.describe()})", unit="cell",
                   file=sys.stderr)
    rows = []
    wall = 0.0
    try:
        for label, base in labelled:
            for cond in conditions:
                design = cond.apply(base)
                amplitude = design.plant.b_d if cond.d_amplitude is None else cond.d_amplitude
                mc = monte_carlo(design, runs, t_final=t_final, seed=seed, disturbance=Disturbance(
                    "random", amplitude, 5.0), x0_radius=cond.x0_radius, engine=engine, progress=False,
                    **mc_options)
                wall += mc.wall_time
                rows += _rows(label, cond, design, mc, amplitude, t_ultimate)
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return Campaign(rows=tuple(rows), wall_time=wall, engine=engine.describe())


def _rows(label, cond, design, mc, amplitude, t_ultimate):
    t_u = mc.t.size * mc.stride * mc.h / 2 if t_ultimate is None else t_ultimate
    late = mc.t >= t_u
    radius = design.scenario.initial_radius if cond.x0_radius is None else cond.x0_radius
    # the [network] table as one cell ("" for constant delays without loss)
    network = "" if design.network is None else json.dumps(design.network.to_dict(), sort_keys=True)
    out = []
    with np.errstate(all="ignore"):
        for r in range(mc.runs):
            row = {"design": label, "design_hash": design.hash, "condition": cond.name, "T": design.timing.T,
                   "d_amplitude": float(amplitude), "x0_radius": float(radius), "network": network,
                   "run": r, "seed": int(mc.seeds[r]),
                   "x0": " ".join(repr(float(v)) for v in mc.x0[r]), "diverged": bool(mc.diverged[r])}
            row.update({f"max_{name}": _nanmax(mc.envelopes[name][r]) for name in ERROR_RADII})
            row.update({f"ultimate_{name}": _nanmax(mc.envelopes[name][r][late]) for name in ERROR_RADII})
            out.append(row)
    return out


def _nanmax(values: np.ndarray) -> float:
    """Maximum ignoring NaN (an undefined error); NaN when no value is defined."""
    ok = values[~np.isnan(values)]
    return float(ok.max()) if ok.size else float("nan")
