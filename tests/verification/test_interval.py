"""Interval evaluation of CasADi Functions: enclosure (float samples and python-flint arb), rounding, domains."""
import math

import casadi as ca
import numpy as np
import pytest

from ncskit.verification.interval import (DISCONTINUOUS_OPS, SUPPORTED_OPS, ULPS, Interval, IntervalFunction,
                                          _UNARY, interval_eval, op_name)

flint = pytest.importorskip("flint", reason="python-flint not installed: the arb comparison needs it")
arb = flint.arb
flint.ctx.prec = 200

RNG_SEED = 20240611


class Undecided(Exception):
    """An arb ball straddles the threshold of a comparison, floor, sign...: the sample is skipped."""


def _arb_truth(a):
    if a.is_zero():
        return False
    if a > 0 or a < 0:
        return True
    raise Undecided


def _arb_floor(a):
    lo, hi = a.lower().floor(), a.upper().floor()
    if lo != hi:
        raise Undecided
    return lo


def _arb_sign(a):
    if a.is_zero():
        return arb(0)
    if a > 0:
        return arb(1)
    if a < 0:
        return arb(-1)
    raise Undecided


def _arb_cmp(a, b, op):
    if op == "lt":
        yes, no = a < b, a >= b
    elif op == "le":
        yes, no = a <= b, a > b
    elif op == "eq":
        yes, no = (a == b) and a.is_exact() and b.is_exact(), (a < b) or (a > b)
    else:
        yes, no = (a < b) or (a > b), (a == b) and a.is_exact() and b.is_exact()
    if yes:
        return arb(1)
    if no:
        return arb(0)
    raise Undecided


def _arb_fmod(a, b):
    q = a / b
    t = _arb_floor(q) if q > 0 else (-_arb_floor(-q) if q < 0 else arb(0))
    if not (q > 0 or q < 0) and not q.is_zero():
        raise Undecided
    return a - t * b


def _arb_copysign(a, b):
    if b > 0:
        return abs(a)
    if b < 0:
        return -abs(a)
    raise Undecided


def _arb_pow(a, b):
    if b.is_exact() and b.is_integer():
        return a ** int(b.unique_fmpz())
    return a ** b


ARB_UNARY = {
    ca.OP_NEG: lambda a: -a, ca.OP_TWICE: lambda a: 2 * a, ca.OP_SQ: lambda a: a * a, ca.OP_INV: lambda a: 1 / a,
    ca.OP_SQRT: lambda a: a.sqrt(), ca.OP_EXP: lambda a: a.exp(), ca.OP_LOG: lambda a: a.log(),
    ca.OP_SIN: lambda a: a.sin(), ca.OP_COS: lambda a: a.cos(), ca.OP_TAN: lambda a: a.tan(),
    ca.OP_TANH: lambda a: a.tanh(), ca.OP_ATAN: lambda a: a.atan(), ca.OP_SINH: lambda a: a.sinh(),
    ca.OP_COSH: lambda a: a.cosh(), ca.OP_ASIN: lambda a: a.asin(), ca.OP_ACOS: lambda a: a.acos(),
    ca.OP_ASINH: lambda a: a.asinh(), ca.OP_ACOSH: lambda a: a.acosh(), ca.OP_ATANH: lambda a: a.atanh(),
    ca.OP_EXPM1: lambda a: a.expm1(), ca.OP_LOG1P: lambda a: a.log1p(), ca.OP_FABS: abs,
    ca.OP_SIGN: _arb_sign, ca.OP_FLOOR: _arb_floor, ca.OP_CEIL: lambda a: -_arb_floor(-a),
    ca.OP_NOT: lambda a: arb(0) if _arb_truth(a) else arb(1),
}
ARB_BINARY = {
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b, ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b, ca.OP_POW: _arb_pow, ca.OP_CONSTPOW: _arb_pow,
    ca.OP_FMIN: lambda a, b: a.min(b), ca.OP_FMAX: lambda a, b: a.max(b), ca.OP_HYPOT: lambda a, b: (a * a + b * b).sqrt(),
    ca.OP_COPYSIGN: _arb_copysign, ca.OP_FMOD: _arb_fmod,
    ca.OP_LT: lambda a, b: _arb_cmp(a, b, "lt"), ca.OP_LE: lambda a, b: _arb_cmp(a, b, "le"),
    ca.OP_EQ: lambda a, b: _arb_cmp(a, b, "eq"), ca.OP_NE: lambda a, b: _arb_cmp(a, b, "ne"),
    ca.OP_AND: lambda a, b: arb(1) if (_arb_truth(a) and _arb_truth(b)) else arb(0),
    ca.OP_OR: lambda a, b: arb(1) if (_arb_truth(a) or _arb_truth(b)) else arb(0),
    ca.OP_IF_ELSE_ZERO: lambda c, x: x if _arb_truth(c) else arb(0),
}


