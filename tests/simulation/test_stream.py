"""Runs streamed to disk: the same numbers as a run held in memory, in bounded memory, files cleaned up."""
from __future__ import annotations

import contextlib
import io
import os
import stat

import numpy as np
import pytest

from ncskit.design import pendulum_design
from ncskit.design.budget import (DEFAULT_MAX_MEMORY, check_disk, check_stream, should_stream, simulation_estimate,
                                  stream_estimate)
from ncskit.simulation import DiskStore, simulate
from ncskit.simulation import networked

FIELDS = ("x", "xi_hat", "x_p", "u", "u_applied", "y_m", "y_tilde", "W_norm", "x_delayed_ref")


def _lyapunov(xi, ctrl):
    """A function of the delayed plant state and the controller state, as a certificate's V is."""
    return np.einsum("ki,ki->k", xi - ctrl[:, : xi.shape[1]], xi - ctrl[:, : xi.shape[1]]) + ctrl[:, -1] ** 2


@pytest.mark.parametrize("backend", ["vm", "compiled"])
def test_streamed_run_equals_the_held_run(tmp_path, monkeypatch, backend):
    d = pendulum_design()
    monkeypatch.setattr(networked, "STREAM_CHUNK", 2000)  # 3.5 chunks of 2000 samples in 7000
    held = simulate(d, t_final=7.0, backend=backend, return_states=True)
    with DiskStore(tmp_path) as store:
        streamed = simulate(d, t_final=7.0, backend=backend, store=store, lyapunov=_lyapunov)
        for name in FIELDS:
            a, b = getattr(held, name), getattr(streamed, name)
            assert isinstance(b, np.memmap) and not b.flags.writeable, name
            assert np.array_equal(a, b), name
        m = held.m_sc
        rows = np.maximum(np.arange(held.t.size) - m, 0)
        assert np.array_equal(streamed.V, _lyapunov(held.x[rows], held.ctrl))
        assert np.array_equal(streamed.V[m:], _lyapunov(held.xi[m:], held.ctrl[m:]))
        assert streamed.ctrl is None


def test_streamed_run_keeps_no_states(tmp_path):
    with DiskStore(tmp_path) as store:
        with pytest.raises(ValueError, match="return_states: a streamed run keeps no loop states"):
            simulate(pendulum_design(), t_final=0.1, store=store, return_states=True)


def test_disk_store_is_private_and_removed(tmp_path):
    store = DiskStore(tmp_path)
    assert store.directory.parent == tmp_path and store.directory.name.startswith(".ncskit-stream-")
    assert stat.S_IMODE(os.stat(store.directory).st_mode) == 0o700
    a = store.empty("design/x", (5, 2))
    a[:] = np.arange(10.0).reshape(5, 2)
    b = store.done(a)
    assert str(b.filename).startswith(str(store.directory)) and np.array_equal(b, np.arange(10.0).reshape(5, 2))
    store.close()
    assert not store.directory.exists() and list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="closed"):
        store.empty("x", (1,))
    with pytest.raises(ValueError, match="not an existing directory"):
        DiskStore(tmp_path / "nope")


def test_budget_streams_long_runs_in_bounded_memory(tmp_path):
    d = pendulum_design()
    assert not should_stream(d, 20.0, 6, 1) and should_stream(d, 600.0, 6, 1)
    # 600 s held needs more than the budget; streamed, a small part of it, and a 10x longer run 10x less than held
    assert simulation_estimate(d, 600.0, 6, 1).memory > DEFAULT_MAX_MEMORY > 5 * stream_estimate(d, 600.0, 6, 1).memory
    assert stream_estimate(d, 6000.0, 6, 1).memory < simulation_estimate(d, 6000.0, 6, 1).memory / 10
    check_stream(d, 600.0, 6, 1)
    with pytest.raises(ValueError, match=r"t_final = 6000 s .* streamed to disk.*--max-memory"):
        check_stream(d, 6000.0, 6, 1)
    assert check_disk(d, 600.0, 6, tmp_path) > 2**28
    with pytest.raises(ValueError, match=r"t_final = 1e\+09 s: the streamed runs need about .* on disk"):
        check_disk(d, 1e9, 6, tmp_path)


def test_cli_streams_a_long_run(tmp_path):
    """A run over a quarter of the memory budget is streamed: same npz as the held run, no scratch left."""
    from ncskit.cli import main
    from ncskit.simulation import named_scenario, simulate_scenario

    out = tmp_path / "out"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = main(["simulate", "examples/pendulum.toml", "--t-final", "5", "--max-memory", "80M",
                       "--backend", "vm", "--out", str(out)])
    text = printed.getvalue()
    assert status == 0 and "streaming: 6 runs of 5000 samples go to disk" in text, text
    assert not [p for p in out.iterdir() if p.name.startswith(".ncskit-stream-")]
    assert "ncskit-stream" not in (out / ".ncskit-manifest").read_text()
    from ncskit.design import load_design

    d = load_design("examples/pendulum.toml")
    held = simulate_scenario(d, named_scenario(d, "default", 5.0, None))
    with np.load(out / "trajectories.npz") as z:
        assert np.array_equal(z["design/x"], held.x) and np.array_equal(z["design/u"], held.u)
        assert z["design/V"].size == held.t.size - held.m_sc
    assert "lyapunov" in text and "no violation" in text


def test_streamed_time_stamped_run_equals_the_held_run(tmp_path, monkeypatch):
    """A design with a [network] table: the network's rows are cut into the same chunks as the reference."""
    d = pendulum_design().with_(network={"T_sc_max": 0.06, "sc_loss": 0.1, "ca_loss": 0.1})
    monkeypatch.setattr(networked, "STREAM_CHUNK", 2000)
    held = simulate(d, t_final=5.0)
    with DiskStore(tmp_path) as store:
        streamed = simulate(d, t_final=5.0, store=store)
        assert held.network is not None and np.array_equal(held.network.rows(), streamed.network.rows())
        for name in FIELDS:
            assert np.array_equal(getattr(held, name), getattr(streamed, name)), name
