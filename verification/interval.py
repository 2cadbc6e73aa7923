"""Rigorous interval evaluation of a CasADi SX ``Function`` over many boxes at once.

``IntervalFunction(fun)(lo, hi)`` walks the instruction list of ``fun`` once per call and evaluates every
operation on interval arrays ``[lo, hi]`` (one entry per box, numpy-vectorised over the boxes). The result
encloses, for every box, the set of values that the real-number function denoted by the instruction list takes
on the box: the constants of the list are taken as the float64 values stored in it (a constant CasADi folded
when the expression was built, such as ``sin(0.3)``, is the rounded value CasADi computed).

Why the enclosure is rigorous
-----------------------------
Every operation returns an interval that contains the exact real image of its argument intervals:

- ``+ - * / sqrt`` are correctly rounded in IEEE 754 double precision (round to nearest), so the exact real
  result lies strictly between the neighbours of the computed float: ``np.nextafter(r, -inf) <= exact <=
  np.nextafter(r, inf)``. Lower endpoints are moved one float down and upper endpoints one float up. Sums and
  differences use the error-free transformation TwoSum, ``a + b = s + e`` exactly, and move an endpoint only if
  ``e`` says the rounded sum ``s`` is on the wrong side, so exact results (``1 - 1``, ``0 + 0``) stay exact.
  A product or quotient is moved unless the signs of the operands prove that a zero result is exact. Negation,
  doubling (``TWICE``), ``fabs``, ``fmin``, ``fmax``, ``floor``, ``ceil``, ``sign`` and ``fmod`` are exact;
  an overflow to ``inf`` of a lower endpoint is replaced by the largest float.
- The elementary functions (exp, log, sin, cos, tan, tanh, atan, sinh, cosh, asin, acos, asinh, acosh, atanh,
  expm1, log1p, pow, hypot) come from numpy, which does not promise correct rounding. Their results are
  widened by ``ULPS`` floats in each direction (``ULPS = 4``). The assumption is that numpy's result is within
  ``ULPS`` floats of the exact value at every float argument. Each of these functions is monotone on the
  pieces where it is evaluated (sin and cos between consecutive multiples of pi/2, cosh and even powers on
  either side of 0, pow in each argument for a positive base), so its range on an interval is the hull of its
  values at the endpoints of the pieces plus the exact extreme values (``+-1`` for sin/cos, ``1`` for cosh,
  ``0`` for even powers) where the interval may contain an extremum. Whether ``[lo, hi]`` contains a point
  ``k pi/2`` is decided with the two floats bracketing pi/2, so a doubtful case counts as contained (which only
  widens). Results are clipped to the known range of the function (``|sin| <= 1``, ``exp >= 0``, ...).
  tests/verification/test_interval.py checks the ULPS assumption against python-flint's ``arb`` ball
  arithmetic (200-bit, rigorous): at about 1300 points per function (uniform, tiny, large up to 1e5, and the
  floats next to multiples of pi/2) the exact value must lie in the widened result, for numpy's array and
  scalar code paths, and on 150 random boxes per function the exact values at endpoints, interior points and
  interior extrema must lie in the enclosure. ``bench/interval_speed.py`` prints the largest error measured
  (about 1 ulp, tanh, with numpy 2.4 on x86-64 with AVX-512).
- Division by an interval containing 0, and any operation whose argument interval is not entirely inside its
  domain (``sqrt`` or ``log`` of an interval reaching below 0, ``pow`` of a negative base with a non-integer
  exponent, ``asin`` beyond [-1, 1], ...), returns ``[-inf, inf]``: NaN never appears, and an undefined value
  is never silently dropped. Values at the edge of a domain that C defines as infinite (``log(0) = -inf``,
  ``atanh(1) = inf``, ``pow(0, -1) = inf``) are kept as infinite endpoints.
- Comparisons and logical operations return interval booleans: ``[1, 1]`` (certainly true), ``[0, 0]``
  (certainly false) or ``[0, 1]`` (undecided); ``if_else_zero(c, x)`` is then ``x``, ``0`` or the hull of
  both.

The dependency problem
----------------------
Interval arithmetic treats every occurrence of a variable as independent: ``x - x`` on ``[0, 1]`` would be
``[-1, 1]`` and ``x * x`` on ``[-1, 1]`` would be ``[-1, 1]``. CasADi already writes ``x * x`` as ``sq(x)``,
which is evaluated tightly (``[0, 1]``), and an instruction whose two operands are the same value
(``x - x``, ``x / x``, ``x + x``, ``x * x``) is recognised here, but any longer expression in which a variable
occurs more than once is overestimated, by an amount proportional to the box width. The mean-value form in
``ncskit.verification.box_function`` reduces the overestimate to the square of the width.

Examples
--------
>>> import casadi as ca
>>> x = ca.SX.sym("x")
>>> fun = ca.Function("f", [x], [ca.sin(x) + x ** 2])
>>> box = IntervalFunction(fun)(([[0.0], [1.0]], [[0.5], [2.0]]))[0]
>>> bool(box.lo[0, 0] <= 0.0 and box.hi[0, 0] >= 0.25 + float(np.sin(0.5)))
True
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca
import numpy as np

__all__ = ["Interval", "IntervalFunction", "interval_eval", "op_name", "ULPS", "DISCONTINUOUS_OPS",
           "SUPPORTED_OPS"]

ULPS = 4
"""Floats by which every numpy elementary-function result is widened on each side (see the module docstring)."""

_INF = np.inf
_MAX = np.finfo(float).max
_HALF_PI_LO = 1.5707963267948966  # the float nearest pi/2; it lies below pi/2
_HALF_PI_HI = float(np.nextafter(_HALF_PI_LO, _INF))
_PI_HI = float(np.nextafter(np.pi, _INF))  # np.pi lies below pi
_TRIG_LIMIT = 2.0 ** 20
"""Beyond this magnitude sin and cos return [-1, 1] and tan [-inf, inf] (no monotone piece is looked for)."""


def op_name(op: int) -> str:
    """Name of a CasADi operation code.

    Parameters
    ----------
    op : int
        An ``casadi.OP_*`` code, as returned by ``Function.instruction_id``.

    Returns
    -------
    str
        The constant's name without the ``OP_`` prefix (``"SIN"``), or ``"op <code>"`` if unknown.

    Examples
    --------
    >>> import casadi as ca
    >>> op_name(ca.OP_SIN)
    'SIN'
    """
    return _OP_NAMES.get(op, f"op {op}")


_OP_NAMES = {getattr(ca, k): k[3:] for k in dir(ca) if k.startswith("OP_") and isinstance(getattr(ca, k), int)}


@dataclass(frozen=True)
class Interval:
    """Arrays of interval endpoints: ``lo <= value <= hi`` elementwise.

    Parameters
    ----------
    lo, hi : ndarray
        Lower and upper endpoints, same shape, never NaN; ``lo`` may be ``-inf`` and ``hi`` ``+inf``.

    Examples
    --------
    >>> box = Interval(np.array([0.0, 1.0]), np.array([1.0, 3.0]))
    >>> box.width.tolist(), bool(box.contains(np.array([0.5, 2.0])).all())
    ([1.0, 2.0], True)
    """

    lo: np.ndarray
    hi: np.ndarray

    @property
    def width(self) -> np.ndarray:
        """``hi - lo`` (rounded to nearest; for reporting, not for proofs)."""
        return self.hi - self.lo

    @property
    def mid(self) -> np.ndarray:
        """A float inside every interval (``lo + (hi - lo) / 2``, clipped; 0 where the interval is unbounded)."""
        with np.errstate(all="ignore"):
            m = self.lo + 0.5 * (self.hi - self.lo)
        m = np.where(np.isfinite(m), m, np.where(np.isfinite(self.lo), self.lo, np.where(np.isfinite(self.hi), self.hi, 0.0)))
        return np.clip(m, self.lo, self.hi)

    def contains(self, x) -> np.ndarray:
        """Elementwise ``lo <= x <= hi``.

        Parameters
        ----------
        x : array_like
            Values broadcastable to the interval's shape.

        Returns
        -------
        ndarray of bool

        Examples
        --------
        >>> Interval(np.array([0.0]), np.array([1.0])).contains([1.5]).tolist()
        [False]
        """
        x = np.asarray(x, float)
        return (self.lo <= x) & (x <= self.hi)


# ----------------------------------------------------------------------------------------------------------------
# outward rounding

def _dn(x):
    return np.nextafter(x, -_INF)


def _up(x):
    return np.nextafter(x, _INF)


def _dnk(x, k=ULPS):
    for _ in range(k):
        x = np.nextafter(x, -_INF)
    return x


def _upk(x, k=ULPS):
    for _ in range(k):
        x = np.nextafter(x, _INF)
    return x


def _two_sum(a, b):
    """``s = fl(a + b)`` and the exact error ``e`` with ``a + b = s + e`` (NaN where s or the inputs are infinite)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _sum_dn(a, b):
    s, e = _two_sum(a, b)
    return np.where(e >= 0, s, _dn(s))  # e NaN (overflow, infinities) -> rounded down, which is safe


