"""Rigorous sup / inf of a CasADi function over a box by interval branch and bound.

``sup_bound(fun, lo, hi)`` returns a ``BoxBound`` whose ``upper`` is a rigorous upper bound of
``sup_{lo <= z <= hi} f(z)`` and whose ``lower`` is a value f certainly reaches (at ``point``), so that the true
supremum lies in ``[lower, upper]``. The algorithm keeps a list of boxes that cover every point where the supremum
can be, and per iteration, on the whole list at once (numpy-vectorised):

1. encloses f on each new box by the natural interval extension and by the mean-value form with the interval
   gradient (``ncskit.verification.box_function``), and takes the smaller upper endpoint;
2. where the gradient has a sign on the box in coordinate i (f monotone in z_i there), replaces the box by its
   face z_i = hi_i (or lo_i): the supremum over the box is the supremum over that face;
3. evaluates a rigorous lower enclosure of f at each box centre; the best such value is ``lower``;
4. discards boxes whose upper bound is below ``lower`` (they cannot hold the supremum), and bisects the boxes
   whose upper bound exceeds ``lower`` by more than the tolerance, along the coordinate with the largest
   ``width_i * |df/dz_i|`` (the largest contribution to the overestimate).

It stops when ``upper - lower <= max(atol, rtol |lower|)`` (``converged``), or when the next iteration would
exceed ``max_boxes`` evaluated boxes; ``upper`` is then the rigorous bound reached so far, with the ``gap``
reported. ``upper`` is the largest upper bound of the kept boxes: the discarded ones were below a value f
reaches, so the supremum is not in them.

``inf_bound`` is ``-sup(-f)`` (negation is exact). ``sup_bounds`` bounds each entry of a vector output,
``sup_norm_bound`` the supremum of a norm of it.

Examples
--------
>>> import casadi as ca
>>> z = ca.SX.sym("z")
>>> b = sup_bound(ca.Function("f", [z], [(z ** 3 - 3 * z) * ca.exp(-z ** 2 / 2)]), [-6.0], [6.0])
>>> b.converged, round(b.upper, 6), bool(b.lower <= 1.3801194 <= b.upper)
(True, 1.380119, True)
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import casadi as ca
import numpy as np

from .box_function import BoxFunction, output_index
from .interval import Interval, _as_sx, _dn, _sum_up, _up

__all__ = ["BoxBound", "sup_bound", "inf_bound", "sup_bounds", "sup_norm_bound"]


@dataclass(frozen=True)
class BoxBound:
    """Result of a rigorous supremum (or infimum) computation over a box.

    Parameters
    ----------
    kind : str
        ``"sup"`` or ``"inf"``.
    upper : float
        For ``"sup"``: a rigorous upper bound of the supremum. For ``"inf"``: a value f reaches (at ``point``), an
        upper bound of the infimum.
    lower : float
        For ``"sup"``: a value f reaches (at ``point``), a lower bound of the supremum. For ``"inf"``: a rigorous
        lower bound of the infimum.
    point : ndarray
        Where the reached value is attained (argmax for ``"sup"``, argmin for ``"inf"``).
    boxes : int
        Boxes evaluated.
    iterations : int
        Bisection rounds.
    converged : bool
        Whether ``upper - lower`` met the tolerance (otherwise the box budget ran out, or the remaining boxes
        could not be split).
    continuous : bool
        Whether the mean-value form was used (the function has no operation that can jump).

    Examples
    --------
    >>> b = BoxBound("sup", 1.0, 0.99, np.zeros(1), 10, 3, False, True)
    >>> round(b.gap, 12), b.bound, b.attained
    (0.01, 1.0, 0.99)
    """

    kind: str
    upper: float
    lower: float
    point: np.ndarray
    boxes: int
    iterations: int
    converged: bool
    continuous: bool

    @property
    def gap(self) -> float:
        """``upper - lower``: how far the rigorous bound may be from the true value."""
        return self.upper - self.lower

    @property
    def bound(self) -> float:
        """The rigorous side: ``upper`` for a supremum, ``lower`` for an infimum."""
        return self.upper if self.kind == "sup" else self.lower

    @property
    def attained(self) -> float:
        """The side f certainly reaches at ``point``: ``lower`` for a supremum, ``upper`` for an infimum."""
        return self.lower if self.kind == "sup" else self.upper


def _check_box(bf: BoxFunction, lo, hi):
    lo = np.asarray(lo, float).ravel()
    hi = np.asarray(hi, float).ravel()
    if lo.size != bf.dim or hi.size != bf.dim:
        raise ValueError(f"lo, hi: {lo.size} and {hi.size} values, the box of {bf.name!r} has dimension {bf.dim} "
                         f"({', '.join(bf.names)})")
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise ValueError(f"lo = {lo.tolist()}, hi = {hi.tolist()}: box endpoints must be finite")
    if (lo > hi).any():
        raise ValueError(f"lo = {lo.tolist()}, hi = {hi.tolist()}: lo > hi in coordinate {int(np.argmax(lo > hi))}")
    return lo, hi


def _assess(bf: BoxFunction, lo, hi):
    """Upper bounds of f on boxes, the (possibly collapsed) boxes, centre lower values, centres and split scores."""
    nat, grad = bf.value_and_gradient(lo, hi)
    upper = nat.hi
    if bf.continuous:
        # f monotone in z_i on the box: the supremum is on the face z_i = hi_i (increasing) or lo_i (decreasing)
        inc = grad.lo >= 0
        dec = grad.hi <= 0
        lo = np.where(inc, hi, lo)
        hi = np.where(dec & ~inc, lo, hi)
    box = Interval(lo, hi)
    c = box.mid
    fc = bf.value(c)
    mag = np.maximum(-grad.lo, grad.hi)
    if bf.continuous:
        # mean value form: f(z) <= f(c) + sum_i |J_i| max(c_i - lo_i, hi_i - c_i)
        r = np.maximum(_sum_up(c, -lo), _sum_up(hi, -c))
        term = np.where(r > 0, _up(mag * r), 0.0)  # r = 0: the coordinate is fixed, whatever J_i is
        mv = fc.hi
        for i in range(bf.dim):
            mv = _sum_up(mv, term[:, i])
        upper = np.minimum(upper, mv)
    width = hi - lo
    with np.errstate(invalid="ignore"):
        score = np.where(width > 0, width * mag, 0.0)
    score = np.where(np.isnan(score), np.inf, score)
    # no derivative information (zero or all equal): split the widest coordinate
    axis = np.where(score.max(axis=1) > 0, np.argmax(score, axis=1), np.argmax(width, axis=1))
    return lo, hi, upper, fc.lo, c, axis


def _tolerance(best, rtol, atol):
    return max(atol, rtol * abs(best)) if np.isfinite(best) else atol


def _branch_and_bound(bf: BoxFunction, lo, hi, rtol, atol, max_boxes, kind) -> BoxBound:
    if not (rtol >= 0 and atol >= 0 and rtol + atol > 0):
        raise ValueError(f"rtol = {rtol!r}, atol = {atol!r}: tolerances must be >= 0 and not both 0")
    if not (isinstance(max_boxes, (int, np.integer)) and max_boxes >= 1):
        raise ValueError(f"max_boxes = {max_boxes!r}: must be an integer >= 1")
    L, H, U, vals, centres, axis = _assess(bf, lo[None, :], hi[None, :])
    boxes, iterations = 1, 0
    best = float(vals[0])
    point = centres[0]
    converged = False
    while True:
        k = int(np.argmax(vals))
        if vals[k] > best:
            best, point = float(vals[k]), centres[k]
        keep = U >= best
        L, H, U, axis = L[keep], H[keep], U[keep], axis[keep]
        tol = _tolerance(best, rtol, atol)
        top = float(U.max()) if U.size else best
        if top - best <= tol:
            converged = True
            break
        split = (U > best + tol) & (H[np.arange(len(axis)), axis] > L[np.arange(len(axis)), axis])
        idx = np.flatnonzero(split)
        if idx.size == 0:
            break
        budget = (max_boxes - boxes) // 2
        if budget <= 0:
            break
        if idx.size > budget:  # best first: the boxes that may hold the largest values
            idx = idx[np.argsort(-U[idx], kind="stable")[:budget]]
        pl, ph, pa = L[idx], H[idx], axis[idx]
        rows = np.arange(idx.size)
        m = pl[rows, pa] + 0.5 * (ph[rows, pa] - pl[rows, pa])
        left_hi, right_lo = ph.copy(), pl.copy()
        left_hi[rows, pa] = m
        right_lo[rows, pa] = m
        cl, ch, cu, vals, centres, caxis = _assess(bf, np.vstack([pl, right_lo]), np.vstack([left_hi, ph]))
        rest = np.ones(len(U), bool)
        rest[idx] = False
        L, H, U, axis = np.vstack([L[rest], cl]), np.vstack([H[rest], ch]), np.concatenate([U[rest], cu]), \
            np.concatenate([axis[rest], caxis])
        boxes += 2 * idx.size
        iterations += 1
    upper = float(U.max()) if U.size else best
    upper = max(upper, best)  # the kept boxes always include one at least as high as a reached value
    return BoxBound(kind, upper, best, np.asarray(point, float).copy(), boxes, iterations, converged, bf.continuous)


def sup_bound(fun, lo, hi, *, fixed: Mapping | None = None, output=0, entry: int | None = None, rtol: float = 1e-6,
              atol: float = 1e-12, max_boxes: int = 200_000) -> BoxBound:
    """Rigorous upper bound of the supremum of a scalar function over a box.

    Parameters
    ----------
    fun : casadi.Function or BoxFunction
        SX Function (MX is expanded). The nonzeros of its non-fixed inputs, in input order, are the coordinates.
    lo, hi : array_like
        Finite box endpoints, one per coordinate.
    fixed : mapping, optional
        Input index or name -> value for inputs held fixed (see ``BoxFunction``).
    output, entry : optional
        Which output (and, if it is not scalar, which entry) is the function.
    rtol, atol : float
        Stop when ``upper - lower <= max(atol, rtol |lower|)``.
    max_boxes : int
        Budget of box evaluations.

    Returns
    -------
    BoxBound
        ``upper`` >= the supremum (rigorous), ``lower`` <= f(``point``) (reached), ``gap``, ``converged``.

    Raises
    ------
    ValueError
        On a box of the wrong size, non-finite endpoints, ``lo > hi``, bad tolerances or an unsupported operation.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x", 2)
    >>> b = sup_bound(ca.Function("f", [x], [ca.sin(x[0]) * ca.cos(x[1])]), [0.0, -1.0], [3.0, 1.0])
    >>> b.converged, bool(b.upper >= 1.0 and b.upper - 1.0 < 1e-5)
    (True, True)
    """
    bf = fun if isinstance(fun, BoxFunction) else BoxFunction(fun, fixed=fixed, output=output, entry=entry)
    lo, hi = _check_box(bf, lo, hi)
    return _branch_and_bound(bf, lo, hi, rtol, atol, max_boxes, "sup")


def inf_bound(fun, lo, hi, *, fixed: Mapping | None = None, output=0, entry: int | None = None, rtol: float = 1e-6,
              atol: float = 1e-12, max_boxes: int = 200_000) -> BoxBound:
    """Rigorous lower bound of the infimum of a scalar function over a box (``-sup(-f)``).

    Parameters
    ----------
    fun, lo, hi, fixed, output, entry, rtol, atol, max_boxes
        As for ``sup_bound``.

    Returns
    -------
    BoxBound
        ``kind = "inf"``: ``lower`` <= the infimum (rigorous), ``upper`` >= f(``point``) (reached).

    Examples
    --------
    >>> import casadi as ca
    >>> z = ca.SX.sym("z")
    >>> b = inf_bound(ca.Function("f", [z], [z ** 2 - z]), [-1.0], [2.0])
    >>> bool(b.lower <= -0.25 and -0.25 - b.lower < 1e-6)
    True
    """
    fun = _as_sx(fun)
    bf = BoxFunction(fun, fixed=fixed, output=output, entry=entry, negate=True)
    lo, hi = _check_box(bf, lo, hi)
    b = _branch_and_bound(bf, lo, hi, rtol, atol, max_boxes, "sup")
    return BoxBound("inf", -b.lower, -b.upper, b.point, b.boxes, b.iterations, b.converged, b.continuous)


def sup_bounds(fun, lo, hi, *, fixed: Mapping | None = None, output=0, **kwargs) -> tuple[BoxBound, ...]:
    """Rigorous supremum bound of every entry of a vector (or matrix) output.

    Parameters
    ----------
    fun, lo, hi, fixed, output
        As for ``sup_bound``.
    **kwargs
        ``rtol``, ``atol``, ``max_boxes`` of ``sup_bound`` (per entry).

    Returns
    -------
    tuple of BoxBound
        One per entry (dense, column-major).

    Examples
    --------
    >>> import casadi as ca
    >>> z = ca.SX.sym("z")
    >>> bs = sup_bounds(ca.Function("f", [z], [ca.vertcat(z, -z)]), [-1.0], [2.0])
    >>> [round(b.upper, 9) for b in bs]
    [2.0, 1.0]
    """
    fun = _as_sx(fun)
    n = fun.numel_out(output_index(fun, output))
    return tuple(sup_bound(fun, lo, hi, fixed=fixed, output=output, entry=e, **kwargs) for e in range(n))


def sup_norm_bound(fun, lo, hi, *, ord=2, fixed: Mapping | None = None, output=0, **kwargs) -> BoxBound:
    """Rigorous upper bound of the supremum of a norm of a vector (or matrix, entrywise) output.

    Parameters
    ----------
    fun, lo, hi, fixed, output
        As for ``sup_bound``.
    ord : {2, inf, 1}
        Euclidean (Frobenius for a matrix), max-abs or sum-abs norm of the entries. ``2`` bounds the sum of
        squares (smooth) and takes its square root, rounded outward.
    **kwargs
        ``rtol``, ``atol``, ``max_boxes`` of ``sup_bound`` (for ``inf``, per entry and side).

    Returns
    -------
    BoxBound
        ``upper`` >= sup ||f||, ``lower`` = ||f|| reached at ``point`` (rigorously from below).

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x", 2)
    >>> b = sup_norm_bound(ca.Function("f", [x], [x]), [-1.0, -1.0], [1.0, 2.0])
    >>> bool(b.upper >= 5 ** 0.5 and b.upper - 5 ** 0.5 < 1e-5)
    True
    """
    fun = _as_sx(fun)
    syms = [ca.SX.sym(fun.name_in(i), fun.sparsity_in(i)) for i in range(fun.n_in())]
    out_index = output_index(fun, output)
    expr = ca.vec(ca.densify(fun.call(syms)[out_index]))
    if ord == 2:
        sq = ca.Function(f"{fun.name()}_sumsq", syms, [ca.sumsqr(expr)], fun.name_in(), ["sumsq"])
        b = sup_bound(sq, lo, hi, fixed=fixed, **kwargs)
        upper = float(_up(np.sqrt(b.upper)))
        lower = float(max(_dn(np.sqrt(max(b.lower, 0.0))), 0.0))
        return BoxBound("sup", upper, lower, b.point, b.boxes, b.iterations, b.converged, b.continuous)
    if ord == 1:
        s = ca.Function(f"{fun.name()}_norm1", syms, [ca.sum1(ca.fabs(expr))], fun.name_in(), ["norm1"])
        return sup_bound(s, lo, hi, fixed=fixed, **kwargs)
    if ord in (np.inf, "inf"):
        sides = []
        for e in range(expr.numel()):
            sides.append(sup_bound(fun, lo, hi, fixed=fixed, output=out_index, entry=e, **kwargs))
            b = inf_bound(fun, lo, hi, fixed=fixed, output=out_index, entry=e, **kwargs)
            sides.append(BoxBound("sup", -b.lower, -b.upper, b.point, b.boxes, b.iterations, b.converged,
                                  b.continuous))
        best = max(sides, key=lambda b: b.lower)
        return BoxBound("sup", max(b.upper for b in sides), best.lower, best.point, sum(b.boxes for b in sides),
                        sum(b.iterations for b in sides), all(b.converged for b in sides),
                        all(b.continuous for b in sides))
    raise ValueError(f"ord = {ord!r}: must be 2, 1 or inf")