def arb_eval(fun: ca.Function, point):
    """The exact value (a 200-bit arb ball) of a single-input Function at a float point, by the instruction list."""
    w = {}
    out = [None] * fun.nnz_out(0)
    for k in range(fun.n_instructions()):
        op, args, res = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_INPUT:
            w[res[0]] = arb(float(point[args[1]]))
        elif op == ca.OP_OUTPUT:
            out[res[1]] = w[args[0]]
        elif op == ca.OP_CONST:
            w[res[0]] = arb(float(fun.instruction_constant(k)))
        elif op == ca.OP_ASSIGN:
            w[res[0]] = w[args[0]]
        elif op in ARB_UNARY and len(args) == 1:
            w[res[0]] = ARB_UNARY[op](w[args[0]])
        else:
            w[res[0]] = ARB_BINARY[op](w[args[0]], w[args[1]])
    return out


def inside(x, lo: float, hi: float, value_range=(-math.inf, math.inf)) -> bool:
    """Whether the arb ball x, cut to the function's known range, lies inside the float interval [lo, hi].

    The cut matters where the exact value is within 2^-200 of a range bound (cos of a subnormal is 1 - 1e-647):
    the ball then pokes out of the range although the value cannot, and the enclosure is clipped at the bound.
    """
    if not x.is_finite():
        return lo == -math.inf and hi == math.inf
    x_lo, x_hi = x.lower(), x.upper()
    if value_range[0] > -math.inf and x_lo < arb(value_range[0]):
        x_lo = arb(value_range[0])
    if value_range[1] < math.inf and x_hi > arb(value_range[1]):
        x_hi = arb(value_range[1])
    return (lo == -math.inf or arb(lo) <= x_lo) and (hi == math.inf or x_hi <= arb(hi))


VALUE_RANGE = {"sin": (-1, 1), "cos": (-1, 1), "tanh": (-1, 1), "exp": (0, math.inf), "cosh": (1, math.inf),
               "expm1": (-1, math.inf), "sqrt": (0, math.inf), "acosh": (0, math.inf)}


# ---------------------------------------------------------------------------------------------------------------
# elementary functions at points: the ULPS claim against arb

def _unary_fun(name):
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [getattr(ca, name)(x)])


def _points(rng, kind):
    base = np.concatenate([rng.uniform(-10, 10, 800), rng.uniform(-1, 1, 300) * 10.0 ** rng.integers(-12, 3, 300),
                           rng.uniform(-1e5, 1e5, 100)])
    near_half_pi = np.arange(-60, 61) * (np.pi / 2)
    near_half_pi = np.concatenate([near_half_pi, np.nextafter(near_half_pi, np.inf), np.nextafter(near_half_pi, -np.inf)])
    pts = {
        "exp": base / 10 * 70, "expm1": base / 10 * 70, "sinh": base / 10 * 70, "cosh": base / 10 * 70,
        "log": np.abs(base) + 1e-300, "log1p": np.abs(base) - 0.9, "sqrt": np.abs(base),
        "asin": np.tanh(base), "acos": np.tanh(base), "atanh": np.tanh(base) * 0.999999, "acosh": 1 + np.abs(base),
        "sin": np.concatenate([base, near_half_pi]), "cos": np.concatenate([base, near_half_pi]),
        "tan": np.concatenate([base, near_half_pi[near_half_pi != 0]]),
    }
    return np.unique(pts.get(kind, base))


UNARY_NAMES = ["exp", "log", "sqrt", "sin", "cos", "tan", "tanh", "atan", "sinh", "cosh", "asin", "acos", "asinh",
               "acosh", "atanh", "expm1", "log1p"]