def _sum_up(a, b):
    s, e = _two_sum(a, b)
    return np.where(e <= 0, s, _up(s))


_SPLIT = 134217729.0  # 2^27 + 1 (Veltkamp splitting)


def _short(x):
    """Whether x has at most 26 significant bits and a moderate exponent, so that a product of two such is exact."""
    c = _SPLIT * x
    high = c - (c - x)
    ax = np.abs(x)
    return (high == x) & (ax < 2.0 ** 480) & ((ax > 2.0 ** -480) | (x == 0))


def _lo_finite(x):
    """A lower endpoint that overflowed to +inf is replaced by the largest float (the exact value is finite)."""
    return np.where(x == _INF, _MAX, x)


def _hi_finite(x):
    return np.where(x == -_INF, -_MAX, x)


def _undefined_where(bad, lo, hi):
    """[-inf, inf] where ``bad`` (the argument is not inside the operation's domain)."""
    return np.where(bad, -_INF, lo), np.where(bad, _INF, hi)


def _no_nan(lo, hi):
    return np.where(np.isnan(lo), -_INF, lo), np.where(np.isnan(hi), _INF, hi)


def _mig_mag(lo, hi):
    """Smallest and largest |x| over [lo, hi]."""
    mig = np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))
    return mig, np.maximum(-lo, hi)


# ----------------------------------------------------------------------------------------------------------------
# arithmetic

def _add(al, ah, bl, bh):
    return _sum_dn(al, bl), _sum_up(ah, bh)


def _sub(al, ah, bl, bh):
    return _sum_dn(al, -bh), _sum_up(ah, -bl)


def _neg(al, ah):
    return -ah, -al


def _twice(al, ah):
    return _lo_finite(2.0 * al), _hi_finite(2.0 * ah)


