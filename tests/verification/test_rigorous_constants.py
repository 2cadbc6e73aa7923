"""The plant constants that decide checks are rigorous bounds (docs/theory.md, "Rigorous plant constants").

Each bound lies on the safe side of a dense evaluation of its quantity and within a stated distance of it, on the
three shipped plants; a plant whose features fall between grid points is rejected where a grid would pass it;
the positive-definiteness proofs reject what is not definite.
"""
import casadi as ca
import numpy as np
import pytest

from ncskit.design import pendulum_design, register_plant, third_order_design, van_der_pol_design
from ncskit.verification.assumptions import assumption_checks, compute_assumptions
from ncskit.verification.definite import certainly_positive_definite, gershgorin_lower, min_eig_lower
from ncskit.verification.plant_bounds import gaussian_third_sup, plant_bounds
from ncskit.verification.prediction import proven_lognorm
from ncskit.verification.saturation import tube_sup
from ncskit.verification.symbolic import reference_at_phase

DESIGNS = {"pendulum": pendulum_design, "van_der_pol": van_der_pol_design, "third_order": third_order_design}


def _dense(design):
    """A dense grid of R = Omega x [-U, U] (h is affine in v: v = +-U suffice) and the plant's parts on it."""
    n = design.n
    X = design.plant.omega.grid(121 if n == 2 else 31)
    x = ca.SX.sym("x", n)
    row = ca.DM(design.gains.A_s[-1, :]).T
    f = design.plant.f(x)
    f0 = f - ca.mtimes(row, x)
    g = design.plant.g(x)
    H = [ca.jacobian(ca.reshape(ca.hessian(e, x)[0], n * n, 1), x) for e in (f0, g)]
    F = ca.Function("parts", [x], [f, ca.jacobian(f0, x).T, g, ca.jacobian(g, x).T, design.plant.g_d(x),
                                   ca.sqrt(ca.sumsqr(H[0])), ca.sqrt(ca.sumsqr(H[1]))]).map(X.shape[0])
    f_v, df0, g_v, dg, gd, t3f, t3g = (np.array(a) for a in F(X.T))
    U = float(design.plant.u_max)
    J = np.concatenate([df0 - U * dg, df0 + U * dg], axis=1).T  # (2N, n)
    return dict(f=f_v.ravel(), g=g_v.ravel(), gd=gd.ravel(), J=J, t3f=t3f.ravel(), t3g=t3g.ravel())


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_plant_bounds_on_the_safe_side_and_close(name):
    design = DESIGNS[name]()
    b = plant_bounds(design)
    s = _dense(design)
    close = lambda bound, dense: abs(bound - dense) <= 0.02 * (1.0 + abs(dense))  # noqa: E731
    for i in range(design.n):
        assert b.J_lo[i] <= s["J"][:, i].min() and close(b.J_lo[i], s["J"][:, i].min())
        assert b.J_hi[i] >= s["J"][:, i].max() and close(b.J_hi[i], s["J"][:, i].max())
    L = np.linalg.norm(s["J"] - b.K, axis=1).max()
    assert b.L_h >= L and close(b.L_h, L)
    L0 = np.linalg.norm(s["J"], axis=1).max()
    assert b.L_h_uncentred >= L0 and close(b.L_h_uncentred, L0)
    for bound, dense in ((b.T3f, s["t3f"].max()), (b.T3g, s["t3g"].max()), (b.f_abs_sup, np.abs(s["f"]).max()),
                         (b.g_max, s["g"].max())):
        assert bound >= dense and close(bound, dense)
    assert b.g_min <= s["g"].min() and close(b.g_min, s["g"].min())
    sg = design.plant.g_sign * s["g"]
    assert b.g_sign_margin <= (sg - design.plant.g0).min() and close(b.g_sign_margin, (sg - design.plant.g0).min())
    assert b.g_d_margin <= (s["gd"] - sg).min() and close(b.g_d_margin, (s["gd"] - sg).min())
    assert max(b.gaps.values()) < 1e-6


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_assumptions_take_the_rigorous_constants(name):
    design = DESIGNS[name]()
    asm, b = compute_assumptions(design), plant_bounds(design)
    assert np.array_equal(asm.J_lo, b.J_lo) and np.array_equal(asm.J_hi, b.J_hi) and asm.L_h == b.L_h
    assert asm.L_h_uncentred == b.L_h_uncentred and asm.g_min == b.g_min and asm.f_abs_sup == b.f_abs_sup
    assert asm.L_h >= asm.L_h_grid  # the grid value is reached near the bound, never above it


