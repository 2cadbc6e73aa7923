"""Gaussian RBF basis of eqs. (6)-(8), with per-coordinate widths.

``Phi_i(x) = exp(-sum_j (x_j - mu_ij)^2 / (2 eta_j^2))``. With equal widths this is eq. (7).
"""
from __future__ import annotations

import contextlib
import contextvars
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from .polynomials import require_finite

__all__ = ["RBFBasis", "EXP_RANGES", "working_precision"]

_EXP_HALF = float(np.exp(-0.5))

EXP_RANGES = {"double": (40.0, 600.0), "float": (15.0, 80.0)}
"""Working precision of the evaluating code -> (z clamp c, exponent limit) of the ratio form and the recurrence.

Past the clamp (c widths beyond the last centre of an axis) every Gaussian factor is at most exp(-c^2/2), which is 0
in that type, subnormals included (double: e^-800 < 4.9e-324 = e^-744.4; float: e^-112.5 < 1.4e-45 = e^-103.3).
The ratio form and the recurrence are used only while their products stay below e^limit (double overflows past
e^709.8, float past e^88.7), so that no 0 * inf arises in that type."""

_PRECISION = contextvars.ContextVar("ncskit_basis_precision", default="double")


@contextlib.contextmanager
def working_precision(real: str):
    """Build basis expressions for code that evaluates in ``real`` (the clamps of ``EXP_RANGES``).

    Parameters
    ----------
    real : {"double", "float"}
        The scalar type the generated code computes in (CasADi's ``casadi_real``).

    Yields
    ------
    None
        Inside the block, ``phi`` and ``weighted_sum`` use the clamp and limit of ``real``.

    Raises
    ------
    ValueError
        For another type.

    Examples
    --------
    >>> basis = RBFBasis.grid([-1.0], [1.0], [5], [0.5])
    >>> with working_precision("float"):
    ...     basis._ratio_axes is not None
    True
    """
    if real not in EXP_RANGES:
        raise ValueError(f"real = {real!r}: must be one of {tuple(EXP_RANGES)}")
    token = _PRECISION.set(real)
    try:
        yield
    finally:
        _PRECISION.reset(token)


