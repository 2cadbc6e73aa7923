"""The peer benchmark (bench/peers.py): its numpy loop, the LQR peer's pieces, its tuning search and its output.

Short runs only. python-control is a test extra; the NMPC test skips without do-mpc (a bench extra).
"""
from __future__ import annotations

import doctest
import re
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("control")

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

from ncskit.design import load_design  # noqa: E402
from ncskit.simulation.networked import simulate, tracking_metrics  # noqa: E402

import peers  # noqa: E402
import peers_lqr  # noqa: E402
import peers_plant  # noqa: E402
from peers_lqr import SmithLQR, run_lqr, scalings, smith_model, tune  # noqa: E402
from peers_plant import Pendulum, Replay, check_against_ncskit, run_loop, steady_error  # noqa: E402

DESIGN_FILE = ROOT / "examples" / "pendulum.toml"


@pytest.fixture(scope="module")
def bench():
    return peers.bench_design(load_design(DESIGN_FILE), 2.0)


@pytest.fixture(scope="module")
def oracle_run(bench):
    """ncskit's true-model loop on the nominal plant: (design, trajectory)."""
    oracle = bench.with_(predictor={"kind": "true_model"})
    return oracle, simulate(oracle)


def test_numpy_loop_reproduces_ncskit_true_model_loop(oracle_run):
    diff = check_against_ncskit(*oracle_run)
    assert max(diff.values()) <= peers.CHECK_TOLERANCE


def test_numpy_loop_reproduces_ncskit_on_a_changed_plant(bench):
    case = next(c for c in peers.CASES if c.name == "m0.25_l0.3")
    oracle = peers.case_design(bench, case).with_(predictor={"kind": "true_model"})
    diff = check_against_ncskit(oracle, simulate(oracle))
    assert max(diff.values()) <= peers.CHECK_TOLERANCE


def test_loop_check_detects_another_plant(oracle_run):
    oracle, traj = oracle_run
    other = oracle.with_(plant={"params": {**oracle.plant.params, "m": 0.11}})
    assert check_against_ncskit(other, traj)["state"] > 1e-6


def test_delay_lines_are_shift_registers_of_m_samples():
    plant = Pendulum.batch({"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5}, [{}])
    u = np.linspace(0.0, 0.9, 10)
    run = run_loop(plant, Replay(u), h=0.001, m=3, x0=[0.02, 0.0], disturbance=np.zeros(10))
    assert run.u_applied[:, 0].tolist() == [0.0, 0.0, 0.0] + u[:7].tolist()
    assert run.y_m[:, 0].tolist() == [0.02] * 3 + run.x[:7, 0, 0].tolist()


def test_prediction_is_the_linear_model_stepped_over_the_stored_inputs(bench):
    sm = smith_model(bench, 0.01)  # m = 10
    rng = np.random.default_rng(1)
    ctl = SmithLQR(sm, np.zeros((2, 2)), np.zeros((3, 40)), [0.01, -0.02])
    for k in range(25):
        ctl.step(k, rng.normal(size=2) * 0.01)
    k = 25
    z = ctl.observer.z.copy()
    for u in ctl.observer.stored(k):
        z = sm.Az @ z + np.outer(sm.Bz, u)
    assert np.allclose(ctl.observer.predict(k), z, rtol=1e-12, atol=1e-14)
    eig = np.sort(np.linalg.eigvals(sm.Az - np.outer(sm.L, [1.0, 0.0, 0.0])).real)
    assert np.allclose(eig, np.sort(np.exp(np.array([-200.0, -240.0, -280.0]) * 0.001)))


def test_tuning_returns_the_worst_case_minimiser_over_the_scaled_nominal_plants(bench):
    tuning = tune(bench, 0.05, 0.2, t_final=2.0, after=1.0, stages=(2,))
    assert len(tuning.evaluated) == 4
    assert tuning.objective == min(row[2] for row in tuning.evaluated)
    # re-evaluated independently: the worst over the nine scalings of f and g
    run, _ = run_lqr(bench, smith_model(bench, 0.05), tuning.K[None, :], scalings(0.2), 2.0)
    ref = bench.reference.vector(run.t - 0.05, 2)[0]
    assert np.isclose(steady_error(run.t, run.x[:, 0, :], ref, 1.0).max(), tuning.objective, rtol=1e-12)


def test_steady_error_is_the_simulation_layers_max_tracking(oracle_run):
    traj = oracle_run[1]
    e = steady_error(traj.t, traj.x[:, 0], traj.x_delayed_ref[:, 0], 1.0)
    assert float(e) == tracking_metrics(traj, after=1.0)["max_tracking"]


@pytest.mark.slow  # four ncskit loops are built (about 1.5 s each)
def test_quick_bench_prints_every_line(capsys):
    out = peers.run(["--quick", "--design", str(DESIGN_FILE)])
    text = capsys.readouterr().out
    num = r"([0-9.eE+-]+|inf)"
    rows = re.findall(rf"^PEER case=(\S+) ncskit={num} lqr={num} lqr_robust={num} nmpc=(\S+)$", text, re.M)
    assert [r[0] for r in rows] == list(peers.QUICK_CASES)
    assert all(r[4] == "-" for r in rows)
    for key in ("PEER_RATIO_NOMINAL", "PEER_RATIO_FAMILY", "PEER_WIDE_MAX"):
        assert re.search(rf"^{key} {num}$", text, re.M)
    assert len(re.findall(r"^PEER_TUNING lqr(_robust)? ", text, re.M)) == 2
    check = re.search(rf"^PEER_PLANT_CHECK case=nominal_T50 state={num} ", text, re.M)
    assert check and float(check.group(1)) <= peers.CHECK_TOLERANCE
    nominal = out["errors"]["nominal_T50"]
    # the tuned textbook design tracks the nominal plant to well under a milliradian
    assert nominal["lqr"] < 1e-3
    assert out["ratio_nominal"] == pytest.approx(nominal["ncskit"] / nominal["lqr_robust"])


@pytest.mark.parametrize("module", [peers_plant, peers_lqr], ids=lambda mod: mod.__name__)
def test_docstring_examples(module):
    assert doctest.testmod(module).failed == 0


def test_bad_design_file_is_one_line(tmp_path):
    with pytest.raises(SystemExit, match="--design .*missing.toml"):
        peers.run(["--quick", "--design", str(tmp_path / "missing.toml")])


def test_nmpc_tracks_the_nominal_plant(bench):
    pytest.importorskip("do_mpc", reason="do-mpc is a bench extra (pip install -e '.[bench]')")
    from peers_nmpc import run_nmpc

    res = run_nmpc(bench, 0.05, {}, 0.6, 0.4)
    assert res.solves == 60 and res.failures == 0
    assert res.error < 0.01
    assert 0 < res.ipopt_mean <= res.make_step_mean


def test_every_case_runs_at_its_own_delay_whatever_the_design_file_was_written_for():
    written = load_design(DESIGN_FILE).with_(timing={"T": 0.02}, predictor={"block": 20})  # 20 samples a block
    bench = peers.bench_design(written, 2.0)
    for case in peers.CASES:
        d = peers.case_design(bench, case)
        assert d.timing.T == pytest.approx(case.T, abs=1e-15)
        assert d.predictor.block == 20 and d.timing.M % d.predictor.block == 0
        assert {k: d.plant.params[k] for k in case.params} == case.params
    assert peers.with_delay(bench, 0.02) is bench
    with pytest.raises(ValueError, match="T = 0.0005"):
        peers.with_delay(bench, 0.0005)
