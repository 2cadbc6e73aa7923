"""Rigorous sup / inf by branch and bound: known maxima, grids that miss them, tightness, budgets, bad input."""
import math

import casadi as ca
import numpy as np
import pytest

from ncskit.design import pendulum_design
from ncskit.verification.box_function import BoxFunction
from ncskit.verification.branch_bound import BoxBound, inf_bound, sup_bound, sup_bounds, sup_norm_bound

OMEGA_LO, OMEGA_HI = [-0.6, -1.5], [0.6, 1.5]


@pytest.fixture(scope="module")
def plant():
    plant = pendulum_design().plant
    assert [list(plant.omega.lo), list(plant.omega.hi)] == [OMEGA_LO, OMEGA_HI]
    return plant


_NUMPY_OPS = {
    ca.OP_ADD: np.add, ca.OP_SUB: np.subtract, ca.OP_MUL: np.multiply, ca.OP_DIV: np.divide, ca.OP_NEG: np.negative,
    ca.OP_SQ: np.square, ca.OP_TWICE: lambda a: 2 * a, ca.OP_INV: lambda a: 1 / a, ca.OP_SIN: np.sin,
    ca.OP_COS: np.cos, ca.OP_EXP: np.exp, ca.OP_SQRT: np.sqrt, ca.OP_CONSTPOW: np.power, ca.OP_POW: np.power,
    ca.OP_TANH: np.tanh, ca.OP_LT: np.less, ca.OP_LE: np.less_equal, ca.OP_NOT: np.logical_not,
    ca.OP_IF_ELSE_ZERO: lambda c, x: np.where(c != 0, x, 0.0), ca.OP_FABS: np.abs,
}


def _numpy_eval(fun: ca.Function, pts: np.ndarray) -> np.ndarray:
    """Float values of a single-input scalar SX Function at many points: its instruction list run by numpy
    (CasADi's own evaluation takes 2 us a point, too slow for the 4e6 points of a 2001 x 2001 grid)."""
    w = {}
    for k in range(fun.n_instructions()):
        op, args, res = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_INPUT:
            w[res[0]] = pts[:, args[1]]
        elif op == ca.OP_OUTPUT:
            out = w[args[0]]
        elif op == ca.OP_CONST:
            w[res[0]] = fun.instruction_constant(k)
        else:
            w[res[0]] = _NUMPY_OPS[op](*(w[a] for a in args))
    return np.broadcast_to(out, pts.shape[:1])


