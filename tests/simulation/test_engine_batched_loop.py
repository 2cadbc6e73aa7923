"""The batched C loop (runs in lockstep, lane-wise vectors) equals the serial compiled loop bit for bit, run for run."""
import numpy as np
import pytest

from ncskit.design import initial_loop_state
from ncskit.simulation.compiled import BATCH_LANES, BatchedLoop, compiled_loop, lane_step_source


def test_batched_loop_equals_the_serial_loop_bit_for_bit(design):
    """B = lanes + 1 runs (a full group and one run with idle lanes), different states and disturbances,
    one of them diverging to NaN: every final state and every diagnostic equals the serial loop's."""
    lanes = BATCH_LANES
    B, N = lanes + 1, 600
    t = np.arange(N) * design.timing.h
    R = design.reference.vector(t, design.n)
    rng = np.random.default_rng(4)
    S0 = np.stack([initial_loop_state(design, design.x0 + 0.02 * rng.standard_normal(design.n)) for _ in range(B)])
    S0[2, 0] = np.nan  # a diverged run stays confined to its lane
    D = 0.5 * design.plant.b_d * rng.standard_normal((B, N))
    batched = BatchedLoop(design)
    final, diags = batched.run(S0, R, D)
    serial = compiled_loop(design)
    for j in range(B):
        s, g = serial.run(S0[j], R, D[j])
        assert np.array_equal(final[j], s[:, 0], equal_nan=True), j
        assert np.array_equal(diags[j], g.T, equal_nan=True), j
    assert np.isnan(final[2]).any() and np.isfinite(final[[0, 1, 3]]).all()
    # split into two calls, the state carried over: the same bits
    f1, g1 = batched.run(S0, R[:, :250], D[:, :250])
    f2, g2 = batched.run(f1, R[:, 250:], D[:, 250:])
    assert np.array_equal(f2, final, equal_nan=True) and np.array_equal(np.concatenate([g1, g2], 1), diags,
                                                                         equal_nan=True)
    with pytest.raises(ValueError, match="batched loop: states0"):
        batched.run(S0[:, :-1], R, D)
    with pytest.raises(ValueError, match="lanes = 3"):
        BatchedLoop(design, lanes=3)


def test_lane_code_refuses_what_it_cannot_batch():
    import casadi as ca

    from ncskit.design.codegen import generate_c

    x = ca.SX.sym("x")
    src = generate_c(ca.Function("ncs_test_if", [x], [ca.if_else(x > 0, x, -x) + ca.exp(x)]))["ncs_test_if.c"]
    with pytest.raises(ValueError, match="lane_step_source"):
        lane_step_source(src, "f", 2)
    ok = generate_c(ca.Function("ncs_test_ok", [x], [ca.fmin(ca.exp(x), 2 * x) / 3]))["ncs_test_ok.c"]
    code = lane_step_source(ok, "f", 4)
    assert "ncs_exp(" in code and "ncs_casadi_fmin(" in code and '#pragma GCC target("avx2")' in code


def test_monte_carlo_of_a_step_without_lane_form_runs_serially(design, monkeypatch):
    """A step the lane rewrite refuses still simulates: the serial compiled loop run after run, the same bits."""
    import ncskit.simulation.compiled as compiled
    import ncskit.simulation.monte_carlo as mc_module

    kw = dict(t_final=0.2, seed=3, chunk=100, progress=False, threads=1)
    batched = mc_module.monte_carlo(design, 3, **kw)

    def refuse(source, name, lanes):
        raise ValueError("lane_step_source: refused for the test")

    monkeypatch.setattr(compiled, "lane_step_source", refuse)
    monkeypatch.setattr(mc_module, "_LOOPS", {})
    serial = mc_module.monte_carlo(design, 3, **kw)
    assert isinstance(next(iter(mc_module._LOOPS.values())), mc_module._SerialLoops)
    for name in batched.envelopes:
        assert np.array_equal(batched.envelopes[name], serial.envelopes[name], equal_nan=True), name
