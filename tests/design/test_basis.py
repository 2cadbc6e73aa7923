"""RBF basis: symbolic equals numeric, and the Lipschitz bound holds without being loose."""
import math

import casadi as ca
import numpy as np
import pytest

from ncskit.design import RBFBasis


def sampled_sup(basis, lo, hi, n=20000, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(lo, hi, size=(n, basis.dim))
    spec = max(np.linalg.norm(basis.jacobian_numpy(x), 2) for x in X)
    # refine the best sample with a local search on a finer grid around it
    return spec


@pytest.mark.parametrize("points,widths,lo,hi", [
    ([5, 5], [0.3, 0.75], [-0.6, -1.5], [0.6, 1.5]),
    ([3, 3, 3], [0.7, 0.7, 1.0], [-1.0, -1.0, -1.5], [1.0, 1.0, 1.5]),
    ([7], [0.2], [-1.0], [1.0]),
    ([4, 6], [0.5, 0.25], [-1.0, -1.0], [1.0, 1.0]),
])
def test_lipschitz_bound_holds_and_is_not_loose(points, widths, lo, hi):
    basis = RBFBasis.grid(lo, hi, points, widths)
    wide_lo = np.array(lo) - 2 * np.array(widths)
    wide_hi = np.array(hi) + 2 * np.array(widths)
    emp = sampled_sup(basis, wide_lo, wide_hi, n=4000 if basis.dim == 3 else 8000)
    L = basis.lipschitz
    assert L >= emp, (L, emp)
    # The analysis: ||J||_2 <= ||J||_F <= sqrt(q) ||J||_2, the 1-D sups add a sampling margin of a
    # few percent, and the product of per-coordinate sups exceeds the joint sup by at most the
    # number of nodes that overlap at one point. Together: within sqrt(q) * 2 of the sampled sup.
    assert L <= 2.0 * np.sqrt(basis.dim) * emp, (L, emp)
    # and the grid bound is never worse than the node-wise one
    assert L <= np.sqrt(basis.size) * basis.lipschitz_per_node + 1e-12


def test_symbolic_matches_numeric():
    basis = RBFBasis.grid([-1, -2], [1, 2], [3, 4], [0.5, 0.8])
    x = ca.SX.sym("x", 2)
    F = ca.Function("phi", [x], [basis.phi(x)])
    for p in np.random.default_rng(1).uniform(-2, 2, size=(20, 2)):
        np.testing.assert_allclose(np.array(F(p)).ravel(), basis.phi_numpy(p), rtol=1e-14)
        J = np.array(ca.Function("J", [x], [ca.jacobian(basis.phi(x), x)])(p))
        np.testing.assert_allclose(J, basis.jacobian_numpy(p), rtol=1e-12, atol=1e-15)


def test_equal_widths_reduce_to_paper_eq7():
    basis = RBFBasis.grid([0, 0], [1, 1], [2, 2], [0.4, 0.4])
    x = np.array([0.3, 0.9])
    expected = np.exp(-np.sum((x - basis.centers) ** 2, axis=1) / (2 * 0.4**2))
    np.testing.assert_allclose(basis.phi_numpy(x), expected)


def test_node_bound():
    basis = RBFBasis.grid([0], [1], [1], [0.25])
    assert basis.lipschitz_per_node == pytest.approx(np.exp(-0.5) / 0.25)
    t = np.linspace(-2, 2, 200001)
    grad = np.abs((t - 0.5) / 0.25**2 * np.exp(-((t - 0.5) ** 2) / (2 * 0.25**2)))
    assert grad.max() == pytest.approx(basis.lipschitz_per_node, rel=1e-6)


def test_wrong_input_dimension():
    basis = RBFBasis.grid([0, 0], [1, 1], [2, 2], [0.4, 0.4])
    with pytest.raises(ValueError, match="basis dimension is 2"):
        basis.phi(ca.SX.sym("x", 3))


@pytest.mark.parametrize("points,widths", [([7, 5], [0.5, 1.5]), ([3, 3, 3], [0.7, 0.7, 1.0]), ([9], [0.1])])
def test_grid_recurrence_matches_exact_gaussians_everywhere(points, widths):
    """The two-exp recurrence equals per-node exps (relative 1e-13, plus the conditioning of exp far out),
    and stays finite (no 0 * inf) for huge and infinite inputs."""
    q = len(points)
    basis = RBFBasis.grid([-1.0] * q, [1.0] * q, points, widths)
    x = ca.SX.sym("x", q)
    F = ca.Function("phi", [x], [basis.phi(x)])
    rng = np.random.default_rng(2)
    for scale in (0.5, 2.0, 10.0, 100.0, 1e6):
        for p in rng.uniform(-scale, scale, size=(50, q)):
            got = np.array(F(p)).ravel()
            exact = basis.phi_numpy(p)
            # exp(-a) carries a relative error of a few ulp times a: compare in the log domain
            # where the first factor of an axis underflows, later ones below 1e-60 may be lost to 0
            big = exact > 1e-60
            assert np.all(np.abs(got[~big] - exact[~big]) < 1e-60)
            err = np.abs(np.log(got[big]) - np.log(exact[big]))
            assert np.all(err <= 1e-13 + 1e-14 * np.abs(np.log(exact[big]))), err.max()
    for bad in (np.inf, -np.inf, 1e308):
        got = np.array(F(np.full(q, bad))).ravel()
        assert np.all(got == 0.0)
    assert np.all(np.isnan(np.array(F(np.full(q, np.nan))).ravel()))


def test_recurrence_uses_fewer_exps():
    basis = RBFBasis.grid([-0.6, -1.5], [0.6, 1.5], [7, 5], [0.5, 1.5])
    x = ca.SX.sym("x", 2)
    W = ca.SX.sym("W", basis.size)
    for expr in (basis.phi(x), basis.weighted_sum(W, x)):
        F = ca.Function("f", [x, W], [expr])
        n_exp = sum(1 for i in range(F.n_instructions()) if F.instruction_id(i) == ca.OP_EXP)
        assert n_exp == 3  # a common base and one ratio per axis, instead of 7 + 5 (or 35 without the grid)


@pytest.mark.parametrize("points,widths", [([7, 5], [0.5, 1.5]), ([3, 3, 3], [0.7, 0.7, 1.0]), ([9], [0.1]),
                                           ([7, 5], [0.05, 0.1]), ([2, 4], [0.5, 0.5])])
def test_weighted_sum_equals_dot_product(points, widths):
    """W^T Phi by tensor contraction (base and ratios, or per-axis factors, or plain exps) equals
    W @ Phi relative to sum |W_i Phi_i|, is 0 far out and NaN for a NaN input."""
    q = len(points)
    basis = RBFBasis.grid([-1.0] * q, [1.0] * q, points, widths)
    x = ca.SX.sym("x", q)
    W = ca.SX.sym("W", basis.size)
    F = ca.Function("ws", [x, W], [basis.weighted_sum(W, x)])
    rng = np.random.default_rng(3)
    for scale in (0.5, 2.0, 10.0, 100.0, 1e6):
        for p in rng.uniform(-scale, scale, size=(100, q)):
            w = rng.normal(size=basis.size) * 1e3
            got, phi = float(F(p, w)), basis.phi_numpy(p)
            size = np.abs(w) @ phi
            if size > 1e-60:
                assert abs(got - w @ phi) <= 2e-13 * size
            else:
                assert abs(got) <= 1e-55
    for bad in (np.inf, -np.inf, 1e308, -1e308):
        assert float(F(np.full(q, bad), np.ones(basis.size))) == 0.0
    assert np.isnan(float(F(np.full(q, np.nan), np.ones(basis.size))))
    assert basis.weighted_sum(np.arange(basis.size), np.zeros(q)) == pytest.approx(np.arange(basis.size) @ basis.phi_numpy(np.zeros(q)))
    with pytest.raises(ValueError, match="basis size"):
        basis.weighted_sum(ca.SX.sym("w", basis.size + 1), x)


NORMALIZED_CASES = [([7, 5], [0.5, 1.5]), ([3, 3, 3], [0.7, 0.7, 1.0]), ([9], [0.1]), ([2, 4], [0.5, 0.5]),
                    ([7, 5], [0.05, 0.1])]


def _direct_normalized(basis, p):
    """Phi_i / sum_j Phi_j from the definition, as exp(-(q_i - q_k)) / sum exp(-(q_j - q_k)) over the nearest
    centre k (no 0/0), q_i - q_k = 0.5 sum (c_k - c_i)(2 p - c_i - c_k) / eta^2 to full precision."""
    c = basis.centers
    k = np.argmin(np.sum(((p - c) / basis.widths) ** 2, axis=1))
    diff = 0.5 * np.sum((c[k] - c) * (2 * p - c - c[k]) / basis.widths**2, axis=1)
    e = np.exp(-diff)
    return e / e.sum()


@pytest.mark.parametrize("points,widths", NORMALIZED_CASES)
def test_normalized_basis_matches_a_direct_evaluation(points, widths):
    """The normalized basis keeps the grid's fast forms (ratio form with the base cancelled, per-axis sums) and
    equals Phi / sum(Phi), for Phi, W^T Phi and the numbers; it sums to 1, far out too, and a NaN stays NaN."""
    assert (RBFBasis.grid([-1.0] * len(points), [1.0] * len(points), points, widths, normalized=True)._ratio_axes
            is not None) == ((points, widths) in (([7, 5], [0.5, 1.5]), ([3, 3, 3], [0.7, 0.7, 1.0])))
    q = len(points)
    basis = RBFBasis.grid([-1.0] * q, [1.0] * q, points, widths, normalized=True)
    plain = RBFBasis.grid([-1.0] * q, [1.0] * q, points, widths)
    x = ca.SX.sym("x", q)
    W = ca.SX.sym("W", basis.size)
    F = ca.Function("phi", [x], [basis.phi(x)])
    S = ca.Function("ws", [x, W], [basis.weighted_sum(W, x)])
    folded = ca.Function("wsf", [x, W], [basis.weighted_sum(basis.fold_weights(W), x, folded=True)])
    rng = np.random.default_rng(5)
    for scale in (0.5, 2.0, 10.0, 100.0):
        for p in rng.uniform(-scale, scale, size=(60, q)):
            exact = _direct_normalized(basis, p)
            got = np.array(F(p)).ravel()
            # the values sum to 1: far out, where the clamp of the ratio form acts, the entries that differ
            # relatively are below 1e-20 of the sum
            np.testing.assert_allclose(got, exact, rtol=1e-12, atol=1e-20)
            np.testing.assert_allclose(basis.phi_numpy(p), exact, rtol=1e-13, atol=1e-300)
            if scale <= 2.0:  # where the plain Gaussians do not underflow, the definition itself
                g = plain.phi_numpy(p)
                np.testing.assert_allclose(basis.phi_numpy(p), g / g.sum(), rtol=1e-12, atol=1e-15)
            w = rng.normal(size=basis.size) * 1e3
            size = np.abs(w) @ exact
            assert abs(float(S(p, w)) - w @ exact) <= 2e-13 * size + 1e-300
            assert abs(float(folded(p, w)) - w @ exact) <= 2e-13 * size + 1e-300
            assert abs(got.sum() - 1.0) <= 1e-13
    for bad in (np.inf, -np.inf, 1e308, -1e308):
        # the weights of 1 sum to 1; off the ratio form (per-axis exps) an overflowing input gives NaN
        value = float(S(np.full(q, bad), np.ones(basis.size)))
        if basis._ratio_axes is not None:
            assert abs(value - 1.0) <= 1e-13
        else:
            assert np.isnan(value) or abs(value - 1.0) <= 1e-13
    assert np.isnan(float(S(np.full(q, np.nan), np.ones(basis.size))))
    assert np.all(np.isnan(np.array(F(np.full(q, np.nan))).ravel()))


def test_normalized_basis_off_a_grid():
    centers = np.array([[0.0, 0.0], [0.5, -0.3], [-0.7, 0.9]])
    basis = RBFBasis(centers, np.array([0.4, 0.6]), normalized=True)
    x = ca.SX.sym("x", 2)
    F = ca.Function("phi", [x], [basis.phi(x)])
    for p in ([0.1, 0.2], [30.0, -40.0], [-0.5, 0.5]):
        np.testing.assert_allclose(np.array(F(p)).ravel(), _direct_normalized(basis, np.array(p)), rtol=1e-12)


@pytest.mark.parametrize("points,widths,lo,hi", [
    ([7, 5], [0.5, 1.5], [-0.6, -1.5], [0.6, 1.5]),
    ([3, 3, 3], [0.7, 0.7, 1.0], [-1.0, -1.0, -1.5], [1.0, 1.0, 1.5]),
    ([7], [0.2], [-1.0], [1.0]),
])
def test_normalized_jacobian_and_its_lipschitz_bound(points, widths, lo, hi):
    """jacobian_numpy of the normalized basis equals finite differences; the Popoviciu bound holds."""
    basis = RBFBasis.grid(lo, hi, points, widths, normalized=True)
    rng = np.random.default_rng(4)
    wide_lo = np.array(lo) - 3 * np.array(widths)
    wide_hi = np.array(hi) + 3 * np.array(widths)
    worst = 0.0
    for p in rng.uniform(wide_lo, wide_hi, size=(3000, basis.dim)):
        J = basis.jacobian_numpy(p)
        worst = max(worst, np.linalg.norm(J, 2))
    for p in rng.uniform(wide_lo, wide_hi, size=(20, basis.dim)):
        J = basis.jacobian_numpy(p)
        eps = 1e-6
        fd = np.stack([(basis.phi_numpy(p + eps * e) - basis.phi_numpy(p - eps * e)) / (2 * eps)
                       for e in np.eye(basis.dim)], axis=1)
        np.testing.assert_allclose(J, fd, atol=1e-6 * max(1.0, np.abs(J).max()))
    assert basis.lipschitz >= worst
    assert basis.lipschitz_per_node >= max(np.max(np.linalg.norm(basis.jacobian_numpy(p), axis=1))
                                           for p in rng.uniform(wide_lo, wide_hi, size=(500, basis.dim)))


@pytest.mark.parametrize("points,widths", [([7, 5], [0.5, 1.5]), ([3, 3, 3], [0.7, 0.7, 1.0]), ([9, 9], [0.3, 0.3]),
                                           ([3], [1.0]), ([3], [0.8])])
def test_normalized_basis_in_float_precision(points, widths):
    """For float code (``working_precision("float")``) the normalized ratio form clamps so that no product of
    powers over the axes exceeds e^80 (float overflows past e^88.7), and the values still equal the definition to
    float accuracy, far outside the grid too; otherwise the basis falls back to per-axis shifted exponentials."""
    from ncskit.design.basis import EXP_RANGES, working_precision

    q = len(points)
    basis = RBFBasis.grid([-1.0] * q, [1.0] * q, points, widths, normalized=True)
    x = ca.SX.sym("x", q)
    with working_precision("float"):
        axes = basis._ratio_axes
        F = ca.Function("phi", [x], [basis.phi(x)])
    assert (axes is not None) == (len(points) == 1)  # float's range leaves the ratio form to small grids
    if axes is not None:
        limit = EXP_RANGES["float"][1]
        top = sum(math.log(p) + (p - 1) * (delta * z_clamp - 0.5 * delta * delta)
                  for (_, _, delta, _, z_clamp), p in zip(axes, points))
        assert top <= limit + 1e-9
    rng = np.random.default_rng(7)
    for scale in (0.5, 2.0, 10.0, 100.0):
        for p in rng.uniform(-scale, scale, size=(40, q)):
            np.testing.assert_allclose(np.array(F(p)).ravel(), _direct_normalized(basis, p), rtol=1e-7, atol=1e-9)