@pytest.mark.parametrize("name", UNARY_NAMES)
def test_elementary_function_at_points_contains_arb(name):
    rng = np.random.default_rng(RNG_SEED)
    fun = _unary_fun(name)
    xs = _points(rng, name)
    out = IntervalFunction(fun)(xs[:, None])[0]
    assert not np.isnan(out.lo).any() and not np.isnan(out.hi).any()
    fa = ARB_UNARY[getattr(ca, f"OP_{name.upper()}")]
    op = fun.instruction_id(1)
    for i, x in enumerate(xs):
        exact = fa(arb(float(x)))
        rng_ = VALUE_RANGE.get(name, (-math.inf, math.inf))
        assert inside(exact, out.lo[i, 0], out.hi[i, 0], rng_), (name, x, exact, out.lo[i, 0], out.hi[i, 0])
        if i % 25 == 0:  # numpy's scalar code path (constants are folded with it) must also hold the claim
            with np.errstate(all="ignore"):
                lo, hi = _UNARY[op](np.float64(x), np.float64(x))
            assert inside(exact, float(lo), float(hi), rng_), (name, "scalar", x)


@pytest.mark.parametrize("name", ["pow", "hypot"])
def test_binary_elementary_function_at_points_contains_arb(name):
    rng = np.random.default_rng(RNG_SEED)
    x = ca.SX.sym("x", 2)
    fun = ca.Function(name, [x], [{"pow": ca.power, "hypot": ca.hypot}[name](x[0], x[1])])
    if name == "pow":
        pts = np.column_stack([rng.uniform(0, 5, 600), rng.uniform(-8, 8, 600)])
        ints = np.column_stack([rng.uniform(-3, 3, 300), rng.integers(-7, 8, 300).astype(float)])
        pts = np.vstack([pts, ints])
    else:
        pts = rng.uniform(-1, 1, (600, 2)) * 10.0 ** rng.integers(-5, 5, (600, 1))
    out = IntervalFunction(fun)(pts)[0]
    for i, p in enumerate(pts):
        exact = arb_eval(fun, p)[0]
        assert inside(exact, out.lo[i, 0], out.hi[i, 0]), (name, p, exact, out.lo[i, 0], out.hi[i, 0])


def test_widening_is_what_the_docstring_says():
    x = ca.SX.sym("x")
    out = interval_eval(ca.Function("f", [x], [ca.exp(x)]), [0.5], [0.5])
    y = np.exp(np.array([0.5]))
    lo, hi = y.copy(), y.copy()
    for _ in range(ULPS):
        lo, hi = np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)
    assert out.lo[0, 0] == lo[0] and out.hi[0, 0] == hi[0]


# ---------------------------------------------------------------------------------------------------------------
# elementary functions on boxes: endpoints, interior samples and critical points, all in arb

CRITICAL = {  # interior points where the function's monotonicity changes, as arb values
    "sin": lambda k: arb.pi() * k / 2, "cos": lambda k: arb.pi() * k / 2, "tan": lambda k: arb.pi() * k / 2,
    "cosh": lambda k: arb(0),
}


