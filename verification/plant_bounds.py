"""Rigorous bounds of the plant constants the proof takes as given, by interval branch and bound.

Every number here is a bound in the direction the proof needs (an upper bound of a supremum, a lower bound of an
infimum), computed by ``ncskit.verification.branch_bound`` over the box R = Omega x [-U, U] (or Omega) from the
design's true f and g as CasADi expressions. docs/theory.md, section "Rigorous constants", lists them:

- the Jacobian box J_lo <= dh/dx <= J_hi of h = f0 + g v on R (T6), componentwise;
- L_h = sup_R ||dh/dx - K|| (T6) and L_h^0 = sup_R ||dh/dx|| (T12);
- T3f, T3g: bounds of the directional third derivatives of f0 and g on Omega (the Frobenius norm of the
  third-derivative tensor bounds |D^3 r(x)[u, u, u]| for every unit u), for the Taylor remainders of (T2a);
- sup_Omega |f|, min_Omega g, max_Omega g (T18b);
- the margins of Assumption 3, inf_Omega (sign(g) g - g0) and inf_Omega (g_d - |g|) (T2b).

A bound that did not converge to its tolerance within the box budget is still rigorous (it is the largest upper
bound of the boxes kept); it is only looser, and ``PlantBounds.gaps`` reports how much.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .branch_bound import inf_bound, sup_bound, sup_norm_bound

__all__ = ["PlantBounds", "plant_bounds", "GAUSSIAN_THIRD_SUP", "gaussian_third_sup"]

# Relative tolerance of every branch and bound here: far below the digits a certificate prints.
RTOL = 1e-9
MAX_BOXES = 200_000


def gaussian_third_sup() -> float:
    """An upper bound of sup_z |z^3 - 3 z| e^{-z^2/2}, the third derivative of the unit Gaussian.

    The derivative of (z^3 - 3z) e^{-z^2/2} is -(z^4 - 6 z^2 + 3) e^{-z^2/2}, zero at z^2 = 3 -+ sqrt 6. At
    z^2 = 3 - sqrt 6 the value is sqrt(3 - sqrt 6) sqrt 6 e^{-(3 - sqrt 6)/2} = 1.38011905...; at z^2 = 3 + sqrt 6 it
    is 0.3749...; at infinity 0. The closed form is evaluated in double and rounded up by a relative 1e-12, far
    more than its rounding error.

    Returns
    -------
    float

    Examples
    --------
    >>> round(gaussian_third_sup(), 9)
    1.380119046
    """
    z2 = 3.0 - math.sqrt(6.0)
    return math.sqrt(z2) * math.sqrt(6.0) * math.exp(-z2 / 2.0) * (1.0 + 1e-12)


GAUSSIAN_THIRD_SUP = gaussian_third_sup()
"""sup |d^3/dt^3 e^{-t^2/2}|, rounded up: a Gaussian of width eta restricted to a line has third derivative at most
GAUSSIAN_THIRD_SUP / eta^3."""


@dataclass(frozen=True)
class PlantBounds:
    """The rigorous plant constants of one design (see the module docstring).

    Parameters
    ----------
    J_lo, J_hi : ndarray
        Rigorous lower and upper bounds of each component of dh/dx on R.
    L_h : float
        Rigorous upper bound of sup_R ||dh/dx - K||, K = (J_lo + J_hi) / 2.
    L_h_uncentred : float
        Rigorous upper bound of sup_R ||dh/dx||.
    T3f, T3g : float
        Rigorous upper bounds of the third-derivative tensors' Frobenius norms of f0 and g on Omega.
    f_abs_sup : float
        Rigorous upper bound of sup_Omega |f|.
    g_min, g_max : float
        Rigorous lower bound of min_Omega g and upper bound of max_Omega g.
    g_sign_margin, g_d_margin : float
        Rigorous lower bounds of inf_Omega (sign(g) g - g0) and inf_Omega (g_d - sign(g) g).
    gaps : dict
        Name -> upper - lower of the branch and bound (how far each bound may be above the true value).
    boxes : int
        Boxes evaluated in all.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> b = plant_bounds(pendulum_design())
    >>> bool(np.all(b.J_lo <= b.J_hi)), b.g_sign_margin > 0
    (True, True)
    """

    J_lo: np.ndarray
    J_hi: np.ndarray
    L_h: float
    L_h_uncentred: float
    T3f: float
    T3g: float
    f_abs_sup: float
    g_min: float
    g_max: float
    g_sign_margin: float
    g_d_margin: float
    gaps: dict
    boxes: int

    @property
    def K(self) -> np.ndarray:
        """Centre of the Jacobian box."""
        return 0.5 * (self.J_lo + self.J_hi)


def _third_norm(expr, x, n):
    H = ca.hessian(expr, x)[0]
    return ca.jacobian(ca.reshape(H, n * n, 1), x)


def _compute(design) -> PlantBounds:
    n = design.n
    plant = design.plant
    x = ca.SX.sym("x", n)
    v = ca.SX.sym("v")
    row = ca.DM(design.gains.A_s[-1, :]).T
    f = plant.f(x)
    f0 = f - ca.mtimes(row, x)
    g = plant.g(x)
    g_d = plant.g_d(x)
    U = float(plant.u_max)
    lo, hi = np.array(plant.omega.lo, float), np.array(plant.omega.hi, float)
    zlo, zhi = np.concatenate([lo, [-U]]), np.concatenate([hi, [U]])
    J = ca.jacobian(f0 + g * v, x).T
    gaps, boxes = {}, 0

    def keep(name, b):
        nonlocal boxes
        gaps[name] = float(b.gap)
        boxes += b.boxes
        return float(b.bound)

    opts = dict(rtol=RTOL, max_boxes=MAX_BOXES)
    jf = ca.Function("dh_dx", [ca.vertcat(x, v)], [J])
    J_lo = np.array([keep(f"J_lo[{i}]", inf_bound(jf, zlo, zhi, entry=i, **opts)) for i in range(n)])
    J_hi = np.array([keep(f"J_hi[{i}]", sup_bound(jf, zlo, zhi, entry=i, **opts)) for i in range(n)])
    K = 0.5 * (J_lo + J_hi)
    centred = ca.Function("dh_dx_centred", [ca.vertcat(x, v)], [J - ca.DM(K)])
    L_h = keep("L_h", sup_norm_bound(centred, zlo, zhi, **opts))
    L_h0 = keep("L_h_uncentred", sup_norm_bound(jf, zlo, zhi, **opts))
    T3f = keep("T3f", sup_norm_bound(ca.Function("d3f0", [x], [_third_norm(f0, x, n)]), lo, hi, **opts))
    T3g = keep("T3g", sup_norm_bound(ca.Function("d3g", [x], [_third_norm(g, x, n)]), lo, hi, **opts))
    f_abs = keep("f_abs_sup", sup_norm_bound(ca.Function("f", [x], [f]), lo, hi, ord=1, **opts))
    gf = ca.Function("g", [x], [g])
    g_min = keep("g_min", inf_bound(gf, lo, hi, **opts))
    g_max = keep("g_max", sup_bound(gf, lo, hi, **opts))
    sg = plant.g_sign * g
    m_sign = keep("g_sign_margin", inf_bound(ca.Function("g_sign_margin", [x], [sg - plant.g0]), lo, hi, **opts))
    m_d = keep("g_d_margin", inf_bound(ca.Function("g_d_margin", [x], [g_d - sg]), lo, hi, **opts))
    return PlantBounds(J_lo=J_lo, J_hi=J_hi, L_h=L_h, L_h_uncentred=L_h0, T3f=T3f, T3g=T3g, f_abs_sup=f_abs,
                       g_min=g_min, g_max=g_max, g_sign_margin=m_sign, g_d_margin=m_d, gaps=gaps, boxes=boxes)


class _ByPlant:
    """A design as a cache key: equal when f, g, g_d, the chain row of A_s, Omega, U, g0 and sign(g) are."""

    def __init__(self, design):
        self.design = design
        x = ca.SX.sym("x", design.n)
        plant = design.plant
        blob = ca.Function("p", [x], [plant.f(x), plant.g(x), plant.g_d(x)]).serialize()
        self.key = (blob, tuple(design.gains.A_s[-1, :]), tuple(plant.omega.lo), tuple(plant.omega.hi),
                    float(plant.u_max), float(plant.g0), int(plant.g_sign))

    def __hash__(self):
        return hash(self.key)

    def __eq__(self, other):
        return isinstance(other, _ByPlant) and other.key == self.key


@functools.lru_cache(maxsize=8)
def _cached(key: _ByPlant) -> PlantBounds:
    return _compute(key.design)


def plant_bounds(design) -> PlantBounds:
    """Rigorous plant constants of ``design`` (module docstring), kept for the last few plants.

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    PlantBounds

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> b = plant_bounds(pendulum_design())
    >>> bool(b.L_h <= b.L_h_uncentred + np.linalg.norm(b.K))
    True
    """
    return _cached(_ByPlant(design))
