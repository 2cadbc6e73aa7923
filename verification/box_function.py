"""A scalar CasADi function of a box: natural interval extension, interval gradient and mean-value form.

``BoxFunction(fun, fixed={...})`` takes a CasADi Function, fixes some of its inputs to numbers and treats the
nonzeros of the others, in input order, as the coordinates ``z`` of a box. It builds (once) the interval
extension of ``f(z)`` and of ``[f(z), df/dz(z)]`` (CasADi's symbolic Jacobian, evaluated in interval arithmetic
by ``ncskit.verification.interval``) and encloses ``f`` over many boxes at once:

- natural extension ``F(Z)``: overestimates the range by O(width) (dependency problem);
- mean-value form ``f(c) + sum_i J_i(Z) (Z_i - c_i)``, with ``c`` the centre and ``J(Z)`` the interval gradient
  over the box, intersected with ``F(Z)``: overestimates by O(width^2) for smooth f.

Fixed inputs are passed to the interval evaluator as degenerate intervals, not substituted into the
expression, so that CasADi does not fold them into rounded constants.

The mean-value form rests on ``f(z) - f(c) = integral_0^1 grad f(c + t (z - c)) . (z - c) dt``, valid when
``f`` is absolutely continuous on segments of the box and CasADi's derivative expression is its gradient wherever
it is differentiable. This holds for compositions of the smooth operations and of ``fabs``, ``fmin``, ``fmax``;
a function that uses an operation that can jump (``interval.DISCONTINUOUS_OPS``: comparisons, ``if_else``,
``sign``, ``floor``, ...) is enclosed by its natural extension only. Where the function or its gradient is
undefined or unbounded on a box the enclosure is infinite, never wrong.

Examples
--------
>>> import casadi as ca
>>> x = ca.SX.sym("x", 2)
>>> p = ca.SX.sym("p")
>>> bf = BoxFunction(ca.Function("f", [x, p], [p * ca.sin(x[0]) * x[1]]), fixed={1: 2.0})
>>> out = bf.enclose([[0.0, 1.0]], [[0.1, 1.1]])
>>> bool(out.lo[0] <= 0.0 and out.hi[0] >= 2 * np.sin(0.1) * 1.1)
True
"""
from __future__ import annotations

from typing import Mapping

import casadi as ca
import numpy as np

from .interval import Interval, IntervalFunction, _as_sx, _mul, _sum_dn, _sum_up

__all__ = ["BoxFunction", "output_index"]


def _input_index(fun: ca.Function, key) -> int:
    if isinstance(key, str):
        names = fun.name_in()
        if key not in names:
            raise ValueError(f"fixed: {key!r} is not an input of {fun.name()!r}; inputs: {names!r}")
        return names.index(key)
    if not isinstance(key, (int, np.integer)) or not 0 <= key < fun.n_in():
        raise ValueError(f"fixed: {key!r} is not an input index of {fun.name()!r} (it has {fun.n_in()} inputs)")
    return int(key)


def output_index(fun: ca.Function, output) -> int:
    """Index of an output given by index or name.

    Parameters
    ----------
    fun : casadi.Function
    output : int or str

    Returns
    -------
    int

    Raises
    ------
    ValueError
        If there is no such output.

    Examples
    --------
    >>> import casadi as ca
    >>> z = ca.SX.sym("z")
    >>> output_index(ca.Function("f", [z], [z, 2 * z], ["z"], ["a", "b"]), "b")
    1
    """
    if isinstance(output, str):
        if output not in fun.name_out():
            raise ValueError(f"output = {output!r}: not an output of {fun.name()!r}; outputs: {fun.name_out()!r}")
        return fun.name_out().index(output)
    if not isinstance(output, (int, np.integer)) or not 0 <= output < fun.n_out():
        raise ValueError(f"output = {output!r}: {fun.name()!r} has {fun.n_out()} outputs")
    return int(output)