@pytest.mark.parametrize("name", UNARY_NAMES)
def test_elementary_function_on_boxes_contains_arb_range(name):
    rng = np.random.default_rng(RNG_SEED + 1)
    fun = _unary_fun(name)
    pts = _points(rng, name)
    a = rng.choice(pts, 150)
    widths = np.abs(a) * 10.0 ** rng.uniform(-8, 0.5, a.size) + 10.0 ** rng.uniform(-6, 0.5, a.size)
    b = a + widths
    below_one = float(np.nextafter(1.0, 0.0))  # atanh(+-1) and log(0) are infinite (arb: NaN)
    domain = {"log": (1e-300, np.inf), "sqrt": (0, np.inf), "log1p": (-below_one, np.inf), "asin": (-1, 1),
              "acos": (-1, 1), "atanh": (-below_one, below_one), "acosh": (1, np.inf)}.get(name, (-np.inf, np.inf))
    b = np.minimum(b, domain[1])
    a = np.maximum(a, domain[0])
    out = IntervalFunction(fun)((a[:, None], b[:, None]))[0]
    fa = ARB_UNARY[getattr(ca, f"OP_{name.upper()}")]
    for i in range(a.size):
        lo, hi = out.lo[i, 0], out.hi[i, 0]
        samples = [arb(float(t)) for t in np.linspace(a[i], b[i], 9)]
        if name in CRITICAL and b[i] - a[i] < 1e3:
            k0, k1 = math.floor(a[i] / (math.pi / 2)) - 1, math.ceil(b[i] / (math.pi / 2)) + 1
            for k in range(k0, k1 + 1):
                c = CRITICAL[name](k)
                if c > arb(float(a[i])) and c < arb(float(b[i])):
                    samples.append(c)
        values = [fa(s) for s in samples]
        if name == "tan" and not all(v.is_finite() for v in values):
            assert lo == -np.inf and hi == np.inf
            continue
        for v in values:
            assert inside(v, lo, hi, VALUE_RANGE.get(name, (-math.inf, math.inf))), (name, a[i], b[i], v, lo, hi)
        # and not much wider than the range (monotone pieces: the hull of the values at endpoints and critical points)
        vmin = min(float(v.lower()) for v in values)
        vmax = max(float(v.upper()) for v in values)
        monotone_pieces_known = b[i] - a[i] < 1e3 and abs(b[i]) < 2.0 ** 20 or name not in CRITICAL
        if max(abs(vmin), abs(vmax)) < 1e300 and monotone_pieces_known and not (name == "tan" and hi - lo > 1e8):
            slack = 1e-13 * max(1.0, abs(vmin), abs(vmax))
            assert lo >= vmin - slack and hi <= vmax + slack, (name, a[i], b[i], lo, hi, vmin, vmax)


def test_sin_cos_extremum_handling():
    x = ca.SX.sym("x")
    sin, cos = (IntervalFunction(ca.Function(n, [x], [getattr(ca, n)(x)])) for n in ("sin", "cos"))
    lo = np.array([[0.1], [1.0], [2.0], [-1.0], [3.0], [0.0]])
    hi = np.array([[1.0], [2.0], [4.0], [1.0], [10.0], [1e7]])
    s, c = sin((lo, hi))[0], cos((lo, hi))[0]
    assert s.hi[0, 0] < 0.85 and s.hi[1, 0] == 1.0 and s.lo[2, 0] < -0.75 and s.hi[2, 0] < 0.91
    assert c.hi[3, 0] == 1.0 and c.lo[2, 0] == -1.0 and c.hi[1, 0] < 0.55
    assert (s.lo[4, 0], s.hi[4, 0]) == (-1.0, 1.0) and (c.lo[5, 0], c.hi[5, 0]) == (-1.0, 1.0)


# ---------------------------------------------------------------------------------------------------------------
# expressions using every supported operation: float samples and arb samples inside the enclosure

def _expressions():
    x = ca.SX.sym("x", 3)
    a, b, c = x[0], x[1], x[2]
    return x, [
        a * b + c, a - b * c, a / (b * b + 1), (a + b) * (a - c), ca.sqrt(a * a + b * b + 0.1),
        ca.exp(a) * ca.sin(b) - ca.cos(c), ca.log(a * a + 1) + ca.tan(0.3 * b), ca.tanh(a * b) + ca.atan(c),
        ca.sinh(0.5 * a) * ca.cosh(0.5 * b), ca.fabs(a - b) + ca.fmin(a, c) - ca.fmax(b, c),
        a ** 3 - 2 * b ** 2 + c ** -2, ca.power(ca.fabs(a) + 0.5, b), ca.constpow(a, 5) + ca.constpow(b, 0.5 * 3),
        ca.sign(a) * b + ca.copysign(c, a), ca.fmod(a * 3, 1.3) + ca.floor(b) - ca.ceil(c),
        ca.if_else(a < b, a * c, b - c), ca.if_else(ca.logic_and(a <= b, c > 0), 1.0, 2.0 * a),
        ca.if_else(ca.logic_or(a == b, ca.logic_not(c != 0.5)), a, b), ca.hypot(a, b) - ca.sqrt(c * c + 1),
        1 / (a - 3.5), ca.asin(ca.tanh(a)) + ca.acos(ca.tanh(b)), ca.asinh(a) + ca.acosh(b * b + 1) + ca.atanh(0.5 * ca.tanh(c)),
        ca.expm1(a) - ca.log1p(b * b), (a * b - c) ** 2 * ca.exp(-a * a), ca.sin(a) ** 2 + ca.cos(a) ** 2,
        ca.sin(3 * a) * ca.cos(2 * b) + ca.sin(c) ** 3, 2 * a + a * a - a / 3, ca.exp(-((a - 0.2) / 0.3) ** 2) * b,
        ca.fmax(ca.fmin(a * b, 1.0), -1.0), ca.constpow(a - b, -3) * 0.01,
    ]