def _round_product(lo, hi, al, ah, bl, bh):
    """Outward rounding of the min/max of endpoint products or quotients (same sign rules for both).

    A zero result is kept exact where the signs prove the exact value cannot be negative (for the lower endpoint)
    or positive (for the upper endpoint); an underflow to zero is otherwise rounded outward like any result.
    """
    lo_r, hi_r = _dn(lo), _up(hi)
    zl, zh = lo == 0, hi == 0
    if zl.any():
        neg_possible = ((al < 0) & (bh > 0)) | ((ah > 0) & (bl < 0))
        lo_r = np.where(zl & ~neg_possible, 0.0, lo_r)
    if zh.any():
        pos_possible = ((al < 0) & (bl < 0)) | ((ah > 0) & (bh > 0))
        hi_r = np.where(zh & ~pos_possible, 0.0, hi_r)
    return lo_r, hi_r


def _mul(al, ah, bl, bh):
    p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
    # fmin/fmax skip 0 * inf (NaN): an endpoint 0 times an unbounded side contributes 0, and 0 is then in the
    # hull of the other products unless all four are NaN ([0, 0] times [-inf, inf])
    lo = np.fmin(np.fmin(p1, p2), np.fmin(p3, p4))
    hi = np.fmax(np.fmax(p1, p2), np.fmax(p3, p4))
    lo, hi = _round_product(lo, hi, al, ah, bl, bh)
    return np.where(np.isnan(lo), 0.0, lo), np.where(np.isnan(hi), 0.0, hi)


def _div(al, ah, bl, bh):
    zero_in = (bl <= 0) & (bh >= 0)
    q1, q2, q3, q4 = al / bl, al / bh, ah / bl, ah / bh
    lo = np.fmin(np.fmin(q1, q2), np.fmin(q3, q4))  # fmin: inf/inf (NaN) is covered by the other quotients
    hi = np.fmax(np.fmax(q1, q2), np.fmax(q3, q4))
    lo, hi = _round_product(lo, hi, al, ah, bl, bh)
    return _no_nan(*_undefined_where(zero_in, lo, hi))


def _power_of_two(c: float) -> bool:
    m, e = np.frexp(c)
    return bool(abs(m) == 0.5 and abs(e) < 1000)


def _scale(c: float):
    """x -> c x for a constant float c (exact for a power of two unless the result is tiny)."""
    if c == 0:
        return lambda xl, xh: (np.zeros_like(xl), np.zeros_like(xh))
    if _power_of_two(c):
        def op(xl, xh):
            lo, hi = (c * xl, c * xh) if c > 0 else (c * xh, c * xl)
            return (_lo_finite(np.where(np.abs(lo) < 2.0 ** -1000, _dn(lo), lo)),  # tiny: maybe subnormal, inexact
                    _hi_finite(np.where(np.abs(hi) < 2.0 ** -1000, _up(hi), hi)))
        return op

    def op(xl, xh):
        xl, xh = (xl, xh) if c > 0 else (xh, xl)
        return np.where(xl == 0, 0.0, _dn(c * xl)), np.where(xh == 0, 0.0, _up(c * xh))
    return op


def _divide_by(c: float):
    """x -> x / c for a constant float c != 0."""
    if _power_of_two(c):
        return _scale(1.0 / c)

    def op(xl, xh):
        xl, xh = (xl, xh) if c > 0 else (xh, xl)
        return np.where(xl == 0, 0.0, _dn(xl / c)), np.where(xh == 0, 0.0, _up(xh / c))
    return op


def _inv(al, ah):
    return _div(1.0, 1.0, al, ah)


def _sq(al, ah):
    mig, mag = _mig_mag(al, ah)
    lo, hi = mig * mig, mag * mag
    # exact for short endpoints (so that 1 - x^2 is exactly 0 at x = 1)
    return np.where(_short(mig), lo, np.maximum(_dn(lo), 0.0)), np.where(_short(mag), hi, _up(hi))


def _sqrt_round(x, rounding):
    r = np.sqrt(x)
    return np.where(_short(r) & (r * r == x), r, rounding(r))  # r * r is exact for a short r


def _sqrt(al, ah):
    lo = np.maximum(_sqrt_round(np.maximum(al, 0.0), _dn), 0.0)
    hi = _sqrt_round(np.maximum(ah, 0.0), _up)
    return _undefined_where(al < 0, lo, hi)


def _fabs(al, ah):
    mig, mag = _mig_mag(al, ah)
    return mig, mag


def _fmin(al, ah, bl, bh):
    return np.minimum(al, bl), np.minimum(ah, bh)


def _fmax(al, ah, bl, bh):
    return np.maximum(al, bl), np.maximum(ah, bh)


def _sign(al, ah):
    return np.sign(al), np.sign(ah)


def _floor(al, ah):
    return np.floor(al), np.floor(ah)


def _ceil(al, ah):
    return np.ceil(al), np.ceil(ah)


def _copysign(al, ah, bl, bh):
    mig, mag = _mig_mag(al, ah)
    lo = np.where(bl > 0, mig, -mag)
    hi = np.where(bh < 0, -mig, mag)
    return lo, hi


