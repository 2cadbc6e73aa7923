"""Observer design: the poles of A_o, the b0 transfer identity and the filter realisation."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ncskit.design import design_observer
from ncskit.design.polynomials import poly_from_roots

S_POINTS = [0.3 + 0.0j, 1j, -0.5 + 2j, 3 - 4j, 10 + 10j, 0.01 + 100j]


def check_design(companion_roots, filter_roots, alpha0):
    g = design_observer(poly_from_roots(companion_roots), filter_roots, alpha0)
    n = len(companion_roots)
    asked = np.sort_complex(np.concatenate([np.asarray(filter_roots, dtype=complex), [-alpha0]]))
    got = np.sort_complex(np.linalg.eigvals(g.A_o))
    np.testing.assert_allclose(got, asked, rtol=1e-6, atol=1e-6 * max(1.0, alpha0))
    np.testing.assert_allclose(g.A_o, g.A_s - np.outer(g.L, g.c), atol=1e-12)
    for s in S_POINTS:
        lhs = g.transfer(s)  # c^T (sI - A_o)^-1 b0
        N = np.polyval(g.N, s)
        D = np.linalg.det(s * np.eye(n) - g.A_o)
        assert abs(lhs - N / D) <= 1e-8 * abs(N / D) + 1e-14, (s, lhs, N / D)
        if n > 1:  # the filter realisation is 1/N(s)
            tf = g.C_N @ np.linalg.solve(s * np.eye(n - 1) - g.A_N, g.B_N)
            assert abs(tf - 1 / N) <= 1e-9 * abs(1 / N)
        # and det(sI - A_o) = N(s)(s + alpha0)
        assert abs(D - N * (s + alpha0)) <= 1e-8 * abs(D)
    return g


def test_design_note_trial_values():
    """The earlier pendulum design: A_s from (s+2)^2, N = s+20, alpha0 = 40 give L = (56, 572) and b0 = (1, 16)."""
    g = check_design([-2, -2], [-20], 40)
    np.testing.assert_allclose(g.L, [56, 572])
    np.testing.assert_allclose(g.b0, [1, 16])


@pytest.mark.parametrize("companion,filt,alpha0", [
    ([-1.0], [], 5.0),
    ([-0.5, -0.5, -0.5], [-15.0, -20.0], 40.0),
    ([-1.0, -2.0, -3.0, -4.0], [-5.0, -6.0 + 2j, -6.0 - 2j], 30.0),
])
def test_orders_one_to_four(companion, filt, alpha0):
    g = check_design(companion, filt, alpha0)
    if len(companion) == 1:
        assert g.A_N.shape == (0, 0)
        np.testing.assert_allclose(g.b0, [1.0])


@settings(max_examples=40, deadline=None)
@given(
    st.integers(min_value=2, max_value=4).flatmap(
        lambda n: st.tuples(
            st.lists(st.floats(0.2, 5.0), min_size=n, max_size=n),
            st.lists(st.floats(1.0, 50.0), min_size=n - 1, max_size=n - 1),
            st.floats(1.0, 100.0),
        )
    )
)
def test_random_designs(params):
    companion, filt, alpha0 = params
    check_design([-m for m in companion], [-f - 0.37 * i for i, f in enumerate(filt)], alpha0)


def test_observer_from_poles():
    from ncskit.design import ObserverSettings, pendulum_design

    s = ObserverSettings.from_poles([-40.0, -20.0])
    assert s.filter_roots == (-20.0,) and s.alpha0 == 40.0
    d = pendulum_design().with_(observer={"filter_roots": [-60.0], "alpha0": 120.0})
    data = d.to_dict()
    data["observer"] = {"poles": [-60.0, -120.0]}
    from ncskit.design import Design

    assert Design.from_dict(data).hash == d.hash
    with pytest.raises(ValueError, match="observer.poles"):
        ObserverSettings.from_poles([float("nan"), -3.0])
    with pytest.raises(ValueError, match="not Hurwitz"):
        ObserverSettings.from_poles([5.0, -3.0])


def test_with_observer_poles_replaces_the_section():
    from ncskit.design import pendulum_design

    d = pendulum_design().with_(observer={"poles": [-60.0, -120.0]})
    assert d.observer.filter_roots == (-60.0,) and d.observer.alpha0 == 120.0
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(d.gains.A_o).real), [-120.0, -60.0])