def test_expressions_cover_every_supported_operation():
    x, exprs = _expressions()
    used = set()
    for e in exprs:
        used |= IntervalFunction(ca.Function("f", [x], [e])).ops
    missing = SUPPORTED_OPS - used - {"ASSIGN"}  # ASSIGN only appears in Functions that copy an input to an output
    assert not missing, f"no test expression uses {sorted(missing)}"


def _random_boxes(rng, n, dim):
    centre = rng.uniform(-3, 3, (n, dim))
    half = 10.0 ** rng.uniform(-6, 0.3, (n, dim))
    return centre - half, centre + half


def test_expressions_enclose_float_samples():
    rng = np.random.default_rng(RNG_SEED + 2)
    x, exprs = _expressions()
    for e in exprs:
        fun = ca.Function("f", [x], [e])
        lo, hi = _random_boxes(rng, 60, 3)
        out = IntervalFunction(fun)((lo, hi))[0]
        assert not (np.isnan(out.lo).any() or np.isnan(out.hi).any()), e
        t = rng.uniform(0, 1, (60, 40, 3))
        t[:, :8] = np.array(np.meshgrid([0, 1], [0, 1], [0, 1])).reshape(3, -1).T  # the corners
        samples = np.clip(lo[:, None] + t * (hi - lo)[:, None], lo[:, None], hi[:, None])
        vals = np.asarray(fun.map(samples.shape[0] * samples.shape[1])(samples.reshape(-1, 3).T)).reshape(60, 40)
        ok = np.isnan(vals) | ((out.lo <= vals) & (vals <= out.hi))  # NaN: outside the domain, checked below
        assert ok.all(), (str(e), np.argwhere(~ok)[:3])
        # a NaN sample means the function is undefined somewhere in the box: the enclosure must then be unbounded
        undefined = np.isnan(vals).any(axis=1)
        assert ((out.lo[undefined, 0] == -np.inf) & (out.hi[undefined, 0] == np.inf)).all(), str(e)


def test_expressions_enclose_arb_values():
    rng = np.random.default_rng(RNG_SEED + 3)
    x, exprs = _expressions()
    checked = 0
    for e in exprs:
        fun = ca.Function("f", [x], [e])
        lo, hi = _random_boxes(rng, 12, 3)
        lo[:4] = hi[:4] = rng.uniform(-3, 3, (4, 3))  # points: the arb ball itself must lie inside
        out = IntervalFunction(fun)((lo, hi))[0]
        for i in range(lo.shape[0]):
            for t in rng.uniform(0, 1, (6, 3)):
                p = np.clip(lo[i] + t * (hi[i] - lo[i]), lo[i], hi[i])
                try:
                    v = arb_eval(fun, p)[0]
                except Undecided:
                    continue
                if v.is_nan():
                    assert out.lo[i, 0] == -np.inf and out.hi[i, 0] == np.inf
                    continue
                assert inside(v, out.lo[i, 0], out.hi[i, 0]), (str(e), p, v, out.lo[i, 0], out.hi[i, 0])
                checked += 1
    assert checked > 1500


def test_unbounded_and_undefined_arguments_give_no_nan():
    x, exprs = _expressions()
    lo = np.array([[-np.inf, 0.0, 1.0], [0.0, -np.inf, -np.inf], [-1e308, 1e308, 0.0], [0.0, 0.0, 0.0]])
    hi = np.array([[np.inf, 0.0, 2.0], [0.0, np.inf, np.inf], [1e308, np.inf, 0.0], [0.0, 0.0, 0.0]])
    for e in exprs:
        out = IntervalFunction(ca.Function("f", [x], [e]))((lo, hi))[0]
        assert not (np.isnan(out.lo).any() or np.isnan(out.hi).any()), str(e)
        assert (out.lo <= out.hi).all() and (out.lo < np.inf).all() and (out.hi > -np.inf).all(), str(e)


# ---------------------------------------------------------------------------------------------------------------
# specific rules