def _fmod(al, ah, bl, bh):
    """fmod(x, y) = x - trunc(x / y) y (exact in IEEE): |result| < |y|, |result| <= |x|, sign of x."""
    _, ymag = _mig_mag(bl, bh)
    lo = np.where(al >= 0, 0.0, np.maximum(al, -ymag))
    hi = np.where(ah <= 0, 0.0, np.minimum(ah, ymag))
    # a constant y and an x range without a jump of fmod: fmod is x - k y there, increasing
    c = np.abs(bl)
    with np.errstate(all="ignore"):
        rl, rh = np.fmod(al, c), np.fmod(ah, c)
    one_piece = (bl == bh) & ((al >= 0) | (ah <= 0)) & (ah - al < c) & (rl <= rh)
    lo = np.where(one_piece, rl, lo)
    hi = np.where(one_piece, rh, hi)
    return _undefined_where((bl <= 0) & (bh >= 0), lo, hi)


# ----------------------------------------------------------------------------------------------------------------
# elementary functions (numpy, widened by ULPS floats)

def _increasing(fn, lo_clip=-_INF, hi_clip=_INF, dom_lo=-_INF, dom_hi=_INF):
    """Monotone increasing fn, argument domain [dom_lo, dom_hi] (fn is finite or +-inf there, never NaN)."""
    if dom_lo == -_INF and dom_hi == _INF:
        def op(al, ah):
            return np.clip(_dnk(fn(al)), lo_clip, hi_clip), np.clip(_upk(fn(ah)), lo_clip, hi_clip)
        return op

    def op(al, ah):
        lo = np.clip(_dnk(fn(np.maximum(al, dom_lo))), lo_clip, hi_clip)
        hi = np.clip(_upk(fn(np.minimum(ah, dom_hi))), lo_clip, hi_clip)
        return _undefined_where((al < dom_lo) | (ah > dom_hi), lo, hi)
    return op


def _decreasing(fn, lo_clip, hi_clip, dom_lo, dom_hi):
    def op(al, ah):
        lo = np.clip(_dnk(fn(np.minimum(ah, dom_hi))), lo_clip, hi_clip)
        hi = np.clip(_upk(fn(np.maximum(al, dom_lo))), lo_clip, hi_clip)
        return _undefined_where((al < dom_lo) | (ah > dom_hi), lo, hi)
    return op


def _cosh(al, ah):
    mig, mag = _mig_mag(al, ah)
    return np.maximum(_dnk(np.cosh(mig)), 1.0), _upk(np.cosh(mag))


def _half_pi_multiples(al, ah):
    """Integers k_lo <= k_hi such that every k pi/2 in [al, ah] has k in [k_lo, k_hi] (a superset)."""
    t_lo = np.where(al >= 0, _dn(al / _HALF_PI_HI), _dn(al / _HALF_PI_LO))
    t_hi = np.where(ah >= 0, _up(ah / _HALF_PI_LO), _up(ah / _HALF_PI_HI))
    return np.ceil(t_lo), np.floor(t_hi)


def _has_residue(k_lo, k_hi, r):
    """Whether [k_lo, k_hi] contains an integer = r (mod 4)."""
    first = k_lo + np.mod(r - k_lo, 4.0)
    return first <= k_hi


def _periodic(fn, max_residue, min_residue):
    """sin (extrema at k = 1, 3 mod 4 in units of pi/2) or cos (k = 0, 2 mod 4), monotone between them."""
    def op(al, ah):
        with np.errstate(all="ignore"):
            fl, fh = fn(al), fn(ah)
        lo = np.maximum(_dnk(np.minimum(fl, fh)), -1.0)
        hi = np.minimum(_upk(np.maximum(fl, fh)), 1.0)
        k_lo, k_hi = _half_pi_multiples(al, ah)
        hi = np.where(_has_residue(k_lo, k_hi, max_residue), 1.0, hi)
        lo = np.where(_has_residue(k_lo, k_hi, min_residue), -1.0, lo)
        far = ~((np.abs(al) <= _TRIG_LIMIT) & (np.abs(ah) <= _TRIG_LIMIT))
        return np.where(far, -1.0, lo), np.where(far, 1.0, hi)
    return op


def _tan(al, ah):
    with np.errstate(all="ignore"):
        lo, hi = _dnk(np.tan(al)), _upk(np.tan(ah))
    k_lo, k_hi = _half_pi_multiples(al, ah)
    pole = _has_residue(k_lo, k_hi, 1.0) | _has_residue(k_lo, k_hi, 3.0)
    far = ~((np.abs(al) <= _TRIG_LIMIT) & (np.abs(ah) <= _TRIG_LIMIT))
    return _no_nan(*_undefined_where(pole | far, lo, hi))


def _pow(al, ah, bl, bh):
    """x^y: an integer constant exponent for any base, otherwise corners for a base >= 0."""
    with np.errstate(all="ignore"):
        # positive base: monotone in each argument, so the range is the hull of the four corners
        corners = [np.power(np.maximum(x, 0.0), y) for x in (al, ah) for y in (bl, bh)]
        lo = np.maximum(_dnk(np.minimum(np.minimum(corners[0], corners[1]), np.minimum(corners[2], corners[3]))), 0.0)
        hi = _upk(np.maximum(np.maximum(corners[0], corners[1]), np.maximum(corners[2], corners[3])))
        lo, hi = _undefined_where(al < 0, lo, hi)
        # integer exponent n (degenerate y): any base
        n = bl
        integer = (bl == bh) & (np.floor(n) == n) & (np.abs(n) < 2.0 ** 53)
        if integer.any():
            ilo, ihi = _int_pow(al, ah, np.where(integer, n, 0.0))
            lo = np.where(integer, ilo, lo)
            hi = np.where(integer, ihi, hi)
    return _no_nan(lo, hi)


