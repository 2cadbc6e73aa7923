"""A campaign over designs x conditions: one tidy row per run, each equal to that cell's own Monte Carlo."""
import csv

import numpy as np
import pytest

from ncskit.simulation.campaign import CAMPAIGN_COLUMNS, Condition, campaign
from ncskit.simulation.engine import Engine
from ncskit.simulation.monte_carlo import monte_carlo
from ncskit.simulation.scenario import Disturbance


def test_campaign_table_equals_each_cells_monte_carlo(design, tmp_path, capsys):
    designs = {"shipped": design, "slower observer": design.with_(adaptation={"gamma": 0.5 * design.adaptation.gamma})}
    conditions = [Condition("nominal"), Condition("calm, wide", d_amplitude=0.0, x0_radius=0.05),
                  Condition("T 40 ms", T=0.04)]
    kw = dict(t_final=0.4, seed=2, backend="vm", chunk=200)
    grid = campaign(designs, conditions, 3, engine=Engine(workers=2), progress=True, **kw)
    assert "campaign (2 local processes)" in capsys.readouterr().err  # the tqdm bar
    rows = grid.rows
    assert len(rows) == 2 * 3 * 3 and all(tuple(r) == CAMPAIGN_COLUMNS for r in rows)
    assert [r["condition"] for r in rows[:9:3]] == ["nominal", "calm, wide", "T 40 ms"]
    assert {r["T"] for r in rows if r["condition"] == "T 40 ms"} == {0.04}
    assert {r["d_amplitude"] for r in rows if r["condition"] == "nominal"} == {design.plant.b_d}
    # one cell recomputed alone: the same runs, the same maxima
    cell = [r for r in rows if r["design"] == "slower observer" and r["condition"] == "calm, wide"]
    mc = monte_carlo(designs["slower observer"], 3, disturbance=Disturbance("random", 0.0, 5.0), x0_radius=0.05,
                     progress=False, **kw)
    late = mc.t >= mc.t.size * mc.stride * mc.h / 2
    for r, row in enumerate(cell):
        assert row["seed"] == mc.seeds[r] and row["x0"] == " ".join(repr(float(v)) for v in mc.x0[r])
        assert np.linalg.norm(mc.x0[r] - design.x0) <= 0.05 + 1e-15
        assert row["max_tracking"] == np.nanmax(mc.envelopes["tracking"][r])
        assert row["ultimate_observer"] == np.nanmax(mc.envelopes["observer"][r][late])
    # a delay changes the run, a disturbance amplitude too
    by = {(r["design"], r["condition"], r["run"]): r for r in rows}
    assert by["shipped", "nominal", 0]["max_tracking"] != by["shipped", "T 40 ms", 0]["max_tracking"]
    assert by["shipped", "nominal", 0]["seed"] == by["shipped", "T 40 ms", 0]["seed"]  # common random numbers
    path = grid.write(tmp_path / "grid.csv")
    with path.open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == len(rows) and float(table[5]["max_tracking"]) == rows[5]["max_tracking"]
    with pytest.raises(ValueError, match="the file exists"):
        grid.write(path)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        with pytest.raises(ValueError, match="Parquet needs pyarrow"):
            grid.write(tmp_path / "grid.parquet")


def test_campaign_rejects_bad_grids(design):
    with pytest.raises(ValueError, match="at least one design and one condition"):
        campaign({"a": design}, [], 2)
    with pytest.raises(ValueError, match="condition labels repeat"):
        campaign([design], [Condition("x"), Condition("x", T=0.02)], 2)
    with pytest.raises(ValueError, match="x0_radius = -1"):
        Condition("bad", x0_radius=-1.0)


def test_campaign_over_network_conditions(design):
    """A [network] condition: on time it is the nominal cell run for run; lossy it differs and names its table."""
    on_time = {"T_sc_max": design.timing.sensor_delay, "T_ca_max": design.timing.actuator_delay}
    lossy = {"T_sc_max": design.timing.sensor_delay + 0.01, "sc_loss": 0.3, "ca_loss": 0.3}
    grid = campaign({"shipped": design}, [Condition("nominal"), Condition("on time", network=on_time),
                                          Condition("lossy", network=lossy)], 2, t_final=0.4, seed=3, backend="vm",
                    progress=False)
    by = {(r["condition"], r["run"]): r for r in grid.rows}
    for run in (0, 1):
        assert by["nominal", run]["network"] == "" and '"sc_loss": 0.3' in by["lossy", run]["network"]
        assert by["on time", run]["max_tracking"] == by["nominal", run]["max_tracking"]
        assert by["lossy", run]["seed"] == by["nominal", run]["seed"]  # common random numbers
    assert any(by["lossy", r]["max_observer"] != by["nominal", r]["max_observer"] for r in (0, 1))
    with pytest.raises(ValueError, match="network = 0.1 must be a \\[network\\] table"):
        Condition("bad", network=0.1)
