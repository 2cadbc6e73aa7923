"""The state layouts: fields by name, packing checked field by field, C offsets from the same table."""
import casadi as ca
import numpy as np
import pytest

from ncskit.design import (
    Layout,
    controller_layout,
    estimate_copies,
    initial_controller_state,
    loop_layout,
    weight_layout,
)
from ncskit.design.layout import controller_state_layout


def test_pack_sx_needs_every_field_with_its_size():
    lay = Layout(("a", "b", "c"), (2, 0, 1))
    x = ca.SX.sym("x", 2)
    packed = lay.pack_sx(a=x, b=ca.SX(0, 1), c=x[0] * x[1])
    assert packed.shape == (3, 1)
    assert str(lay.get(packed, "c")) == str(x[0] * x[1])
    with pytest.raises(ValueError, match=r"missing field\(s\) \['c'\]"):
        lay.pack_sx(a=x, b=ca.SX(0, 1))
    with pytest.raises(ValueError, match=r"unknown field\(s\) \['d'\]"):
        lay.pack_sx(a=x, b=ca.SX(0, 1), c=x[0], d=x)
    with pytest.raises(ValueError, match="field 'a' needs 2 entries, got 1"):
        lay.pack_sx(a=x[0], b=ca.SX(0, 1), c=x[0])
    with pytest.raises(ValueError, match="field 'b' needs 0 values, got 1"):
        lay.pack(a=[1, 2], b=[3], c=4)


def test_pack_sx_takes_a_matrix_column_by_column():
    lay = Layout(("M",), (6,))
    M = ca.reshape(ca.SX.sym("m", 6), 2, 3)
    assert str(lay.pack_sx(M=M)) == str(ca.reshape(M, 6, 1))


def test_layout_rejects_duplicate_names():
    with pytest.raises(ValueError, match="not unique"):
        Layout(("a", "a"), (1, 1))


def test_c_offsets_follow_the_slices(pendulum):
    smith = pendulum.with_(predictor={"kind": "smith"})
    lay = controller_layout(smith)
    assert lay.names == ("xi_hat", "zeta", "W", "ubuf", "zbuf")
    offsets = lay.c_offsets("NCS_STATE")
    assert [name for name, _, _ in offsets] == [f"NCS_STATE_{f.upper()}" for f in lay.names]
    for (_, start, length), field in zip(offsets, lay.names):
        assert slice(start, start + length) == lay.slice(field)
    zbuf = lay.slice("zbuf")
    assert zbuf.stop - zbuf.start == (2 * smith.timing.m + 1) * smith.n


def test_weight_layout_splits_W(pendulum):
    w = weight_layout(pendulum)
    assert w.names == ("W_f", "W_g") and w.size == pendulum.regressor_size == 2 * pendulum.basis.size
    f_only = pendulum.with_(adaptation={"learn": "f_only", "prior": []})
    assert weight_layout(f_only).names == ("W_f",) and weight_layout(f_only).size == f_only.regressor_size


def test_loop_layout_holds_the_controller_layout(pendulum):
    lay = loop_layout(pendulum)
    ctrl = lay.slice("ctrl")
    assert ctrl.stop - ctrl.start == controller_layout(pendulum).size
    assert controller_state_layout(2, 4, 0).sizes == (2, 4, 4, 0)
    vec = lay.pack(x=[1, 2], ctrl=np.zeros(controller_layout(pendulum).size), yline=np.full(50, 3.0),
                   uline=np.zeros(50))
    assert lay.get(vec, "yline")[0] == 3.0


@pytest.mark.parametrize("kind", ["rollout", "smith", "none"])
def test_estimate_copies_rebuild_the_state_at_rest(pendulum, kind):
    design = pendulum.with_(predictor={"kind": kind})
    index = estimate_copies(design)
    lay = controller_layout(design)
    assert index[lay.slice("xi_hat")].tolist() == [0, 1]
    assert np.all(index[lay.slice("W")] == -1) and np.all(index[lay.slice("ubuf")] == -1)
    xhat0 = np.array([0.123, -0.456])
    base = initial_controller_state(design, np.zeros(2))
    rebuilt = np.where(index >= 0, xhat0[np.maximum(index, 0)], base)
    assert np.array_equal(rebuilt, initial_controller_state(design, xhat0))
    assert (index >= 0).sum() == (2 if kind != "smith" else 2 * (2 * design.timing.m + 2))