def _int_pow(al, ah, n):
    even = np.mod(n, 2.0) == 0
    mig, mag = _mig_mag(al, ah)
    zero_in = (al <= 0) & (ah >= 0)
    # even n: a function of |x|, increasing for n > 0, decreasing for n < 0
    e_lo = np.where(n > 0, np.power(mig, n), np.power(mag, n))
    e_hi = np.where(n > 0, np.power(mag, n), np.power(mig, n))
    # odd n: increasing for n > 0; for n < 0 decreasing on each side of 0 (undefined across 0)
    o_lo = np.where(n > 0, np.power(al, n), np.power(ah, n))
    o_hi = np.where(n > 0, np.power(ah, n), np.power(al, n))
    lo = np.where(even, np.maximum(_dnk(e_lo), 0.0), _dnk(o_lo))
    hi = np.where(even, _upk(e_hi), _upk(o_hi))
    lo, hi = _undefined_where(~even & (n < 0) & zero_in, lo, hi)
    return np.where(n == 0, 1.0, lo), np.where(n == 0, 1.0, hi)


def _const_pow(y: float):
    """x -> x^y for a constant exponent y (CONSTPOW)."""
    if y == 0:
        return lambda xl, xh: (np.ones_like(xl), np.ones_like(xh))
    if y == 1:
        return lambda xl, xh: (xl, xh)
    if y == 2:
        return _sq
    integer = float(y).is_integer() and abs(y) < 2.0 ** 53
    even = integer and y % 2 == 0

    def op(xl, xh):
        with np.errstate(all="ignore"):
            if even:
                mig, mag = _mig_mag(xl, xh)
                a, b = (mig, mag) if y > 0 else (mag, mig)
                return np.maximum(_dnk(np.power(a, y)), 0.0), _upk(np.power(b, y))
            if integer:
                if y > 0:
                    return _dnk(np.power(xl, y)), _upk(np.power(xh, y))
                lo, hi = _dnk(np.power(xh, y)), _upk(np.power(xl, y))
                return _undefined_where((xl <= 0) & (xh >= 0), lo, hi)
            a, b = (xl, xh) if y > 0 else (xh, xl)
            lo = np.maximum(_dnk(np.power(np.maximum(a, 0.0), y)), 0.0)
            hi = _upk(np.power(np.maximum(b, 0.0), y))
            return _undefined_where(xl < 0, lo, hi)
    return op


_CUBE = _const_pow(3.0)


def _hypot(al, ah, bl, bh):
    amig, amag = _mig_mag(al, ah)
    bmig, bmag = _mig_mag(bl, bh)
    return np.maximum(_dnk(np.hypot(amig, bmig)), 0.0), _upk(np.hypot(amag, bmag))


# ----------------------------------------------------------------------------------------------------------------
# interval booleans

def _truth(al, ah):
    """[t_lo, t_hi] of ``x != 0``."""
    certainly = (al > 0) | (ah < 0)
    possibly = ~((al == 0) & (ah == 0))
    return certainly.astype(float), possibly.astype(float)


def _bool(certain, possible):
    return certain.astype(float), (certain | possible).astype(float)


def _lt(al, ah, bl, bh):
    return _bool(ah < bl, al < bh)


def _le(al, ah, bl, bh):
    return _bool(ah <= bl, al <= bh)


def _eq(al, ah, bl, bh):
    return _bool((al == ah) & (bl == bh) & (al == bl), (al <= bh) & (bl <= ah))


def _ne(al, ah, bl, bh):
    lo, hi = _eq(al, ah, bl, bh)
    return 1.0 - hi, 1.0 - lo


def _not(al, ah):
    lo, hi = _truth(al, ah)
    return 1.0 - hi, 1.0 - lo


def _and(al, ah, bl, bh):
    a, b = _truth(al, ah), _truth(bl, bh)
    return np.minimum(a[0], b[0]), np.minimum(a[1], b[1])


def _or(al, ah, bl, bh):
    a, b = _truth(al, ah), _truth(bl, bh)
    return np.maximum(a[0], b[0]), np.maximum(a[1], b[1])


def _if_else_zero(cl, ch, xl, xh):
    t_lo, t_hi = _truth(cl, ch)
    lo = np.where(t_lo == 1, xl, np.where(t_hi == 0, 0.0, np.minimum(xl, 0.0)))
    hi = np.where(t_lo == 1, xh, np.where(t_hi == 0, 0.0, np.maximum(xh, 0.0)))
    return lo, hi


