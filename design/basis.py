"""Gaussian RBF basis of eqs. (6)-(8), with per-coordinate widths.

``Phi_i(x) = exp(-sum_j (x_j - mu_ij)^2 / (2 eta_j^2))``. With equal widths this is eq. (7).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from .polynomials import require_finite

__all__ = ["RBFBasis"]

_EXP_HALF = float(np.exp(-0.5))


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
        """Centres on a tensor grid over the box ``[lo, hi]`` (endpoints included)."""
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
        """Symbolic Phi(x) (l x 1) for an ``SX``/``MX`` column x, or numbers for a numpy vector."""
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
        sum(points) 1-D factors instead of prod(points) exp calls; on a uniform axis the factors
        come from a two-exp recurrence (``_axis_factors``)."""
        factors = [_axis_factors(x[j], axis, self.widths[j])
                   for j, axis in enumerate(_grid_axes(self.centers, self.grid_shape))]
        out = []
        for index in np.ndindex(*self.grid_shape):  # C order, as the centres from meshgrid(ij).ravel()
            term = factors[0][index[0]]
            for j in range(1, self.dim):
                term = term * factors[j][index[j]]
            out.append(term)
        return ca.vertcat(*out)

    def phi_numpy(self, x) -> np.ndarray:
        """Phi at points ``x`` of shape (q,) -> (l,) or (N, q) -> (N, l)."""
        x = np.asarray(x, dtype=float)
        z = (x[..., None, :] - self.centers) / self.widths
        return np.exp(-0.5 * np.sum(z * z, axis=-1))

    def jacobian_numpy(self, x) -> np.ndarray:
        """dPhi/dx at x (q,) -> (l, q)."""
        x = np.asarray(x, dtype=float)
        diff = x - self.centers
        return -(self.phi_numpy(x)[:, None]) * diff / self.widths**2

    @cached_property
    def phi_function(self) -> ca.Function:
        x = ca.SX.sym("x", self.dim)
        return ca.Function("Phi", [x], [self.phi(x)])

    # Lipschitz bounds ------------------------------------------------------------------------------
    @property
    def lipschitz_per_node(self) -> float:
        """sup_x ||dPhi_i/dx|| = e^{-1/2} / eta_min for every node (DESIGN 3)."""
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


_Z_CLAMP = 40.0  # exp(-40^2/2) underflows to 0 in double: beyond this every factor is 0 anyway


def _axis_factors(xj, axis: np.ndarray, eta: float) -> list:
    """The 1-D Gaussian factors exp(-z_i^2/2), z_i = (x_j - c_i)/eta, along one grid axis.

    On a uniform axis (step delta = (c_{i+1} - c_i)/eta) the ratio of neighbours is
    r_i = exp(z_i delta - delta^2/2) and r_{i+1} = r_i q with q = exp(-delta^2), so two exp calls
    give the whole axis: phi_{i+1} = phi_i r_i. z_0 is clamped to [-40, S + 40] (S the axis span in
    widths) before the recurrence: outside that range every true factor underflows to 0 and the
    clamp keeps r_0 finite, so no 0 * inf arises; a NaN passes through. The recurrence is used for
    delta <= 5 and S <= 20. Its relative error is below 1e-13 plus the conditioning of exp (1e-14
    times |log phi|); where phi_0 underflows, later factors below 1e-60 may come out as 0.
    Otherwise each factor is its own exp.
    """
    c = np.asarray(axis, dtype=float)
    steps = np.diff(c) / eta
    uniform = c.size >= 3 and np.allclose(steps, steps[0], rtol=1e-12, atol=0.0)
    if not uniform or steps[0] > 5.0 or (c[-1] - c[0]) / eta > 20.0:
        return [ca.exp(-0.5 * ((xj - ci) / eta) ** 2) for ci in c]
    delta = float(steps[0])
    span = (c[-1] - c[0]) / eta
    z = (xj - c[0]) / eta
    # if_else rather than fmin/fmax: fmin(NaN, a) = a would hide a NaN state
    z0 = ca.if_else(z < -_Z_CLAMP, -_Z_CLAMP, ca.if_else(z > span + _Z_CLAMP, span + _Z_CLAMP, z))
    phi = ca.exp(-0.5 * z0 * z0)
    r = ca.exp(z0 * delta - 0.5 * delta * delta)
    q = float(np.exp(-delta * delta))
    out = [phi]
    for _ in range(c.size - 1):
        phi = phi * r
        r = r * q
        out.append(phi)
    return out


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