class BoxFunction:
    """A scalar function of the box coordinates ``z`` (the nonzeros of the non-fixed inputs of a CasADi Function).

    Parameters
    ----------
    fun : casadi.Function
        SX Function (MX is expanded). Its operations must be supported by ``IntervalFunction``.
    fixed : mapping, optional
        Input index or name -> value (a number or an array with the input's nonzeros) of the inputs that are not
        boxed. All other inputs are boxed; their nonzeros, concatenated in input order, are the coordinates.
    output : int or str, default 0
        Which output of ``fun`` is the function.
    entry : int, optional
        Which entry (dense, column-major) of that output, if it is not a scalar.
    negate : bool, default False
        Use ``-f`` (negation is exact, so ``inf f = -sup(-f)`` rigorously).

    Raises
    ------
    ValueError
        If an input or output named does not exist, a fixed value has the wrong size or is not finite, the output
        is not a scalar and no ``entry`` is given, or an operation is not supported.

    Examples
    --------
    >>> import casadi as ca
    >>> z = ca.SX.sym("z")
    >>> bf = BoxFunction(ca.Function("f", [z], [z * ca.exp(-z)]))
    >>> bf.dim, bf.continuous
    (1, True)
    """

    def __init__(self, fun: ca.Function, *, fixed: Mapping | None = None, output=0, entry: int | None = None,
                 negate: bool = False):
        fun = _as_sx(fun)
        fixed = dict(fixed or {})
        fixed_idx = {_input_index(fun, k): v for k, v in fixed.items()}
        self.fixed_values = []
        syms = [ca.SX.sym(fun.name_in(i), fun.sparsity_in(i)) for i in range(fun.n_in())]
        for i, v in sorted(fixed_idx.items()):
            arr = np.asarray(v, float).ravel()
            if arr.size == 1 and fun.nnz_in(i) != 1:
                arr = np.full(fun.nnz_in(i), arr[0])
            if arr.size != fun.nnz_in(i):
                raise ValueError(f"fixed[{fun.name_in(i)!r}]: {arr.size} values, the input has {fun.nnz_in(i)} nonzeros")
            if not np.isfinite(arr).all():
                raise ValueError(f"fixed[{fun.name_in(i)!r}] = {v!r}: values must be finite")
            self.fixed_values.append(arr)
        boxed = [i for i in range(fun.n_in()) if i not in fixed_idx]
        if not boxed:
            raise ValueError(f"fixed: every input of {fun.name()!r} is fixed; nothing to bound over")
        output = output_index(fun, output)
        expr = ca.vec(ca.densify(fun.call(syms)[output]))
        if entry is None:
            if expr.numel() != 1:
                raise ValueError(f"output {fun.name_out(output)!r} of {fun.name()!r} has {expr.numel()} entries; "
                                 "give entry=... (or use a vector helper of ncskit.verification.branch_bound)")
            entry = 0
        if not 0 <= entry < expr.numel():
            raise ValueError(f"entry = {entry!r}: output {fun.name_out(output)!r} has {expr.numel()} entries")
        expr = expr[entry]
        if negate:
            expr = -expr
        z = ca.vertcat(*[syms[i].nonzeros()[k] for i in boxed for k in range(fun.nnz_in(i))])
        pars = [syms[i] for i in sorted(fixed_idx)]
        self.names = [f"{fun.name_in(i)}[{k}]" if fun.nnz_in(i) > 1 else fun.name_in(i)
                      for i in boxed for k in range(fun.nnz_in(i))]
        self.dim = z.numel()
        self.name = fun.name()
        grad = ca.densify(ca.jacobian(expr, z))
        self._f = IntervalFunction(ca.Function(f"{fun.name()}_value", [z] + pars, [expr]))
        self._fg = IntervalFunction(ca.Function(f"{fun.name()}_value_gradient", [z] + pars, [expr, grad]))
        self.continuous = self._f.continuous
        self._numeric = ca.Function(f"{fun.name()}_numeric", [z] + pars, [expr])

    def _params(self):
        return self.fixed_values

    def value(self, x) -> Interval:
        """Rigorous enclosure of f at points.

        Parameters
        ----------
        x : array_like, shape (points, dim) or (dim,)

        Returns
        -------
        Interval
            Endpoints of shape ``(points,)``.

        Examples
        --------
        >>> import casadi as ca
        >>> z = ca.SX.sym("z")
        >>> v = BoxFunction(ca.Function("f", [z], [ca.exp(z)])).value([[1.0]])
        >>> bool(v.lo[0] <= np.e <= v.hi[0])
        True
        """
        x = np.atleast_2d(np.asarray(x, float))
        out = self._f(x, *self._params())[0]
        return Interval(out.lo[:, 0], out.hi[:, 0])

    def natural(self, lo, hi) -> Interval:
        """Natural interval extension of f over boxes.

        Parameters
        ----------
        lo, hi : array_like, shape (boxes, dim)

        Returns
        -------
        Interval
            Endpoints of shape ``(boxes,)``.

        Examples
        --------
        >>> import casadi as ca
        >>> z = ca.SX.sym("z")
        >>> out = BoxFunction(ca.Function("f", [z], [z - z * z])).natural([[0.0]], [[1.0]])
        >>> out.lo.tolist(), out.hi.tolist()
        ([-1.0], [1.0])
        """
        out = self._f((np.atleast_2d(lo), np.atleast_2d(hi)), *self._params())[0]
        return Interval(out.lo[:, 0], out.hi[:, 0])

    def value_and_gradient(self, lo, hi) -> tuple[Interval, Interval]:
        """Natural interval extensions of f and of its gradient over boxes.

        Parameters
        ----------
        lo, hi : array_like, shape (boxes, dim)

        Returns
        -------
        value : Interval
            Shape ``(boxes,)``.
        gradient : Interval
            Shape ``(boxes, dim)``.

        Examples
        --------
        >>> import casadi as ca
        >>> z = ca.SX.sym("z")
        >>> _, g = BoxFunction(ca.Function("f", [z], [z ** 3])).value_and_gradient([[1.0]], [[2.0]])
        >>> bool(g.lo[0, 0] <= 3.0 and g.hi[0, 0] >= 12.0)
        True
        """
        val, grad = self._fg((np.atleast_2d(lo), np.atleast_2d(hi)), *self._params())
        return Interval(val.lo[:, 0], val.hi[:, 0]), grad

    def enclose(self, lo, hi) -> Interval:
        """Enclosure of f over boxes: natural extension intersected with the mean-value form.

        Parameters
        ----------
        lo, hi : array_like, shape (boxes, dim)
            Finite box endpoints.

        Returns
        -------
        Interval
            Endpoints of shape ``(boxes,)``; the overestimate of the range is O(width^2) for a smooth f.

        Examples
        --------
        >>> import casadi as ca
        >>> z = ca.SX.sym("z")
        >>> out = BoxFunction(ca.Function("f", [z], [z - z * z])).enclose([[0.4]], [[0.6]])
        >>> bool(out.lo[0] <= 0.24 and out.hi[0] >= 0.25 and out.hi[0] - out.lo[0] < 0.05)
        True
        """
        lo = np.atleast_2d(np.asarray(lo, float))
        hi = np.atleast_2d(np.asarray(hi, float))
        nat, grad = self.value_and_gradient(lo, hi)
        if not self.continuous:
            return nat
        c = Interval(lo, hi).mid
        fc = self.value(c)
        # f(c) + sum_i J_i [lo_i - c_i, hi_i - c_i] in interval arithmetic
        t_lo, t_hi = _mul(grad.lo, grad.hi, _sum_dn(lo, -c), _sum_up(hi, -c))
        s_lo, s_hi = fc.lo, fc.hi
        for i in range(self.dim):
            s_lo, s_hi = _sum_dn(s_lo, t_lo[:, i]), _sum_up(s_hi, t_hi[:, i])
        return Interval(np.maximum(nat.lo, s_lo), np.minimum(nat.hi, s_hi))

    def evaluate(self, x) -> np.ndarray:
        """Plain floating-point values of f at points (CasADi's own evaluation; for samples, not for proofs).

        Parameters
        ----------
        x : array_like, shape (points, dim)

        Returns
        -------
        ndarray, shape (points,)

        Examples
        --------
        >>> import casadi as ca
        >>> z = ca.SX.sym("z")
        >>> BoxFunction(ca.Function("f", [z], [2 * z])).evaluate([[1.5]]).tolist()
        [3.0]
        """
        x = np.atleast_2d(np.asarray(x, float))
        args = [ca.DM(x.T)] + [ca.DM(np.tile(p[:, None], (1, x.shape[0]))) for p in self.fixed_values]
        return np.asarray(self._numeric(*args)).reshape(-1)