_UNARY: dict[int, Callable] = {
    ca.OP_NEG: _neg, ca.OP_TWICE: _twice, ca.OP_SQ: _sq, ca.OP_INV: _inv, ca.OP_SQRT: _sqrt,
    ca.OP_FABS: _fabs, ca.OP_SIGN: _sign, ca.OP_FLOOR: _floor, ca.OP_CEIL: _ceil, ca.OP_NOT: _not,
    ca.OP_EXP: _increasing(np.exp, lo_clip=0.0),
    ca.OP_LOG: _increasing(np.log, dom_lo=0.0),
    ca.OP_EXPM1: _increasing(np.expm1, lo_clip=-1.0),
    ca.OP_LOG1P: _increasing(np.log1p, dom_lo=-1.0),
    ca.OP_SIN: _periodic(np.sin, 1.0, 3.0),
    ca.OP_COS: _periodic(np.cos, 0.0, 2.0),
    ca.OP_TAN: _tan,
    ca.OP_TANH: _increasing(np.tanh, lo_clip=-1.0, hi_clip=1.0),
    ca.OP_ATAN: _increasing(np.arctan, lo_clip=-_HALF_PI_HI, hi_clip=_HALF_PI_HI),
    ca.OP_SINH: _increasing(np.sinh),
    ca.OP_COSH: _cosh,
    ca.OP_ASINH: _increasing(np.arcsinh),
    ca.OP_ASIN: _increasing(np.arcsin, lo_clip=-_HALF_PI_HI, hi_clip=_HALF_PI_HI, dom_lo=-1.0, dom_hi=1.0),
    ca.OP_ACOS: _decreasing(np.arccos, 0.0, _PI_HI, -1.0, 1.0),
    ca.OP_ACOSH: _increasing(np.arccosh, lo_clip=0.0, dom_lo=1.0),
    ca.OP_ATANH: _increasing(np.arctanh, dom_lo=-1.0, dom_hi=1.0),
}
_BINARY: dict[int, Callable] = {
    ca.OP_ADD: _add, ca.OP_SUB: _sub, ca.OP_MUL: _mul, ca.OP_DIV: _div, ca.OP_POW: _pow, ca.OP_CONSTPOW: _pow,
    ca.OP_FMIN: _fmin, ca.OP_FMAX: _fmax, ca.OP_COPYSIGN: _copysign, ca.OP_FMOD: _fmod, ca.OP_HYPOT: _hypot,
    ca.OP_LT: _lt, ca.OP_LE: _le, ca.OP_EQ: _eq, ca.OP_NE: _ne, ca.OP_AND: _and, ca.OP_OR: _or,
    ca.OP_IF_ELSE_ZERO: _if_else_zero,
}

SUPPORTED_OPS = frozenset(op_name(k) for k in (*_UNARY, *_BINARY, ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_ASSIGN))
"""Names of the CasADi operations ``IntervalFunction`` evaluates."""

DISCONTINUOUS_OPS = frozenset({"LT", "LE", "EQ", "NE", "NOT", "AND", "OR", "IF_ELSE_ZERO", "SIGN", "FLOOR", "CEIL",
                               "FMOD", "COPYSIGN"})
"""Operations that can make a function jump; a mean-value form is not valid for a function that uses them."""


def _same_operand(op):
    """An instruction whose two operands are the same value: evaluated without the dependency problem."""
    if op == ca.OP_MUL:
        return _sq
    if op == ca.OP_ADD:
        return _twice
    if op == ca.OP_SUB:
        return lambda al, ah: (np.zeros_like(al), np.zeros_like(ah))
    if op == ca.OP_DIV:
        return lambda al, ah: _undefined_where((al <= 0) & (ah >= 0), np.ones_like(al), np.ones_like(ah))
    return None


def _as_sx(fun: ca.Function) -> ca.Function:
    if not isinstance(fun, ca.Function):
        raise ValueError(f"fun = {fun!r}: expected a casadi.Function")
    if fun.is_a("SXFunction"):
        return fun
    try:
        return fun.expand()
    except RuntimeError as err:
        raise ValueError(f"fun = {fun.name()!r}: not an SX Function and cannot be expanded to one ({err})") from None


