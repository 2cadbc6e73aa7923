"""Designs round-trip through TOML, hashes are stable, shipped examples match the code."""
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ncskit.design import (
    BENCHMARK_DESIGNS,
    Design,
    load_design,
    register_plant,
    save_design,
)
from ncskit.simulation.networked import simulate, tracking_metrics

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", sorted(BENCHMARK_DESIGNS))
def test_examples_are_the_shipped_designs(name):
    shipped = load_design(EXAMPLES / f"{name}.toml")
    assert shipped.hash == BENCHMARK_DESIGNS[name]().hash
    assert shipped.to_dict() == BENCHMARK_DESIGNS[name]().to_dict()


@pytest.mark.parametrize("name", sorted(BENCHMARK_DESIGNS))
def test_round_trip(name, tmp_path):
    d = BENCHMARK_DESIGNS[name]()
    path = save_design(d, tmp_path / "d.toml")
    again = load_design(path)
    assert again == d and again.hash == d.hash
    with pytest.raises(FileExistsError):
        save_design(d, path)
    save_design(d.with_(timing={"T": 0.03}), path, overwrite=True)
    assert load_design(path).timing.T == 0.03


def test_hash_changes_with_any_setting(pendulum):
    seen = {pendulum.hash}
    for change in [{"timing": {"T": 0.04}}, {"controller": {"k": 11.0}}, {"adaptation": {"gamma": 1e4}},
                   {"plant": {"params": {"m": 0.11}}}, {"basis": {"widths": [0.3, 0.7]}}]:
        h = pendulum.with_(**change).hash
        assert h not in seen
        seen.add(h)


def test_settings_are_frozen(pendulum):
    with pytest.raises(AttributeError):
        pendulum.timing.T = 0.1


def test_user_defined_plant_in_a_few_lines():
    @register_plant("test_damped_pendulum", defaults={"c": 0.5, "g_d": 2.0})
    def damped(p):
        return dict(f=lambda x: -p["c"] * x[1] - ca.sin(x[0]), g=lambda x: 1.0 + 0.2 * ca.cos(x[0]),
                    g_d=lambda x: p["g_d"] + 0 * x[0], g_sign=1, g0=0.8)

    data = BENCHMARK_DESIGNS["pendulum"]().to_dict()
    data["plant"] = {**data["plant"], "name": "test_damped_pendulum", "params": {"c": 0.3}}
    d = Design.from_dict(data)
    assert d.plant.params == {"c": 0.3, "g_d": 2.0}
    tr = simulate(d.with_(predictor={"kind": "true_model"}), t_final=3.0)
    assert np.all(np.isfinite(tr.x))
    assert tracking_metrics(tr, after=1.5)["max_tracking"] < 0.05