def _grid(fun, lo, hi, n):
    axes = [np.linspace(a, b, n) for a, b in zip(lo, hi)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(lo))
    vals = _numpy_eval(fun, pts)
    check = pts[:: max(1, len(pts) // 2000)]  # the numpy run agrees with CasADi's evaluation
    ref = np.asarray(fun(ca.DM(check.T))).ravel()
    assert np.allclose(vals[:: max(1, len(pts) // 2000)], ref, rtol=1e-13, atol=1e-15)
    return vals


def test_sup_of_known_function_is_rigorous_and_sharp():
    flint = pytest.importorskip("flint", reason="python-flint not installed: the exact maximum is computed with arb")
    flint.ctx.prec = 200
    z = ca.SX.sym("z")
    fun = ca.Function("f", [z], [(z ** 3 - 3 * z) * ca.exp(-z ** 2 / 2)])
    b = sup_bound(fun, [-6.0], [6.0], rtol=1e-9)
    # f' = 0 where z^4 - 6 z^2 + 3 = 0: the maximum is at z = -sqrt(3 - sqrt 6)
    zs = -(3 - flint.arb(6).sqrt()).sqrt()
    exact = (zs ** 3 - 3 * zs) * (-zs * zs / 2).exp()
    assert abs(float(exact) - 1.380119) < 1e-6
    assert flint.arb(b.upper) >= exact.upper() and b.upper - float(exact) < 1e-6
    assert flint.arb(b.lower) <= exact.lower() and b.converged and b.gap <= 1e-9 * b.upper
    assert abs(b.point[0] - float(zs)) < 1e-3
    m = inf_bound(fun, [-6.0], [6.0], rtol=1e-9)  # odd function: inf = -sup
    assert flint.arb(m.lower) <= -exact.upper() and -float(exact) - m.lower < 1e-6 and m.kind == "inf"


@pytest.mark.parametrize("which", ["f", "g"])
def test_pendulum_sup_and_inf_over_omega_against_a_fine_grid(plant, which):
    x = ca.SX.sym("x", 2)
    fun = ca.Function(which, [x], [getattr(plant, which)(x)])
    grid = _grid(fun, OMEGA_LO, OMEGA_HI, 2001)
    hi = sup_bound(fun, OMEGA_LO, OMEGA_HI, rtol=1e-7)
    lo = inf_bound(fun, OMEGA_LO, OMEGA_HI, rtol=1e-7)
    assert hi.converged and lo.converged
    assert hi.upper >= grid.max() and hi.upper - grid.max() <= 1e-6 * abs(grid.max())
    assert lo.lower <= grid.min() and grid.min() - lo.lower <= 1e-6 * abs(grid.min())


def test_narrow_bump_missed_by_a_grid_is_found():
    z = ca.SX.sym("z")
    fun = ca.Function("bump", [z], [ca.exp(-((z - 0.33371) / 1e-3) ** 2) + 0.1 * z])
    coarse = _grid(fun, [0.0], [1.0], 101)
    assert coarse.max() < 0.11  # the grid sees only the ramp 0.1 z
    b = sup_bound(fun, [0.0], [1.0], rtol=1e-7)
    true_peak = 1.0 + 0.1 * 0.33371  # to 1e-8: the ramp shifts the peak by 5e-8
    assert b.converged and b.upper >= true_peak - 1e-8 and b.upper - true_peak < 1e-6
    assert abs(b.point[0] - 0.33371) < 1e-3


def test_centred_form_width_shrinks_quadratically_natural_linearly(plant):
    x = ca.SX.sym("x", 2)
    bf = BoxFunction(ca.Function("f", [x], [plant.f(x)]))
    centre = np.array([0.3, 0.7])
    excess = {}
    for r in (1e-2, 1e-3):
        lo, hi = centre - r, centre + r
        axes = [np.linspace(a, b, 101) for a, b in zip(lo, hi)]
        vals = bf.evaluate(np.stack(np.meshgrid(*axes), -1).reshape(-1, 2))
        true_width = vals.max() - vals.min()
        nat, enc = bf.natural([lo], [hi]), bf.enclose([lo], [hi])
        assert enc.lo[0] <= vals.min() and enc.hi[0] >= vals.max()
        excess[r] = ((nat.hi - nat.lo)[0] - true_width, (enc.hi - enc.lo)[0] - true_width)
    nat_ratio = excess[1e-3][0] / excess[1e-2][0]
    cen_ratio = excess[1e-3][1] / excess[1e-2][1]
    assert 0.07 < nat_ratio < 0.13  # linear: a 10 times smaller box, a 10 times smaller overestimate
    assert cen_ratio < 0.015  # quadratic: 100 times smaller
    assert excess[1e-3][1] < 2e-5


def _parametric_pendulum():
    """Pendulum on a cart with m, l and a friction coefficient b as further coordinates: f + g u."""
    z = ca.SX.sym("z", 6)  # theta, omega, u, m, l, b
    th, om, u, m, l, b = (z[i] for i in range(6))
    mc, ga = 1.0, 9.8
    S = l * (4.0 / 3.0 - m * ca.cos(th) ** 2 / (mc + m))
    f = (ga * ca.sin(th) - m * l * om ** 2 * ca.cos(th) * ca.sin(th) / (mc + m) - b * om) / S
    g = (ca.cos(th) / (mc + m)) / S
    return z, f, g


def test_six_variables_pendulum_with_boxed_parameters(plant):
    z, f, g = _parametric_pendulum()
    fun = ca.Function("h", [z], [f + g * z[2]])
    # at the shipped parameters and no friction it is the package's pendulum
    x = ca.SX.sym("x", 2)
    ref = ca.Function("ref", [x], [plant.f(x) + plant.g(x) * 3.0])
    for p in ([0.1, 0.2], [-0.5, 1.4]):
        assert abs(float(fun(p + [3.0, 0.1, 0.5, 0.0])) - float(ref(p))) < 1e-12
    lo = OMEGA_LO + [-15.0, 0.05, 0.4, 0.0]
    hi = OMEGA_HI + [15.0, 0.15, 0.6, 0.2]
    b = sup_bound(fun, lo, hi, rtol=1e-6)
    assert b.converged and b.gap <= 1e-6 * abs(b.upper) and b.boxes < 2000
    rng = np.random.default_rng(7)
    pts = rng.uniform(lo, hi, (20000, 6))
    pts[:, 2] = 15.0  # f + g u is increasing in u (g > 0 on Omega)
    assert b.upper >= np.asarray(fun(ca.DM(pts.T))).max()
    assert float(fun(b.point)) >= b.lower - 1e-12


def test_fixed_inputs_are_held_at_their_values():
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 2)
    fun = ca.Function("f", [x, p], [p[0] * ca.sin(x[0]) + p[1] * x[1] ** 2], ["x", "p"], ["y"])
    b1 = sup_bound(fun, [0.0, -1.0], [2.0, 0.5], fixed={"p": [2.0, -1.0]})
    b2 = sup_bound(fun, [0.0, -1.0], [2.0, 0.5], fixed={1: [2.0, -1.0]})
    assert b1.upper == b2.upper and abs(b1.upper - 2.0) < 1e-5 and b1.upper >= 2.0
    # the fixed input could instead be boxed (then its nonzeros follow x's)
    b3 = sup_bound(fun, [0.0, -1.0, 2.0, -1.0], [2.0, 0.5, 2.0, -1.0])
    assert abs(b3.upper - b1.upper) < 1e-5
    with pytest.raises(ValueError, match="fixed\\['p'\\]: 1 values|not an input"):
        sup_bound(fun, [0.0, -1.0], [2.0, 0.5], fixed={"q": 1.0})
    with pytest.raises(ValueError, match="fixed\\['p'\\]: 3 values"):
        sup_bound(fun, [0.0, -1.0], [2.0, 0.5], fixed={"p": [1.0, 2.0, 3.0]})


def test_budget_stop_returns_a_rigorous_bound_with_its_gap():
    x = ca.SX.sym("x", 2)
    fun = ca.Function("osc", [x], [ca.sin(5 * x[0]) * ca.cos(7 * x[1]) + 0.1 * x[0] * x[1]])
    full = sup_bound(fun, [-2.0, -2.0], [2.0, 2.0], rtol=1e-8)
    short = sup_bound(fun, [-2.0, -2.0], [2.0, 2.0], rtol=1e-8, max_boxes=41)
    assert full.converged and not short.converged and short.boxes <= 41
    assert short.upper >= full.lower and short.gap > 1e-8 * abs(short.upper) and short.upper > full.upper
    assert short.lower <= full.upper


def test_discontinuous_function_uses_natural_extension_and_stays_rigorous():
    z = ca.SX.sym("z")
    step = ca.Function("step", [z], [ca.if_else(z > 0.3, 2 - z, z * z)])
    b = sup_bound(step, [-1.0], [1.0], rtol=1e-8)
    assert not b.continuous and b.converged
    assert b.upper >= 1.7 and b.upper - 1.7 < 1e-6  # sup at z -> 0.3+ (2 - 0.3); not attained, approached


def test_vector_helpers():
    x = ca.SX.sym("x", 2)
    fun = ca.Function("v", [x], [ca.vertcat(x[0] * x[1], ca.sin(x[0]) - x[1])])
    lo, hi = [-1.0, -2.0], [2.0, 1.0]
    bs = sup_bounds(fun, lo, hi)
    assert len(bs) == 2 and abs(bs[0].upper - 2.0) < 1e-5 and abs(bs[1].upper - (math.sin(math.pi / 2) + 2)) < 1e-5
    grid = np.asarray(fun(ca.DM(np.stack(np.meshgrid(np.linspace(-1, 2, 301), np.linspace(-2, 1, 301)), -1)
                               .reshape(-1, 2).T)))
    for ord_, norms in ((2, np.linalg.norm(grid, axis=0)), (np.inf, np.abs(grid).max(axis=0)),
                        (1, np.abs(grid).sum(axis=0))):
        b = sup_norm_bound(fun, lo, hi, ord=ord_)
        assert b.converged and b.upper >= norms.max() and b.upper - norms.max() < 1e-3, ord_
        assert b.lower <= b.upper and np.linalg.norm(np.asarray(fun(b.point)).ravel(), ord_) >= b.lower - 1e-12
    with pytest.raises(ValueError, match="ord = 3"):
        sup_norm_bound(fun, lo, hi, ord=3)
    with pytest.raises(ValueError, match="2 entries"):
        sup_bound(fun, lo, hi)


def test_bad_input_is_rejected_with_one_line_reasons():
    z = ca.SX.sym("z", 2)
    fun = ca.Function("f", [z], [z[0] * z[1]])
    with pytest.raises(ValueError, match="dimension 2"):
        sup_bound(fun, [0.0], [1.0])
    with pytest.raises(ValueError, match="lo > hi in coordinate 1"):
        sup_bound(fun, [0.0, 2.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="finite"):
        sup_bound(fun, [0.0, -np.inf], [1.0, 1.0])
    with pytest.raises(ValueError, match="tolerances"):
        sup_bound(fun, [0.0, 0.0], [1.0, 1.0], rtol=0, atol=0)
    with pytest.raises(ValueError, match="max_boxes"):
        sup_bound(fun, [0.0, 0.0], [1.0, 1.0], max_boxes=0)
    with pytest.raises(ValueError, match="output = 2"):
        sup_bound(fun, [0.0, 0.0], [1.0, 1.0], output=2)
    with pytest.raises(ValueError, match="ATAN2"):
        sup_bound(ca.Function("a", [z], [ca.atan2(z[0], z[1])]), [0.0, 1.0], [1.0, 2.0])


def test_box_bound_sides():
    b = BoxBound("inf", -1.0, -1.5, np.zeros(1), 3, 1, True, True)
    assert (b.bound, b.attained, b.gap) == (-1.5, -1.0, 0.5)