class IntervalFunction:
    """Interval extension of a CasADi SX Function, evaluated over many boxes at once.

    The instruction list is read once at construction; each call evaluates it on interval arrays with one entry per
    box. See the module docstring for why the result encloses the exact range.

    Parameters
    ----------
    fun : casadi.Function
        An SX Function (an MX Function is expanded to SX first). Every operation in it must be one of
        ``SUPPORTED_OPS``.

    Raises
    ------
    ValueError
        If ``fun`` is not a Function, cannot be expanded to SX, or uses an unsupported operation (named).

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x", 2)
    >>> f = IntervalFunction(ca.Function("f", [x], [x[0] * ca.exp(x[1])]))
    >>> out = f(([[-1.0, 0.0]], [[2.0, 1.0]]))[0]
    >>> out.lo.shape, bool(out.lo[0, 0] <= -np.e and out.hi[0, 0] >= 2 * np.e)
    ((1, 1), True)
    """

    def __init__(self, fun: ca.Function):
        fun = _as_sx(fun)
        self.fun = fun
        self.n_in = fun.n_in()
        self.n_out = fun.n_out()
        self.nnz_in = [fun.nnz_in(i) for i in range(self.n_in)]
        steps = []
        n_work = 0
        ops, runtime_ops = set(), set()
        known: dict[int, tuple] = {}  # work slot -> its constant interval, while it holds a constant
        defined_by: dict[int, int] = {}  # work slot -> instruction that wrote its current value
        branches: dict[int, int] = {}  # run-time if_else_zero instruction -> its condition's instruction
        negation_of: dict[int, int] = {}  # run-time NOT instruction -> its operand's instruction
        square_of: dict[int, int] = {}  # run-time SQ instruction -> its operand's instruction
        for k in range(fun.n_instructions()):
            op = fun.instruction_id(k)
            ops.add(op_name(op))
            args = fun.instruction_input(k)
            res = fun.instruction_output(k)
            if op == ca.OP_OUTPUT:
                steps.append((1, args[0], res[0], res[1]))
                continue
            o = res[0]
            n_work = max(n_work, o + 1)
            arg_defs = [defined_by.get(a) for a in args] if op != ca.OP_INPUT else []
            defined_by[o] = k
            if op == ca.OP_INPUT:
                known.pop(o, None)
                steps.append((0, o, args[0], args[1]))
                continue
            if op == ca.OP_CONST:
                value = _constant(float(fun.instruction_constant(k)))
            elif op == ca.OP_ASSIGN:
                value = known.get(args[0])
                if value is None:
                    known.pop(o, None)
                    steps.append((3, o, args[0], None))
                    continue
            elif op in _UNARY or (op in _BINARY and len(args) == 2):
                value = self._fold(op, args, known)
                if value is None:
                    runtime_ops.add(op_name(op))
                    fused = self._if_else(op, arg_defs, branches, negation_of)
                    if op == ca.OP_IF_ELSE_ZERO and args[0] not in known:
                        # keeps its condition's truth and its branch for a fused if_else (below)
                        branches[k] = arg_defs[0]
                        steps.append((6, o, (args[0], args[1], known.get(args[1])), k))
                    elif fused is not None:
                        # if_else(c, a, b) = if_else_zero(c, a) + if_else_zero(!c, b): a, b or their hull
                        steps.append((7, o, fused, None))
                    elif op == ca.OP_MUL and square_of.get(arg_defs[1], -1) == arg_defs[0]:
                        steps.append((4, o, args[0], _CUBE))  # CasADi writes x^3 as x * sq(x)
                    elif op == ca.OP_MUL and square_of.get(arg_defs[0], -1) == arg_defs[1]:
                        steps.append((4, o, args[1], _CUBE))
                    else:
                        if op == ca.OP_NOT:
                            negation_of[k] = arg_defs[0]
                        elif op == ca.OP_SQ:
                            square_of[k] = arg_defs[0]
                        steps.append(self._step(op, o, args, known))
                    known.pop(o, None)  # after _step: the output slot may be one of the operands
                    continue
            else:
                raise ValueError(f"fun = {fun.name()!r}: operation {op_name(op)} (instruction {k}) is not supported "
                                 f"by interval evaluation; supported: {', '.join(sorted(SUPPORTED_OPS))}")
            known[o] = value
            steps.append((2, o, value, None))
        self.ops = frozenset(ops)
        self._runtime_ops = frozenset(runtime_ops)
        self._steps = steps
        self._n_work = n_work
        self._out_index = []
        for i in range(self.n_out):
            sp = fun.sparsity_out(i)
            # nonzero -> dense column-major position
            rows, cols = sp.get_triplet()
            self._out_index.append(np.asarray(rows, int) + sp.size1() * np.asarray(cols, int))
        self._numel_out = [fun.numel_out(i) for i in range(self.n_out)]

    @staticmethod
    def _if_else(op, arg_defs, branches, negation_of):
        """(first, second) if_else_zero instructions of an ADD that is ``if_else(c, a, b)``, else None."""
        if op != ca.OP_ADD or arg_defs[0] not in branches or arg_defs[1] not in branches:
            return None
        c1, c2 = branches[arg_defs[0]], branches[arg_defs[1]]
        if negation_of.get(c2, -1) == c1 or negation_of.get(c1, -1) == c2:
            return arg_defs[0], arg_defs[1]
        return None

    @staticmethod
    def _fold(op, args, known):
        """The constant interval an operation on constants gives (computed once), or None."""
        if not all(a in known for a in args):
            return None
        with np.errstate(all="ignore"):
            if op in _UNARY:
                lo, hi = _UNARY[op](*known[args[0]])
            else:
                lo, hi = _BINARY[op](*known[args[0]], *known[args[1]])
        return np.float64(lo), np.float64(hi)

    @staticmethod
    def _step(op, o, args, known):
        """A run-time step; an operation with one constant operand becomes a unary step with the constant bound."""
        if op in _UNARY:
            return 4, o, args[0], _UNARY[op]
        a, b = args
        if a == b:
            same = _same_operand(op)
            if same is not None:
                return 4, o, a, same
        ca_, cb = known.get(a), known.get(b)
        if ca_ is None and cb is None:
            return 5, o, (a, b), _BINARY[op]
        if cb is not None:  # x op c
            cl, ch = cb
            if cl == ch and op == ca.OP_MUL:
                return 4, o, a, _scale(float(cl))
            if cl == ch and op == ca.OP_DIV and cl != 0:
                return 4, o, a, _divide_by(float(cl))
            if cl == ch and op in (ca.OP_POW, ca.OP_CONSTPOW):
                return 4, o, a, _const_pow(float(cl))
            fn = _BINARY[op]
            return 4, o, a, lambda xl, xh: fn(xl, xh, cl, ch)
        cl, ch = ca_  # c op x
        if cl == ch and op == ca.OP_MUL:
            return 4, o, b, _scale(float(cl))
        fn = _BINARY[op]
        return 4, o, b, lambda xl, xh: fn(cl, ch, xl, xh)

    @property
    def continuous(self) -> bool:
        """True if no operation of ``DISCONTINUOUS_OPS`` acts on a non-constant value (the function is then
        continuous where it is defined)."""
        return not (self._runtime_ops & DISCONTINUOUS_OPS)

    def _inputs(self, args):
        if len(args) != self.n_in:
            raise ValueError(f"{self.fun.name()}: {len(args)} inputs given, the Function has {self.n_in}")
        los, his = [], []
        for i, a in enumerate(args):
            if isinstance(a, Interval):
                lo, hi = a.lo, a.hi
            elif isinstance(a, tuple) and len(a) == 2:
                lo, hi = a
            else:
                lo = hi = a
            lo = np.atleast_2d(np.asarray(lo, float))
            hi = np.atleast_2d(np.asarray(hi, float))
            name = self.fun.name_in(i)
            if lo.shape[-1] != self.nnz_in[i] or hi.shape[-1] != self.nnz_in[i]:
                raise ValueError(f"input {name!r}: last dimension {lo.shape[-1]}/{hi.shape[-1]}, expected "
                                 f"{self.nnz_in[i]} (its nonzeros)")
            if np.isnan(lo).any() or np.isnan(hi).any():
                raise ValueError(f"input {name!r}: NaN in an interval endpoint")
            if (lo > hi).any():
                raise ValueError(f"input {name!r}: lo > hi in some box")
            los.append(lo)
            his.append(hi)
        n = np.broadcast_shapes(*[x.shape[:-1] for x in los + his]) if los else (1,)
        if len(n) != 1:
            raise ValueError(f"{self.fun.name()}: inputs must be (boxes, nonzeros) arrays, got batch shape {n}")
        return los, his, n[0]

    def __call__(self, *args) -> list[Interval]:
        """Enclose every output over every box.

        Parameters
        ----------
        *args
            One per input of the Function: an ``Interval``, a ``(lo, hi)`` pair or a plain array (a point, i.e. a
            degenerate interval). Arrays have shape ``(boxes, nonzeros of the input)`` or ``(nonzeros,)`` (the same
            for every box); ``lo <= hi`` and no NaN.

        Returns
        -------
        list of Interval
            One per output, endpoints of shape ``(boxes, numel of the output)`` (dense, column-major; structural
            zeros are ``[0, 0]``).

        Examples
        --------
        >>> import casadi as ca
        >>> x = ca.SX.sym("x")
        >>> f = IntervalFunction(ca.Function("f", [x], [1 / x]))
        >>> out = f(([[1.0], [-1.0]], [[2.0], [1.0]]))[0]
        >>> out.lo[:, 0].tolist()[1], out.hi[:, 0].tolist()[1]
        (-inf, inf)
        """
        los, his, n = self._inputs(args)
        # per input, nonzero-major contiguous rows (numpy's vector loops want contiguous data)
        cols_lo = [np.ascontiguousarray(np.broadcast_to(x, (n, x.shape[-1])).T) for x in los]
        cols_hi = [np.ascontiguousarray(np.broadcast_to(x, (n, x.shape[-1])).T) for x in his]
        side = {}
        wl = [None] * self._n_work
        wh = [None] * self._n_work
        out_lo = [np.zeros((self._numel_out[i], n)) for i in range(self.n_out)]
        out_hi = [np.zeros((self._numel_out[i], n)) for i in range(self.n_out)]
        with np.errstate(all="ignore"):
            for kind, o, a, b in self._steps:
                if kind == 5:
                    i, j = a
                    wl[o], wh[o] = b(wl[i], wh[i], wl[j], wh[j])
                elif kind == 4:
                    wl[o], wh[o] = b(wl[a], wh[a])
                elif kind == 6:  # if_else_zero whose condition and branch a fused if_else needs later
                    i, j, const = a
                    x_lo, x_hi = (wl[j], wh[j]) if const is None else const
                    side[b] = (x_lo, x_hi, _truth(wl[i], wh[i]))
                    wl[o], wh[o] = _if_else_zero(wl[i], wh[i], x_lo, x_hi)
                elif kind == 7:  # if_else(c, x, y): x where c is certain, y where !c is, else the hull
                    x_lo, x_hi, (t_lo, t_hi) = side[a[0]]
                    y_lo, y_hi, _ = side[a[1]]
                    wl[o] = np.where(t_lo == 1, x_lo, np.where(t_hi == 0, y_lo, np.minimum(x_lo, y_lo)))
                    wh[o] = np.where(t_lo == 1, x_hi, np.where(t_hi == 0, y_hi, np.maximum(x_hi, y_hi)))
                elif kind == 0:
                    wl[o], wh[o] = cols_lo[a][b], cols_hi[a][b]
                elif kind == 2:
                    wl[o], wh[o] = a
                elif kind == 3:
                    wl[o], wh[o] = wl[a], wh[a]
                else:  # output: work o -> output a, nonzero b
                    pos = self._out_index[a][b]
                    out_lo[a][pos] = wl[o]
                    out_hi[a][pos] = wh[o]
        return [Interval(np.ascontiguousarray(lo.T), np.ascontiguousarray(hi.T)) for lo, hi in zip(out_lo, out_hi)]