def _f(expr_of, dim=1):
    x = ca.SX.sym("x", dim)
    return IntervalFunction(ca.Function("f", [x], [expr_of(x)]))


def test_division_by_interval_containing_zero_and_domain_errors_are_whole_line():
    lo, hi = np.array([[-1.0], [0.0], [-2.0], [1.0]]), np.array([[1.0], [1.0], [-1.0], [2.0]])
    for expr in (lambda x: 1 / x, lambda x: 3 / x, lambda x: ca.sqrt(x), lambda x: ca.log(x)):
        out = _f(expr)((lo, hi))[0]
        assert out.lo[3, 0] > -np.inf and out.hi[3, 0] < np.inf
    inv = _f(lambda x: 1 / x)((lo, hi))[0]
    assert (inv.lo[:2, 0] == -np.inf).all() and (inv.hi[:2, 0] == np.inf).all()
    sq = _f(lambda x: ca.sqrt(x))((lo, hi))[0]
    assert sq.lo[0, 0] == -np.inf and sq.hi[2, 0] == np.inf and sq.lo[1, 0] == 0.0
    lg = _f(lambda x: ca.log(x))((lo, hi))[0]
    assert lg.lo[1, 0] == -np.inf and lg.hi[1, 0] < 1e-300 and lg.lo[0, 0] == -np.inf and lg.hi[0, 0] == np.inf


def test_exact_results_stay_exact():
    # 1 - x^2 at x = 1 is exactly 0, so the square root is defined (not [-inf, inf])
    out = _f(lambda x: ca.sqrt(1 - x ** 2))(([[0.0]], [[1.0]]))[0]
    assert out.lo[0, 0] == 0.0 and 1.0 <= out.hi[0, 0] < 1.0 + 1e-15
    norm = _f(lambda x: ca.sqrt(x[0] ** 2 + x[1] ** 2), 2)(([[-1.0, -1.0]], [[1.0, 1.0]]))[0]
    assert norm.lo[0, 0] == 0.0
    assert _f(lambda x: 0.5 * x + 0.25)(([[1.0]], [[1.0]]))[0].lo[0, 0] == 0.75


def test_same_operand_has_no_dependency_problem_but_longer_expressions_do():
    box = ([[-1.0]], [[1.0]])
    sq = _f(lambda x: x * x)(box)[0]
    assert (sq.lo[0, 0], sq.hi[0, 0]) == (0.0, 1.0)
    diff = _f(lambda x: x - x)(box)[0]
    assert (diff.lo[0, 0], diff.hi[0, 0]) == (0.0, 0.0)
    dep = _f(lambda x: x * (x + 0) - x)(([[0.0]], [[1.0]]))[0]  # true range [-0.25, 0]: overestimated
    assert dep.lo[0, 0] <= -1.0 and dep.hi[0, 0] >= 1.0


def test_interval_booleans_and_if_else():
    f = _f(lambda x: ca.vertcat(x[0] < x[1], x[0] <= x[1], x[0] == x[1], x[0] != x[1],
                                 ca.if_else(x[0] < x[1], 1.0, 2.0)), 2)
    lo = np.array([[0.0, 2.0], [3.0, 0.0], [0.0, 0.5], [1.0, 1.0]])
    hi = np.array([[1.0, 3.0], [4.0, 1.0], [1.0, 1.5], [1.0, 1.0]])
    out = f((lo, hi))[0]
    assert out.lo[0].tolist() == [1, 1, 0, 1, 1] and out.hi[0].tolist() == [1, 1, 0, 1, 1]
    assert out.lo[1].tolist() == [0, 0, 0, 1, 2] and out.hi[1].tolist() == [0, 0, 0, 1, 2]
    assert out.lo[2].tolist() == [0, 0, 0, 0, 1] and out.hi[2].tolist() == [1, 1, 1, 1, 2]  # fused if_else
    assert out.lo[3].tolist() == [0, 1, 1, 0, 2] and out.hi[3].tolist() == [0, 1, 1, 0, 2]


