"""The evaluation engine: the same results, in input order, whether tasks run here, in local workers or on Dask;
the Monte Carlo on a real distributed.LocalCluster equals the local one run for run, bit for bit."""
import os

import numpy as np
import pytest

from ncskit.simulation.engine import Engine, task_seeds
from ncskit.simulation.monte_carlo import monte_carlo


def _draw(shared, item, seed):
    """A task that depends on a shared object, its item and its own seed (and says where it ran)."""
    return shared["scale"] * item + np.random.default_rng(seed).standard_normal(3), os.getpid()


def _fails(item):
    if item == 2:
        raise ArithmeticError(f"task {item} fails")
    return item


def _values(results):
    return np.array([r[0] for r in results])


def test_local_engines_agree_in_input_order():
    items = list(range(7))
    shared = {"scale": 10.0}
    here = Engine().map(_draw, items, shared=shared, seed=3, progress=False)
    forked = Engine(workers=2).map(_draw, items, shared=shared, seed=3, progress=False)
    threads = Engine(workers=3, threads=True).map(_draw, items, shared=shared, seed=3, progress=False)
    assert np.array_equal(_values(here), _values(forked)) and np.array_equal(_values(here), _values(threads))
    assert {pid for _, pid in here} == {os.getpid()} and os.getpid() not in {pid for _, pid in forked}
    # result i belongs to item i, and each task has its own seed
    assert np.allclose(_values(here)[:, 0] - np.array([np.random.default_rng(s).standard_normal(3)[0]
                                                       for s in task_seeds(3, 7)]), 10.0 * np.arange(7))
    other = Engine().map(_draw, items, shared=shared, seed=4, progress=False)
    assert not np.array_equal(_values(here), _values(other))
    assert Engine(workers=2).map(abs, [], progress=False) == []


def test_engine_rejects_bad_workers_and_passes_task_errors_on():
    with pytest.raises(ValueError, match="workers = 0"):
        Engine(workers=0)
    with pytest.raises(ValueError, match="workers = 1.5"):
        Engine(workers=1.5)
    for engine in (Engine(), Engine(workers=2)):
        with pytest.raises(ArithmeticError, match="task 2 fails"):
            engine.map(_fails, range(4), progress=False)


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed", reason="distributed not installed (pip install 'ncskit[dask]')")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as c:
        yield c


def test_dask_engine_equals_the_local_one(client):
    items = list(range(9))
    shared = {"scale": -2.0}
    local = Engine().map(_draw, items, shared=shared, seed=11, progress=False)
    remote = Engine(client=client).map(_draw, items, shared=shared, seed=11, progress=False)
    assert np.array_equal(_values(local), _values(remote))
    assert os.getpid() not in {pid for _, pid in remote}
    assert "Dask cluster tcp://" in Engine(client=client).describe()
    with pytest.raises(ArithmeticError, match="task 2 fails"):
        Engine(client=client).map(_fails, range(4), progress=False)


def test_monte_carlo_on_a_local_cluster_equals_the_local_engine(design, client):
    """Runs shipped in tasks of 3 to two worker processes, each rebuilding the design from its TOML text and
    loading the batched loop: every envelope equals the local run's bit for bit."""
    kw = dict(t_final=0.5, seed=9, chunk=250, progress=False)
    local = monte_carlo(design, 7, batch=7, threads=1, **kw)
    remote = monte_carlo(design, 7, batch=3, threads=2, client=client, **kw)
    for name in local.envelopes:
        assert np.array_equal(local.envelopes[name], remote.envelopes[name], equal_nan=True), name
    assert np.array_equal(local.x0, remote.x0) and np.array_equal(local.seeds, remote.seeds)
    assert np.array_equal(local.diverged, remote.diverged) and not local.diverged.any()


def test_simulate_command_runs_its_monte_carlo_on_a_scheduler(client, tmp_path, capsys):
    from ncskit.cli import main
    from ncskit.design import load_design
    from ncskit.simulation import named_scenario

    address = client.scheduler.address
    assert main(["simulate", "examples/pendulum.toml", "--scheduler", address, "--out", str(tmp_path)]) == 2
    assert "add --mc N" in capsys.readouterr().err
    out = tmp_path / "out"
    assert main(["simulate", "examples/pendulum.toml", "--t-final", "0.5", "--mc", "3", "--scheduler", address,
                 "--out", str(out)]) == 0
    design = load_design("examples/pendulum.toml")
    seed = named_scenario(design, "default", 0.5, None).seed
    local = monte_carlo(design, 3, t_final=0.5, seed=seed, progress=False)
    data = np.load(out / "trajectories.npz")
    assert np.array_equal(data["mc/tracking"], local.envelopes["tracking"], equal_nan=True)


def test_forked_workers_after_threads_in_the_parent(design):
    """The parent's thread pool (threads=2) is not reused by forked workers, which would wait on threads they lack."""
    kw = dict(t_final=0.2, chunk=100, threads=2, batch=2, progress=False)
    a = monte_carlo(design, 4, **kw)
    b = monte_carlo(design, 4, processes=2, **kw)
    for name in a.envelopes:
        assert np.array_equal(a.envelopes[name], b.envelopes[name], equal_nan=True), name