def _constant(c: float):
    if np.isnan(c):
        return np.float64(-_INF), np.float64(_INF)
    if c == _INF:  # an infinite constant stands for "larger than any float"
        return np.float64(_MAX), np.float64(_INF)
    if c == -_INF:
        return np.float64(-_INF), np.float64(-_MAX)
    return np.float64(c), np.float64(c)


def interval_eval(fun: ca.Function, lo, hi, *, params: Sequence = ()) -> Interval:
    """Enclose the first output of ``fun`` over boxes of its first input.

    Parameters
    ----------
    fun : casadi.Function
        SX Function (see ``IntervalFunction``).
    lo, hi : array_like
        Box endpoints of the first input, shape ``(boxes, nonzeros)`` or ``(nonzeros,)``.
    params : sequence, optional
        Values of the remaining inputs (points, or ``(lo, hi)`` pairs), one per further input.

    Returns
    -------
    Interval
        Endpoints of shape ``(boxes, numel of output 0)``.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> out = interval_eval(ca.Function("f", [x], [ca.cos(x)]), [-1.0], [1.0])
    >>> float(out.hi[0, 0]), bool(out.lo[0, 0] <= np.cos(1.0))
    (1.0, True)
    """
    return IntervalFunction(fun)((lo, hi), *params)[0]