def test_gaussian_third_derivative_constant():
    z = np.linspace(-8, 8, 2_000_001)
    dense = np.max(np.abs(z ** 3 - 3 * z) * np.exp(-z ** 2 / 2))
    assert gaussian_third_sup() >= dense and gaussian_third_sup() - dense < 1e-9
    assert gaussian_third_sup() > 1.38  # the constant used before was below the supremum


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_tube_sup_on_the_safe_side(name):
    design = DESIGNS[name]()
    ph = ca.SX.sym("ph")
    r = reference_at_phase(design, ph)
    F = ca.Function("tube", [ph], [design.plant.f(ca.vertcat(*r[:design.n])) - r[design.n]]).map(100_001)
    dense = float(np.max(np.abs(np.array(F(np.linspace(0, 2 * np.pi, 100_001).reshape(1, -1))))))
    assert dense <= tube_sup(design) <= dense + 1e-6 * (1 + dense)


@register_plant("narrow_dip_test", defaults={"depth": 0.3, "at": 0.0123, "width": 1e-3})
def _narrow_dip(p):
    """The pendulum's f with a g that dips below g0 over a width far below the 41^n grid's step."""
    def g(x):
        return 1.35 - p["depth"] * ca.exp(-((x[0] - p["at"]) / p["width"]) ** 2)
    return dict(f=lambda x: 9.8 * ca.sin(x[0]) + 0 * x[1], g=g, g_d=lambda x: 2.0 + 0 * x[0], g_sign=1, g0=1.15)


def test_assumption_3_violated_between_grid_points_is_rejected():
    design = pendulum_design().with_(plant={"name": "narrow_dip_test",
                                            "params": {"depth": 0.3, "at": 0.0123, "width": 1e-3}})
    X = design.plant.omega.grid(41)
    g = np.array(design.plant.g_function()(X.T)).ravel()
    assert g.min() - design.plant.g0 > 0.1  # a 41^n grid sees nothing wrong
    check = assumption_checks(design, compute_assumptions(design))[0]
    assert check.name == "assumption_g_bounds" and not check.passed
    assert check.value < 0 and "branch and bound" in check.explanation


def test_definiteness_proofs_reject_what_is_not_definite():
    def shifted(A, c):
        return A - c * ca.SX.eye(2)

    A = np.array([[2.0, 1.0], [1.0, 2.0]])  # eigenvalues 1, 3
    assert certainly_positive_definite(shifted, [A, 0.999999])
    assert not certainly_positive_definite(shifted, [A, 1.0])  # singular: not positive definite
    assert not certainly_positive_definite(shifted, [A, 1.000001])
    assert 0 < min_eig_lower(A) <= 1.0 and min_eig_lower(-A) == 0.0
    assert gershgorin_lower(np.eye(2), np.eye(2)) == 1.0
    J = np.array([[0.0, 1.0], [-2.0, -3.0]])  # eigenvalues -1, -2
    P = np.eye(2)
    nu_I = float(np.linalg.eigvalsh(0.5 * (J + J.T))[-1])
    assert proven_lognorm([J], P, nu_I) is not None
    assert proven_lognorm([J], P, nu_I - 1e-6) is None  # below what P = I achieves: rejected


def test_equality_residual_costs_decay():
    from ncskit.verification.adaptive import equality_residual_decay
    b0 = np.array([1.0, 0.5])
    c = np.array([1.0, 0.0])
    P = np.array([[1.0, 0.0], [0.0, 2.0]])  # P b0 = (1, 1): residual 1
    exact = np.array([[1.0, 0.0], [0.0, 0.0]]) + np.diag([0.0, 1e-3])  # P b0 = (1, 5e-4): residual 5e-4
    assert equality_residual_decay(P, b0, c, 10.0, 2.0, 0.01, 200.0) < 0  # no decay left: the radii become inf
    a = equality_residual_decay(exact, b0, c, 10.0, 2.0, 0.01, 200.0)
    assert a < 2.0
