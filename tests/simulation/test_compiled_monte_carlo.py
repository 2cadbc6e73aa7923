"""Compiled C rollout equals the CasADi VM; Monte Carlo is reproducible and parallel-invariant."""
import numpy as np
import pytest

from ncskit.simulation.compiled import compile_function
from ncskit.simulation.monte_carlo import monte_carlo, validate_monte_carlo
from ncskit.simulation.networked import simulate


def test_compile_cache(tmp_path):
    import casadi as ca

    x = ca.SX.sym("x")
    f = ca.Function("ncs_test_sq", [x], [x * x + 1])
    g = compile_function(f, "abc", tmp_path)
    assert float(g(3.0)) == 10.0
    libs = list(tmp_path.glob("abc-ncs_test_sq-*.so"))
    assert len(libs) == 1
    inode = libs[0].stat().st_ino
    compile_function(f, "abc", tmp_path)
    assert libs[0].stat().st_ino == inode  # loaded from the cache, not rebuilt (a rebuild renames a new file in)


def test_compiled_equals_vm(design):
    a = simulate(design, 1.0)
    b = simulate(design, 1.0, backend="compiled")
    assert np.allclose(a.x, b.x, atol=1e-12, rtol=0) and np.allclose(a.u, b.u, atol=1e-10, rtol=0)


def test_monte_carlo_reproducible_threads_and_validation(design, make_certificate):
    kw = dict(t_final=1.0, seed=5, batch=3, chunk=1000, progress=False)
    a = monte_carlo(design, 5, threads=2, **kw)
    b = monte_carlo(design, 5, threads=1, **kw)
    for name in a.envelopes:
        assert np.array_equal(a.envelopes[name], b.envelopes[name], equal_nan=True)
    assert np.array_equal(a.x0, b.x0) and not np.any(a.diverged)
    assert np.all(np.linalg.norm(a.x0 - design.x0, axis=1) <= design.scenario.initial_radius + 1e-15)
    p = monte_carlo(design, 5, threads=1, processes=2, **kw)  # forked workers: the same ensemble run for run
    for name in a.envelopes:
        assert np.array_equal(a.envelopes[name], p.envelopes[name], equal_nan=True)
    assert np.array_equal(a.x0, p.x0) and np.array_equal(a.seeds, p.seeds) and np.array_equal(a.diverged, p.diverged)
    with pytest.raises(ValueError, match="processes"):
        monte_carlo(design, 5, processes=0, **kw)
    c = monte_carlo(design, 5, threads=2, **{**kw, "seed": 6})
    assert not np.array_equal(c.x0, a.x0)
    # first run equals a single simulate with the same initial state and disturbance
    from ncskit.simulation.scenario import Disturbance

    d = Disturbance(**a.disturbance).samples(np.arange(1000) * design.timing.h, int(a.seeds[0]))
    tr = simulate(design, 1.0, x0=a.x0[0], disturbance=d)
    env = np.max(tr.tracking_norm.reshape(-1, a.stride), axis=1)
    assert np.allclose(env, a.envelopes["tracking"][0], atol=1e-12)
    tail = {k: np.nanmax(a.envelopes[k][:, a.t >= 0.5]) for k in a.envelopes}
    whole = {k: np.nanmax(a.envelopes[k]) for k in a.envelopes}
    ok = validate_monte_carlo(a, make_certificate({k: 2 * v for k, v in whole.items()}))
    for k, r in ok.items():
        assert r.runs_violating == 0 and r.conservatism == pytest.approx(2 * whole[k] / tail[k])
    floor = np.nanmin(a.envelopes["tracking"][:, a.t >= 0.5])  # every run is outside this at the end
    bad = validate_monte_carlo(a, make_certificate({**{k: 2 * v for k, v in whole.items()},
                                                    "tracking": 0.5 * floor}))
    assert bad["tracking"].runs_violating == a.runs and "VIOLATED" in bad["tracking"].line()
    assert bad["observer"].runs_violating == 0


def test_compiled_loop_equals_the_mapaccum(design):
    """The C driver around CasADi's generated loop step computes what loop_step.mapaccum computes:
    for any N through ctypes (every state, or the final one), and as a CasADi external Function of
    K samples per call, also mapped over runs on two threads."""
    import casadi as ca

    from ncskit.design import initial_loop_state, loop_rollout
    from ncskit.simulation.compiled import compiled_rollout, loop_function, rollout_function

    N = 1500
    t = np.arange(N) * design.timing.h
    R, D = design.reference.vector(t, design.n), design.scenario.disturbance_profile().samples(t)[None, :]
    s0 = initial_loop_state(design)
    S_vm, G_vm = loop_rollout(design, N)(s0, R, D)
    S_all, G_all = compiled_rollout(design, N, with_states=True)(s0, R, D)
    S_fin, G_fin = compiled_rollout(design, N, with_states=False)(s0, R, D)
    assert S_all.shape == S_vm.shape and G_all.shape == G_vm.shape and S_fin.shape == (S_vm.shape[0], 1)
    assert np.allclose(G_all, G_vm, atol=1e-12, rtol=0) and np.allclose(S_all, S_vm, atol=1e-12, rtol=0)
    assert np.array_equal(S_fin[:, 0], S_all[:, -1]) and np.array_equal(G_fin, G_all)
    with pytest.raises(ValueError, match="state0 has"):
        compiled_rollout(design, N, with_states=False)(s0[:-1], R, D)

    K = 500
    ext, acc = loop_function(design, K), rollout_function(design, K, with_states=False)
    assert ext.size_in(1) == acc.size_in(1) and ext.size_out(0) == acc.size_out(0)
    s_e = s_a = ca.DM(s0)
    for k in range(0, N, K):
        s_e, g_e = ext(s_e, R[:, k:k + K], D[:, k:k + K])
        s_a, g_a = acc(s_a, R[:, k:k + K], D[:, k:k + K])
        assert np.allclose(g_e.full(), g_a.full(), atol=1e-12, rtol=0)
        assert np.allclose(g_e.full(), G_vm[:, k:k + K], atol=1e-12, rtol=0)
    s1 = initial_loop_state(design, x0=design.x0 + 0.01)
    both = ext.map(2, "thread", 2)(ca.horzcat(s0, s1), ca.repmat(R[:, :K], 1, 2), ca.repmat(D[:, :K], 1, 2))
    one = ext(s1, R[:, :K], D[:, :K])
    assert np.array_equal(both[1].full()[:, K:], one[1].full()) and np.array_equal(both[0].full()[:, 1], one[0].full()[:, 0])


