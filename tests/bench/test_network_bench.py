"""bench/network.py: the grid's designs and the doubling-loss interpolation (no long runs)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import network as bench  # noqa: E402

from ncskit.design import load_design  # noqa: E402


def test_the_grid_design_has_the_loss_and_the_jitter_on_both_channels():
    design = load_design(ROOT / "examples" / "pendulum.toml")
    net = bench.network_design(design, "gilbert_elliott", 0.2, 0.2, 4.0).network
    assert (net.T_sc_max, net.T_ca_max) == pytest.approx((0.06, 0.06))
    assert (net.sc_loss, net.ca_loss, net.loss_model, net.burst) == (0.2, 0.2, "gilbert_elliott", 4.0)
    assert bench.network_design(design, "bernoulli", 0.0, 0.0, 4.0).network.bound_samples(design.timing) == (50, 50)


def test_the_doubling_loss_is_interpolated_between_grid_points():
    assert bench.doubling_loss([(0.0, 1.0), (0.2, 1.5), (0.4, 2.5)]) == pytest.approx(0.3)
    assert bench.doubling_loss([(0.0, 1.0), (0.3, 1.9)]) is None
    assert bench.doubling_loss([(0.1, 2.2), (0.0, 1.0)]) == pytest.approx(0.1 * 1.0 / 1.2)