def test_powers_including_negative_bases():
    # CasADi writes x^3 as x * sq(x) (recognised: no dependency problem), x^-2 as 1/sq(x), x^0.5 as sqrt(x);
    # constpow with other exponents and pow with a variable exponent keep the power
    x = ca.SX.sym("x", 2)
    f = IntervalFunction(ca.Function("f", [x], [ca.vertcat(x[0] ** 3, x[0] ** -2, ca.constpow(x[0], -3),
                                                          ca.power(x[0], x[1]), x[0] ** 0.5, ca.constpow(x[0], 5))]))
    out = f(([[-2.0, 3.0], [-3.0, -2.0], [-3.0, 0.5]], [[-1.0, 3.0], [2.0, -2.0], [-2.0, 0.5]]))[0]
    assert -8.01 < out.lo[0, 0] <= -8 and -1 <= out.hi[0, 0] < -0.99
    assert -27.01 < out.lo[1, 0] <= -27 and 8 <= out.hi[1, 0] < 8.01  # not [-27, 18] as x * sq(x) would give
    assert 0.24 < out.lo[0, 1] <= 0.25 and 1 <= out.hi[0, 1] < 1.01
    assert -1.01 < out.lo[0, 2] <= -1 and -0.125 <= out.hi[0, 2] < -0.12
    assert -8.01 < out.lo[0, 3] <= -8 and -1 <= out.hi[0, 3] < -0.99  # pow(x, 3), integer at run time
    assert -32.01 < out.lo[0, 5] <= -32 and -1 <= out.hi[0, 5] < -0.99
    assert (out.lo[1, 1], out.hi[1, 1]) == (-np.inf, np.inf)  # 1/sq(x) with 0 in sq(x)
    assert (out.lo[1, 2], out.hi[1, 2]) == (-np.inf, np.inf)  # x^-3 across 0
    assert 0.1 < out.lo[1, 3] and out.hi[1, 3] == np.inf  # pow(x, -2) across 0: [1/9, inf]
    assert (out.lo[2, 3], out.hi[2, 3]) == (-np.inf, np.inf)  # negative base, non-integer exponent: undefined
    assert (out.lo[0, 4], out.hi[0, 4]) == (-np.inf, np.inf)


def test_unsupported_operation_is_named():
    x = ca.SX.sym("x", 2)
    with pytest.raises(ValueError, match="ATAN2"):
        IntervalFunction(ca.Function("f", [x], [ca.atan2(x[0], x[1])]))
    with pytest.raises(ValueError, match="ERF"):
        IntervalFunction(ca.Function("f", [x], [ca.erf(x[0])]))


def test_inputs_and_outputs():
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p")
    fun = ca.Function("f", [x, p], [ca.vertcat(p * x[0], x[1]), ca.sparsify(ca.DM([[0, 1]])) * x[0]])
    f = IntervalFunction(fun)
    lo, hi = np.array([[1.0, 2.0], [0.0, -1.0]]), np.array([[2.0, 3.0], [1.0, 1.0]])
    out0, out1 = f((lo, hi), np.array([2.0]))
    assert out0.lo.shape == (2, 2) and out1.lo.shape == (2, 2)
    assert out0.lo[0].tolist()[1] == 2.0 and out1.hi[:, 0].tolist() == [0.0, 0.0] and out1.hi[0, 1] >= 2.0
    mx = ca.MX.sym("y", 2)
    assert IntervalFunction(ca.Function("g", [mx], [ca.sin(mx[0]) * mx[1]])).ops >= {"SIN", "MUL"}
    with pytest.raises(ValueError, match="lo > hi"):
        f((hi, lo), 1.0)
    with pytest.raises(ValueError, match="NaN"):
        f((np.full((1, 2), np.nan), hi), 1.0)
    with pytest.raises(ValueError, match="nonzeros"):
        f((lo[:, :1], hi[:, :1]), 1.0)
    with pytest.raises(ValueError, match="1 inputs given, the Function has 2"):
        f((lo, hi))
    with pytest.raises(ValueError, match="casadi.Function"):
        IntervalFunction(lambda z: z)


def test_interval_helpers_and_op_names():
    iv = Interval(np.array([-1.0, 2.0, -np.inf]), np.array([1.0, 3.0, np.inf]))
    assert iv.mid.tolist() == [0.0, 2.5, 0.0] and iv.contains([0.0, 2.0, 5.0]).all()
    assert op_name(ca.OP_SIN) == "SIN" and "IF_ELSE_ZERO" in DISCONTINUOUS_OPS
    assert not _f(lambda x: ca.if_else(x > 0, x, -x)).continuous and _f(lambda x: ca.fabs(x)).continuous