def test_monte_carlo_counts_a_diverged_run_as_inf(design, monkeypatch, make_certificate):
    """A run whose state turns non-finite is flagged, its envelopes are inf wherever the error is defined
    (never NaN, which the window maxima would skip), and validation reports it as a violation."""
    import ncskit.simulation.monte_carlo as mc_module

    real = mc_module.sample_initial_states

    def with_a_nan_run(design, runs, radius=None, seed=0):
        x0 = real(design, runs, radius, seed=seed)
        x0[1] = np.nan
        return x0

    monkeypatch.setattr(mc_module, "sample_initial_states", with_a_nan_run)
    a = monte_carlo(design, 3, t_final=0.2, seed=1, batch=2, chunk=100, progress=False)
    assert list(a.diverged) == [False, True, False]
    m_windows = design.timing.m // a.stride
    for name in ("observer", "tracking"):
        assert np.all(np.isinf(a.envelopes[name][1, m_windows:])), name
        assert np.all(np.isfinite(a.envelopes[name][[0, 2], m_windows:])), name
    assert np.all(np.isinf(a.envelopes["prediction"][1, : a.envelopes["prediction"].shape[1] - m_windows]))
    res = validate_monte_carlo(a, make_certificate({"observer": 1.0, "prediction": 1.0, "tracking": 1.0}))
    assert res["tracking"].runs_violating >= 1 and res["tracking"].worst_ultimate_bound == np.inf


def test_trajectory_errors_of_a_diverged_run_are_inf(design):
    import dataclasses

    tr = simulate(design, 0.2)
    x = tr.x.copy()
    x[120:] = np.nan
    bad = dataclasses.replace(tr, x=x)
    m = design.timing.m
    assert np.all(np.isnan(bad.observer_error[:m])) and np.all(np.isinf(bad.observer_error[120 + m:]))
    assert np.all(np.isinf(bad.tracking_norm[120:])) and np.all(np.isfinite(bad.tracking_norm[:120]))
    assert np.all(np.isnan(bad.prediction_error[-m:])) and np.all(np.isinf(bad.prediction_error[120 - m:-m]))
    from ncskit.simulation.networked import tracking_metrics

    good, worse = tracking_metrics(tr, after=0.1), tracking_metrics(bad, after=0.1)
    assert all(np.isfinite(v) for v in good.values())
    for key in ("max_tracking", "rms_tracking", "max_tracking_norm", "max_observer", "max_prediction"):
        assert worse[key] == np.inf, key
    assert worse["max_u"] == good["max_u"]


def test_loop_function_rejects_bad_input(design):
    import casadi as ca

    from ncskit.simulation.compiled import loop_function

    with pytest.raises(ValueError, match="K = 0"):
        loop_function(design, 0)
    x = ca.SX.sym("x", 2)
    bad = ca.Function("bad", [x], [x])
    with pytest.raises(ValueError, match="cache key"):
        loop_function(design, 10, step=bad)
    with pytest.raises(ValueError, match="a loop step must map"):
        loop_function(design, 10, step=bad, key="bad")


def test_compile_cache_prunes_what_nobody_used(tmp_path):
    import os
    import time

    import casadi as ca

    from ncskit.simulation.compiled import prune_cache

    x = ca.SX.sym("x")
    used = compile_function(ca.Function("ncs_used", [x], [x + 1]), "abc", tmp_path)
    lib_used = next(tmp_path.glob("abc-ncs_used-*.so"))
    old = time.time() - 40 * 86400
    stale = [tmp_path / "zzz-old-000000000000.so", tmp_path / "zzz-old-000000000000.c",
             tmp_path / "zzz-old-000000000000.so8f3k2.part"]
    for p in stale:
        p.write_text("stale")
        os.utime(p, (old, old))
    others = [tmp_path / "notes.txt", tmp_path / "mine.c", tmp_path / "y.so.part"]  # not names ncskit writes
    for p in others:
        p.write_text("not ours")
        os.utime(p, (old, old))
    os.utime(lib_used, (old, old))
    compile_function(ca.Function("ncs_used", [x], [x + 1]), "abc", tmp_path)  # a load marks it used
    assert time.time() - lib_used.stat().st_mtime < 3600
    compile_function(ca.Function("ncs_new", [x], [x * 3]), "abc", tmp_path)  # a compile prunes
    assert not any(p.exists() for p in stale)
    assert lib_used.exists() and all(p.exists() for p in others) and float(used(2.0)) == 3.0
    assert prune_cache(0.0, tmp_path, keep=list(tmp_path.iterdir())) == []
    with pytest.raises(ValueError, match="max_age_days"):
        prune_cache(-1.0, tmp_path)