@dataclass(frozen=True)
class RBFBasis:
    """Gaussian radial basis Phi: R^q -> R^l.

    Parameters
    ----------
    centers : (l, q) array
        Centres mu_i (rows).
    widths : (q,) array
        Width eta_j of every Gaussian along coordinate j (all > 0).
    grid_shape : tuple of int, optional
        Set when the centres form a tensor grid (``RBFBasis.grid``); enables the separable,
        tighter Lipschitz bound.

    Examples
    --------
    >>> basis = RBFBasis.grid([-1.0, -1.0], [1.0, 1.0], [3, 2], [0.5, 1.0])
    >>> basis.size, basis.dim, float(basis.phi_numpy([-1.0, -1.0])[0])
    (6, 2, 1.0)
    """

    centers: np.ndarray
    widths: np.ndarray
    grid_shape: tuple[int, ...] | None = None

    def __post_init__(self):
        c = require_finite("basis.centers", self.centers)
        w = require_finite("basis.widths", self.widths)
        if c.ndim != 2 or c.shape[0] < 1:
            raise ValueError(f"basis.centers has shape {c.shape}: need an (l, q) array with l >= 1")
        w = np.broadcast_to(w, (c.shape[1],)).astype(float) if w.ndim == 0 else w
        if w.shape != (c.shape[1],):
            raise ValueError(f"basis.widths = {w.tolist()!r}: need {c.shape[1]} widths, one per coordinate")
        if np.any(w <= 0):
            raise ValueError(f"basis.widths = {w.tolist()!r}: widths must be > 0")
        c.setflags(write=False)
        w = np.array(w)
        w.setflags(write=False)
        object.__setattr__(self, "centers", c)
        object.__setattr__(self, "widths", w)

    @classmethod
    def grid(cls, lo, hi, points_per_dim, widths) -> "RBFBasis":
        """A basis with its centres on a tensor grid over the box ``[lo, hi]`` (endpoints included).

        Parameters
        ----------
        lo, hi : array_like
            Corners of the box (length q).
        points_per_dim : int or array_like
            Centres per coordinate (a single one sits in the middle).
        widths : array_like
            Width of the Gaussians per coordinate.

        Returns
        -------
        RBFBasis
        """
        lo = require_finite("basis.lo", lo)
        hi = require_finite("basis.hi", hi)
        pts = np.atleast_1d(np.asarray(points_per_dim))
        if lo.shape != hi.shape or np.any(hi <= lo):
            raise ValueError(f"basis box [{lo.tolist()}, {hi.tolist()}]: empty region (need lo < hi)")
        pts = np.broadcast_to(pts, lo.shape)
        if np.any(pts < 1) or np.any(pts != np.round(pts)):
            raise ValueError(f"basis.points = {pts.tolist()!r}: need integers >= 1")
        axes = [np.linspace(l, h, int(p)) if p > 1 else np.array([(l + h) / 2]) for l, h, p in zip(lo, hi, pts)]
        mesh = np.meshgrid(*axes, indexing="ij")
        centers = np.stack([m.ravel() for m in mesh], axis=1)
        return cls(centers, np.asarray(widths, dtype=float), tuple(int(p) for p in pts))

    @property
    def size(self) -> int:
        """Number of nodes l."""
        return self.centers.shape[0]

    @property
    def dim(self) -> int:
        """Input dimension q."""
        return self.centers.shape[1]

    def phi(self, x) -> ca.SX:
        """Phi(x), symbolic for a CasADi x and numeric otherwise.

        Parameters
        ----------
        x : SX/MX/DM column or array
            A point of R^q.

        Returns
        -------
        SX/MX column (l x 1), or numpy array (l,)
        """
        if isinstance(x, (ca.SX, ca.MX, ca.DM)):
            if x.shape[0] != self.dim:
                raise ValueError(f"basis input has length {x.shape[0]}, basis dimension is {self.dim}")
            if self.grid_shape is not None:
                return self._phi_grid(x)
            out = []
            for mu in self.centers:
                z = (x - ca.DM(mu)) / ca.DM(self.widths)
                out.append(ca.exp(-0.5 * ca.sumsqr(z)))
            return ca.vertcat(*out)
        return self.phi_numpy(x)

    def _phi_grid(self, x):
        """On a tensor grid the Gaussian factors over coordinates, and the 1-D factors are shared:
        sum(points) 1-D factors instead of prod(points) exp calls; on uniform axes they come from
        the ratio form (``_ratio_parts``, 1 + q exp calls) or a per-axis recurrence."""
        if self._ratio_axes is not None:
            base, powers = self._ratio_parts(x)
            factors = [[q * r for q, r in zip(Q, pw)] for Q, pw in zip(self._ratio_constants, powers)]
            factors[0] = [base * f for f in factors[0]]
        else:
            factors = self._axis_factor_lists(x)
        out = []
        for index in np.ndindex(*self.grid_shape):  # C order, as the centres from meshgrid(ij).ravel()
            term = factors[0][index[0]]
            for j in range(1, self.dim):
                term = term * factors[j][index[j]]
            out.append(term)
        return ca.vertcat(*out)

    def _axis_factor_lists(self, x) -> list:
        axes = _grid_axes(self.centers, self.grid_shape)
        return [_axis_factors(x[j], axis, self.widths[j]) for j, axis in enumerate(axes)]

    @property
    def _ratio_axes(self):
        """``_ratio_axes_for`` the working precision (``working_precision``; double by default)."""
        return self._ratio_axes_by_precision[_PRECISION.get()]

    @cached_property
    def _ratio_axes_by_precision(self) -> dict:
        return {real: self._ratio_axes_for(*limits) for real, limits in EXP_RANGES.items()}

    def _ratio_axes_for(self, clamp: float, limit: float):
        """Per axis (c_0, eta, delta, S) when every axis admits the ratio form, else None.

        The ratio form: with z_j = (x_j - c_0j)/eta_j (widths from the first centre), delta_j the
        centre spacing and S_j the span in widths,

            Phi_i(x) = B(x) prod_j Q_j[i_j] r_j(x)^i_j,   B = exp(-|z|^2/2),
            r_j = exp(delta_j z_j - delta_j^2/2),         Q_j[i] = exp(-i (i - 1) delta_j^2 / 2),

        which is exact algebra (the exponents add up to -|z - c_i|^2/2). The argument of r_j is
        clamped from above at z_j = S_j + c, which keeps every power r_j^i <= exp(S_j (S_j + c));
        the form is used when those products stay below exp(limit) (``EXP_RANGES``: c = 40 and
        limit 600 in double). Where the clamp acts, B is below exp(-(S_j + c)^2/2) and the product,
        like every true Phi_i, is 0 in the working precision.
        B is computed from the unclamped z, so a NaN input gives NaN.
        """
        if self.grid_shape is None:
            return None
        out = []
        for axis, eta in zip(_grid_axes(self.centers, self.grid_shape), self.widths):
            u = _uniform_axis(axis, eta)
            if u is None:
                return None
            out.append((float(axis[0]), float(eta), u[0], u[1]))
        if sum(S * (S + clamp) for *_, S in out) >= limit:
            return None
        return tuple(out)

    @property
    def _ratio_constants(self) -> list:
        """Q_j[i] = exp(-i (i - 1) delta_j^2 / 2) per axis (the ratio form of ``_ratio_axes``)."""
        return [[float(np.exp(-0.5 * i * (i - 1) * delta * delta)) for i in range(p)]
                for (_, _, delta, _), p in zip(self._ratio_axes, self.grid_shape)]

    def _ratio_parts(self, x):
        """``(B, [[r_j^0, r_j^1, ...] per axis])`` of the ratio form (``_ratio_axes``)."""
        zs, powers = [], []
        for j, ((c0, eta, delta, span), p) in enumerate(zip(self._ratio_axes, self.grid_shape)):
            zs.append((x[j] - c0) * (1.0 / eta))
            # r_j = exp(a x_j - b) with the clamp on x_j: the shortest path into exp (the loop step
            # is latency-bound along its RK4 stages); fmin drops a NaN here, B below keeps it
            a = delta / eta
            x_hi = c0 + eta * (span + EXP_RANGES[_PRECISION.get()][0])
            r = ca.exp(a * ca.fmin(x[j], x_hi) - (a * c0 + 0.5 * delta * delta))
            powers.append(_powers(r, p))
        return ca.exp(-0.5 * _tree_sum([z * z for z in zs])), powers

    def fold_weights(self, weights):
        """Weights with the constants Q of the ratio form folded in, for ``weighted_sum(..., folded=True)``.

        A caller that contracts the same weights at many points (the RK4 stages of the rollout)
        folds them once. Off the ratio form the weights come back unchanged.

        Parameters
        ----------
        weights : SX/MX/DM column
            Weights of the l nodes.

        Returns
        -------
        SX/MX/DM column
        """
        if self._ratio_axes is None:
            return weights
        Q = self._ratio_constants[0]
        for Qj in self._ratio_constants[1:]:
            Q = np.multiply.outer(Q, Qj)
        return weights * ca.DM(np.ravel(Q))

    def weighted_sum(self, weights, x, folded: bool = False):
        """``weights^T Phi(x)`` without forming Phi when the centres are a tensor grid.

        On a grid Phi is the outer product of the 1-D factor vectors, so the sum is a tensor
        contraction: the weights, reshaped to the grid (C order), are contracted with the factors of
        the last axis, then of the one before, and so on: for the 7 x 5 pendulum basis 42
        multiply-adds instead of 35 products plus a 35-term dot product. In the ratio form
        (``_ratio_axes``) the factors are powers of r_j (1 + q exp calls, 3 for the pendulum), the
        constants Q sit in the weights (``fold_weights``) and B multiplies the contracted sum.
        The value equals ``weights @ Phi`` to rounding. Off a grid, or for numbers, it is the plain
        dot product.

        Parameters
        ----------
        weights : SX/MX column or array
            One weight per node (length ``size``).
        x : SX/MX column or array
            The point (length ``dim``).
        folded : bool
            ``weights`` already went through ``fold_weights``.

        Returns
        -------
        SX/MX scalar, or float for a numeric x
        """
        if not isinstance(x, (ca.SX, ca.MX, ca.DM)):
            if folded:
                raise ValueError("weighted_sum: folded weights need a symbolic x")
            return float(np.dot(np.asarray(weights, dtype=float).ravel(), self.phi_numpy(x)))
        if weights.shape[0] != self.size:
            raise ValueError(f"weights have length {weights.shape[0]}, basis size is {self.size}")
        if self.grid_shape is None:
            return ca.dot(weights, self.phi(x))
        if x.shape[0] != self.dim:
            raise ValueError(f"basis input has length {x.shape[0]}, basis dimension is {self.dim}")
        base = None
        if self._ratio_axes is not None:
            base, factors = self._ratio_parts(x)
            if not folded:
                weights = self.fold_weights(weights)
        else:
            factors = self._axis_factor_lists(x)
        # contract the first axis first and the last axis last: in the companion-form models the last
        # coordinate of an RK4 stage point is the last one known, so its factors enter last (the
        # loop step is latency-bound along its RK4 stages); B multiplies the sum at the very end
        terms = [weights[i] for i in range(self.size)]
        for j in range(self.dim):
            p, f = self.grid_shape[j], factors[j]
            stride = len(terms) // p
            terms = [_tree_sum([terms[i * stride + k] * f[i] for i in range(p)]) for k in range(stride)]
        return terms[0] if base is None else base * terms[0]

    def phi_numpy(self, x) -> np.ndarray:
        """Phi at numeric points.

        Parameters
        ----------
        x : array_like
            Shape (q,) or (N, q).

        Returns
        -------
        numpy.ndarray
            Shape (l,) or (N, l).
        """
        x = np.asarray(x, dtype=float)
        z = (x[..., None, :] - self.centers) / self.widths
        return np.exp(-0.5 * np.sum(z * z, axis=-1))

    def jacobian_numpy(self, x) -> np.ndarray:
        """The Jacobian dPhi/dx at a numeric point.

        Parameters
        ----------
        x : array_like
            Shape (q,).

        Returns
        -------
        numpy.ndarray
            Shape (l, q).
        """
        x = np.asarray(x, dtype=float)
        diff = x - self.centers
        return -(self.phi_numpy(x)[:, None]) * diff / self.widths**2

    @cached_property
    def phi_function(self) -> ca.Function:
        """Phi as a CasADi Function of x."""
        x = ca.SX.sym("x", self.dim)
        return ca.Function("Phi", [x], [self.phi(x)])

    # Lipschitz bounds ------------------------------------------------------------------------------
    @property
    def lipschitz_per_node(self) -> float:
        """sup_x ||dPhi_i/dx|| = e^{-1/2} / eta_min for every node."""
        return _EXP_HALF / float(np.min(self.widths))

    @cached_property
    def lipschitz(self) -> float:
        """Rigorous bound L_Phi >= sup_x ||dPhi/dx||_2 over all of R^q.

        Uses ``||J||_2 <= ||J||_F``. For a tensor grid the squared Frobenius norm separates over
        coordinates::

            ||J||_F^2 = sum_j A_j(x_j) prod_{k != j} B_k(x_k)
            A_j = sum_i (x_j - c_ij)^2 / eta_j^4 exp(-(x_j - c_ij)^2 / eta_j^2)
            B_k = sum_i exp(-(x_k - c_ik)^2 / eta_k^2)

        and each 1-D supremum is bounded by dense sampling plus a derivative margin. Otherwise
        the node-wise bound ``sqrt(l) e^{-1/2}/eta_min`` is used.
        """
        if self.grid_shape is None:
            return float(np.sqrt(self.size) * self.lipschitz_per_node)
        axes = _grid_axes(self.centers, self.grid_shape)
        sup_a, sup_b = [], []
        for c, eta in zip(axes, self.widths):
            sup_a.append(_sup_1d(c, eta, kind="a"))
            sup_b.append(_sup_1d(c, eta, kind="b"))
        total = 0.0
        for j in range(self.dim):
            term = sup_a[j]
            for k in range(self.dim):
                if k != j:
                    term *= sup_b[k]
            total += term
        return float(min(np.sqrt(total), np.sqrt(self.size) * self.lipschitz_per_node))


