"""The plant of eq. (1)-(2): a chain of integrators with unknown f, g and a bounded disturbance."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from .polynomials import require_finite

__all__ = ["Plant", "Box", "require_params"]

SXFun = Callable[[ca.SX], ca.SX]


def require_params(params: dict, positive=(), nonneg=(), why: str = "a physical length, mass or gain") -> dict:
    """``params`` when the named physical parameters have their signs; ``ValueError`` naming the first that has not.

    A plant builder calls it first, so that a length of 0 or a negative mass is refused by name instead of
    producing a division by zero in f or g.

    Parameters
    ----------
    params : dict
        The plant's parameters (name -> number).
    positive, nonneg : sequence of str
        Names that must be > 0, and >= 0.
    why : str
        The reason the message gives.

    Returns
    -------
    dict
        ``params``.

    Examples
    --------
    >>> require_params({"l": 0.0}, positive=("l",))
    Traceback (most recent call last):
    ...
    ValueError: plant.params.l = 0.0: must be > 0 (a physical length, mass or gain)
    """
    for names, ok, need in ((positive, lambda v: v > 0, "> 0"), (nonneg, lambda v: v >= 0, ">= 0")):
        for name in names:
            value = require_finite(f"plant.params.{name}", params[name])
            if not ok(float(value)):
                raise ValueError(f"plant.params.{name} = {params[name]!r}: must be {need} ({why})")
    return params


@dataclass(frozen=True)
class Box:
    """Axis-aligned box ``{x : lo <= x <= hi}`` (the compact set Omega).

    Parameters
    ----------
    lo, hi : tuple of float
        Lower and upper corners (``lo < hi`` in every coordinate).

    Examples
    --------
    >>> box = Box((-1.0, -2.0), (1.0, 2.0))
    >>> box.dim, box.contains([0.5, 0.0]), box.halfwidth.tolist()
    (2, True, [1.0, 2.0])
    """

    lo: tuple[float, ...]
    hi: tuple[float, ...]

    def __post_init__(self):
        lo = require_finite("omega.lo", self.lo)
        hi = require_finite("omega.hi", self.hi)
        if lo.shape != hi.shape or lo.ndim != 1:
            raise ValueError(f"omega: lo {self.lo!r} and hi {self.hi!r} must be vectors of one length")
        if np.any(hi <= lo):
            raise ValueError(f"omega = [{self.lo!r}, {self.hi!r}]: empty region (need lo < hi in every coordinate)")
        object.__setattr__(self, "lo", tuple(float(v) for v in lo))
        object.__setattr__(self, "hi", tuple(float(v) for v in hi))

    @property
    def dim(self) -> int:
        """Dimension of the box."""
        return len(self.lo)

    @property
    def center(self) -> np.ndarray:
        """Centre (lo + hi) / 2."""
        return 0.5 * (np.array(self.lo) + np.array(self.hi))

    @property
    def halfwidth(self) -> np.ndarray:
        """Half-widths (hi - lo) / 2."""
        return 0.5 * (np.array(self.hi) - np.array(self.lo))

    def require_near(self, name: str, x) -> np.ndarray:
        """``x`` when every coordinate is finite and at most one width of the box beyond it, else ``ValueError``.

        A start outside Omega is a legitimate experiment; one many widths away only overflows the model.

        Parameters
        ----------
        name : str
            The setting, for the message (``"scenario.x0"``).
        x : array_like
            A point of the box's dimension.

        Returns
        -------
        numpy.ndarray

        Examples
        --------
        >>> Box((-1.0,), (1.0,)).require_near("scenario.x0", [1e300])
        Traceback (most recent call last):
        ...
        ValueError: scenario.x0 = [1e+300]: x1 = 1e+300 is more than one width of Omega beyond Omega's [-1, 1] (the plant is modelled on Omega)
        """
        v = np.asarray(x, dtype=float)
        lo, hi = np.array(self.lo), np.array(self.hi)
        far = ~np.isfinite(v) | (v < lo - (hi - lo)) | (v > hi + (hi - lo))
        if np.any(far):
            i = int(np.argmax(far))
            raise ValueError(f"{name} = {v.tolist()}: x{i + 1} = {v[i]:g} is more than one width of Omega beyond "
                             f"Omega's [{lo[i]:g}, {hi[i]:g}] (the plant is modelled on Omega)")
        return v

    def contains(self, x, margin: float = 0.0) -> bool:
        """Whether x lies in the box shrunk by ``margin`` on every side.

        Parameters
        ----------
        x : array_like
            A point.
        margin : float
            Distance to keep from every face.

        Returns
        -------
        bool
        """
        x = np.asarray(x, dtype=float)
        return bool(np.all(x >= np.array(self.lo) + margin) and np.all(x <= np.array(self.hi) - margin))

    def grid(self, points_per_dim) -> np.ndarray:
        """Tensor grid of points (rows), endpoints included.

        Parameters
        ----------
        points_per_dim : int or sequence of int
            Points per coordinate.

        Returns
        -------
        (N, dim) array
        """
        pts = np.broadcast_to(np.asarray(points_per_dim, dtype=int), (self.dim,))
        axes = [np.linspace(l, h, int(p)) for l, h, p in zip(self.lo, self.hi, pts)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)


@dataclass(frozen=True)
class Plant:
    """SISO plant ``x_i' = x_{i+1}``, ``x_n' = f(x) + g(x) u(t-T) + d(t)``, ``y = x_1`` (eq. 1).

    Parameters
    ----------
    name : str
        Registry name (used by design files).
    n : int
        Order.
    f, g : callable
        Functions of a CasADi ``SX`` column of length ``n`` returning a scalar ``SX``. Unknown to the
        controller; used by the simulator, the true-model baseline and the assumption helpers.
    g_sign : int
        Known sign of g (+1 or -1).
    g_d : callable
        Known bound ``g_d(x) >= |g(x)|`` (Assumption 3), a function of ``SX``.
    g0 : float
        Lower bound ``|g(x)| >= g0 > 0`` on Omega (analysis only).
    b_d : float
        Disturbance bound ``|d| <= b_d``.
    omega : Box
        Region Omega on which the NN approximation is claimed.
    u_max : float
        Actuator saturation ``|u| <= u_max``.
    params : dict
        Physical parameters (kept for the design file and the hash).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> plant = pendulum_design().plant
    >>> plant.n, plant.g_sign, float(plant.f_function()([0.0, 0.0]))
    (2, 1, 0.0)
    """

    name: str
    n: int
    f: SXFun = field(repr=False)
    g: SXFun = field(repr=False)
    g_sign: int
    g_d: SXFun = field(repr=False)
    g0: float
    b_d: float
    omega: Box
    u_max: float
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.n, int) or self.n < 1:
            raise ValueError(f"plant.n = {self.n!r}: order must be an integer >= 1")
        if self.g_sign not in (1, -1):
            raise ValueError(f"plant.g_sign = {self.g_sign!r}: must be +1 or -1")
        for pname in ("g0", "b_d", "u_max"):
            require_finite(f"plant.{pname}", getattr(self, pname))
        if self.g0 <= 0:
            raise ValueError(f"plant.g0 = {self.g0!r}: Assumption 3 needs g0 > 0")
        if self.b_d < 0:
            raise ValueError(f"plant.b_d = {self.b_d!r}: disturbance bound must be >= 0")
        if self.u_max <= 0:
            raise ValueError(f"plant.u_max = {self.u_max!r}: saturation level must be > 0")
        if self.omega.dim != self.n:
            raise ValueError(f"plant.omega has dimension {self.omega.dim}, plant order is {self.n}")
        for pname, value in self.params.items():
            require_finite(f"plant.params.{pname}", value)
        self._require_finite_on_omega()

    def _require_finite_on_omega(self):
        """f, g and g_d finite at the corners and the centre of Omega (parameters that divide by zero fail here)."""
        points = np.vstack([self.omega.grid(2), self.omega.center[None, :]])
        x = self.symbols()
        fun = ca.Function("fgd", [x], [self.f(x), self.g(x), self.g_d(x)])
        for point in points:
            for name, value in zip(("f", "g", "g_d"), fun(point)):
                if not np.isfinite(float(value)):
                    raise ValueError(f"plant.{name} of plant {self.name!r}: {name}(x) = {float(value)} at x = {point.tolist()} "
                                     f"(plant.params = {self.params}): the parameters make the model singular")

    # symbolic pieces -----------------------------------------------------------------------------
    def symbols(self) -> ca.SX:
        """A fresh symbolic state.

        Returns
        -------
        casadi.SX
            Column ``x`` of length n.
        """
        return ca.SX.sym("x", self.n)

    def dynamics(self, x: ca.SX, u, d) -> ca.SX:
        """Right-hand side of eq. (1) with the applied input ``u`` and disturbance ``d``.

        Parameters
        ----------
        x : SX column
            State.
        u, d : SX or float
            Applied input u(t - T) and disturbance.

        Returns
        -------
        SX column
            x'.
        """
        xdot = [x[i + 1] for i in range(self.n - 1)]
        xdot.append(self.f(x) + self.g(x) * u + d)
        return ca.vertcat(*xdot)

    def _function(self, name: str, expression) -> ca.Function:
        """``x -> expression(x)`` as a CasADi Function called ``name``."""
        x = self.symbols()
        return ca.Function(name, [x], [expression(x)])

    def f_function(self) -> ca.Function:
        """f as a CasADi Function.

        Returns
        -------
        casadi.Function
            ``x -> f(x)``.
        """
        return self._function("f", self.f)

    def g_function(self) -> ca.Function:
        """g as a CasADi Function.

        Returns
        -------
        casadi.Function
            ``x -> g(x)``.
        """
        return self._function("g", self.g)

    def g_d_function(self) -> ca.Function:
        """The known bound g_d as a CasADi Function.

        Returns
        -------
        casadi.Function
            ``x -> g_d(x)``.
        """
        return self._function("g_d", self.g_d)
