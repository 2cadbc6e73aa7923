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
    mtime = libs[0].stat().st_mtime_ns
    compile_function(f, "abc", tmp_path)
    assert libs[0].stat().st_mtime_ns == mtime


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


def test_compiled_padding_of_the_last_chunk(design):
    """N = 1500 with 1000-sample chunks: the padded tail must not change any reported sample."""
    from ncskit.design import initial_loop_state, loop_rollout
    from ncskit.simulation.compiled import compiled_rollout

    N = 1500
    t = np.arange(N) * design.timing.h
    R, D = design.reference.vector(t, design.n), design.scenario.disturbance_samples(t)[None, :]
    s0 = initial_loop_state(design)
    S_vm, G_vm = loop_rollout(design, N)(s0, R, D)
    S_c, G_c = compiled_rollout(design, N, chunk=1000, with_states=False)(s0, R, D)
    assert S_c is None and G_c.shape == G_vm.shape
    assert np.allclose(G_c, G_vm, atol=1e-10, rtol=0)