def _uniform_axis(axis: np.ndarray, eta: float):
    """(delta, span) in widths when the recurrence applies (uniform, >= 3 points, delta <= 5, span <= 20)."""
    c = np.asarray(axis, dtype=float)
    steps = np.diff(c) / eta
    uniform = c.size >= 3 and np.allclose(steps, steps[0], rtol=1e-12, atol=0.0)
    if not uniform or steps[0] > 5.0 or (c[-1] - c[0]) / eta > 20.0:
        return None
    return float(steps[0]), float((c[-1] - c[0]) / eta)


def _clamped_z(xj, c0: float, eta: float, span: float, clamp: float):
    """z = (x_j - c_0)/eta clamped from above to span + clamp (an if_else, not fmin, so NaN passes)."""
    z = (xj - c0) / eta
    return ca.if_else(z > span + clamp, span + clamp, z)


def _powers(r, count: int) -> list:
    """[1, r, r^2, ..., r^(count-1)] by squaring (dependency depth log2(count))."""
    out = [1.0, r][:count]
    for i in range(2, count):
        out.append(out[i // 2] * out[i - i // 2])
    return out


def _ratio_chain(z0, delta: float, count: int, first):
    """first * prod_{k<i} r_k for i = 0..count-1, with r_0 = exp(z0 delta - delta^2/2), r_{k+1} = r_k e^{-delta^2}."""
    r = ca.exp(z0 * delta - 0.5 * delta * delta)
    q = float(np.exp(-delta * delta))
    out = [first]
    value = first
    for i in range(count - 1):
        value = value * r
        if i < count - 2:
            r = r * q
        out.append(value)
    return out


def _axis_factors(xj, axis: np.ndarray, eta: float) -> list:
    """The 1-D Gaussian factors exp(-z_i^2/2), z_i = (x_j - c_i)/eta, along one grid axis.

    On a uniform axis (step delta = (c_{i+1} - c_i)/eta) the ratio of neighbours is
    r_i = exp(z_i delta - delta^2/2) and r_{i+1} = r_i q with q = exp(-delta^2), so two exp calls
    give the whole axis: phi_{i+1} = phi_i r_i. z_0 is clamped from above to S + c (S the axis
    span in widths, c of ``EXP_RANGES``: 40 in double) before the recurrence: beyond it every true
    factor underflows to 0 and the clamp keeps r_0 finite, so no 0 * inf arises. Below the axis no
    clamp is needed: there phi_0 and r_0 both fall to 0 (z = -inf gives 0 * 0), and the true
    factors decrease along the axis. The clamp is an if_else, not fmin, so that a NaN passes
    through. The recurrence is used for delta <= 5 and S <= 20 while r_0 <= exp(delta (S + c))
    stays below exp(limit) (always in double). Its relative error is below 1e-13 plus the
    conditioning of exp (1e-14 times |log phi|); where phi_0 underflows, later factors below 1e-60
    may come out as 0.
    Otherwise each factor is its own exp.
    """
    c = np.asarray(axis, dtype=float)
    u = _uniform_axis(c, eta)
    clamp, limit = EXP_RANGES[_PRECISION.get()]
    if u is None or u[0] * (u[1] + clamp) >= limit:
        return [ca.exp(-0.5 * ((xj - ci) / eta) ** 2) for ci in c]
    delta, span = u
    z0 = _clamped_z(xj, float(c[0]), eta, span, clamp)
    return _ratio_chain(z0, delta, c.size, ca.exp(-0.5 * z0 * z0))


def _tree_sum(terms: list):
    """Pairwise sum: a dependency chain of log2(len) additions instead of len - 1 (the loop step is
    latency-bound, so this shortens its critical path)."""
    while len(terms) > 1:
        pairs = [terms[i] + terms[i + 1] for i in range(0, len(terms) - 1, 2)]
        terms = pairs + ([terms[-1]] if len(terms) % 2 else [])
    return terms[0]


def _grid_axes(centers: np.ndarray, shape: tuple[int, ...]) -> list[np.ndarray]:
    grid = centers.reshape(*shape, len(shape))
    axes = []
    for j in range(len(shape)):
        index = [0] * len(shape)
        index[j] = slice(None)
        index.append(j)
        axes.append(np.asarray(grid[tuple(index)], dtype=float))
    return axes


def _sup_1d(c: np.ndarray, eta: float, kind: str) -> float:
    """Upper bound of sup_t sum_i h((t - c_i)/eta) for the 1-D sums of ``RBFBasis.lipschitz``.

    kind "a": h(z) = z^2 e^{-z^2} / eta^2; kind "b": h(z) = e^{-z^2}. The sum is sampled on a grid
    with step ``dt`` reaching 8 widths past the outer centres (beyond that both sums only decrease),
    and ``dt/2`` times a bound on the sum's derivative is added.
    """
    lo, hi = c.min() - 8 * eta, c.max() + 8 * eta
    dt = eta / 200.0
    t = np.arange(lo, hi + dt, dt)
    z = (t[:, None] - c[None, :]) / eta
    if kind == "a":
        vals = np.sum(z**2 * np.exp(-(z**2)), axis=1) / eta**2
        # |d/dt z^2 e^{-z^2}| = |2z(1-z^2)| e^{-z^2} / eta <= 0.9 / eta per node; sum over nodes
        # within reach is bounded by the count of nodes.
        deriv = len(c) * 0.9 / eta**3
    else:
        vals = np.sum(np.exp(-(z**2)), axis=1)
        deriv = len(c) * np.sqrt(2.0) * np.exp(-0.5) / eta
    return float(vals.max() + 0.5 * dt * deriv)
