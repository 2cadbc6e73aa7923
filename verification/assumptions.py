"""What the proof takes as given, the checks of it (T2b, T3), and how it is computed from the true f, g.

The proof assumes, on the region R = Omega x [-U, U] (U = u_max, v = u(t - 2T)):

- a weight W* in the projection set with |h(x,v) - h*(x,v)| <= eps_bar, where h = f0 + g v is the
  true input-affine nonlinearity, h*(x,v) = g_c v + W*^T psi(x,v) the NN model at W*  (T2);
- |d| <= b_d and g_d(x) >= |g(x)| >= g0 > 0 (Assumption 3);
- the Jacobian box: J_lo <= dh/dx <= J_hi on R, its centre K and the centred Lipschitz constant
  L_h = sup_R ||dh/dx - K||                                                         (T6);
- delta_W = sup_R max_{W in projection set} |(W* - W)^T psi(x, v)|                  (T3).

``compute_assumptions`` obtains these from the true f, g for the shipped benchmarks, one step per function:
the dense grid of Omega and the plant's values on it (``_sample_plant``), W* by least squares constrained to the
projection set (``_fit_ideal_weight``), eps_f and eps_g as the grid maximum plus a second-order Taylor margin
between grid points plus a curvature margin (``_approximation_errors``, T2a), the ranges of f and g
(``_plant_ranges``), delta_W (``_weight_error_bound``, T3), and the Jacobian box and L_h as the larger of the grid
and IPOPT-multistart maxima (``_jacobian_box``, ``_centred_lipschitz``, T6).
"""
from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .certificate import jsonable_fields
from .checks import make_check
from .optimize import maximize

__all__ = ["Assumptions", "compute_assumptions", "assumption_checks", "grid_points", "set_radius", "weight_parts",
           "join_weights"]

# The fields of Assumptions that the certificate's JSON groups under "extra" (numbers from the same grid).
_GRID_FIELDS = ("grid_points", "hw", "L_h_grid", "f_abs_sup", "g_min", "g_max", "L_h_uncentred")


@dataclass(frozen=True)
class Assumptions:
    """The constants the theorems take as given (all on R = Omega x [-U, U]).

    Parameters
    ----------
    W_star : ndarray
        The ideal weight, inside the projection set.
    rho_star : float
        ||W* - W0|| (ball) or max_i |W*_i - W0_i| (box).
    eps_bar : float
        sup_R |h - h*| (T2).
    eps_f, eps_g : float
        sup_Omega |f0 - W_f*^T Phi| and sup_Omega |g - g_c - W_g*^T Phi| (the latter with W_g* = 0 when only f is
        learned), so eps_bar = eps_f + U eps_g.
    delta_W : float
        sup_R max_{W in set} |(W* - W)^T psi| (T3).
    b_d, g0, U : float
        Disturbance bound, Assumption 3 lower bound, input range of the analysis.
    J_lo, J_hi, K : ndarray
        Box of dh/dx on R and its centre.
    L_h : float
        sup_R ||dh/dx - K|| (T6).
    phi_sup, psi_sup : float
        sup_Omega ||Phi||, sup_R ||psi||.
    grid_points : int
        Points per coordinate of the grid of Omega the numbers were computed on.
    hw : ndarray
        Half grid steps: every point of Omega is within hw (componentwise) of a grid point.
    L_h_grid : float
        The grid part of L_h (before the IPOPT maxima).
    f_abs_sup : float
        sup_Omega |f| (grid plus Taylor margin).
    g_min, g_max : float
        The range of g on Omega (grid plus Taylor margin), for the clip condition (T18b).
    L_h_uncentred : float
        L_h^0 = sup_R ||dh/dx|| (not centred), for (T12).
    source : str
        How the numbers were obtained.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> asm = compute_assumptions(pendulum_design())
    >>> asm.delta_bar == asm.eps_bar + asm.delta_W + asm.b_d
    True
    """

    W_star: np.ndarray
    rho_star: float
    eps_bar: float
    eps_f: float
    eps_g: float
    delta_W: float
    b_d: float
    g0: float
    U: float
    J_lo: np.ndarray
    J_hi: np.ndarray
    K: np.ndarray
    L_h: float
    phi_sup: float
    psi_sup: float
    grid_points: int
    hw: np.ndarray
    L_h_grid: float
    f_abs_sup: float
    g_min: float
    g_max: float
    L_h_uncentred: float
    source: str = "computed"

    @property
    def delta_bar(self) -> float:
        """Total model-error bound eps_bar + delta_W + b_d (T4).

        Returns
        -------
        float
        """
        return self.eps_bar + self.delta_W + self.b_d

    def to_dict(self) -> dict:
        """The constants as plain JSON types, the grid numbers grouped under ``"extra"``.

        Returns
        -------
        dict
        """
        out = jsonable_fields(self)
        extra = {name: out.pop(name) for name in _GRID_FIELDS}
        return {**out, "extra": extra}


def grid_points(design) -> int:
    """Points per coordinate of the dense grid of Omega (about 4e4 points in total).

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    int

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> grid_points(pendulum_design())
    200
    """
    return max(9, int(round(40000 ** (1.0 / design.n))))


# ---- the weight vector W = [W_f; W_g] --------------------------------------------------------------------------
# The split of W into its f and g parts is defined here, once, for the verification layer; it is to follow the
# design layer's weight layout when that names one.

def weight_parts(design, W) -> tuple:
    """The f and g parts of a weight vector W = [W_f; W_g] (W_g = 0 when only f is learned).

    Parameters
    ----------
    design : ncskit.design.Design
    W : array of length ``design.regressor_size``

    Returns
    -------
    (W_f, W_g) : tuple of ndarray
        Each of length ``design.basis.size``.

    Examples
    --------
    >>> import numpy as np
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> W_f, W_g = weight_parts(d, np.arange(d.regressor_size, dtype=float))
    >>> W_f.size == W_g.size == d.basis.size, float(W_g[0]) == d.basis.size
    (True, True)
    """
    from ncskit.design.layout import weight_layout

    W = np.asarray(W, float)
    lay = weight_layout(design)
    if "W_g" not in lay.names:
        return lay.get(W, "W_f"), np.zeros(design.basis.size)
    return lay.get(W, "W_f"), lay.get(W, "W_g")


def join_weights(design, W_f, W_g) -> np.ndarray:
    """The weight vector W = [W_f; W_g] of ``design`` (W_f alone when only f is learned).

    Parameters
    ----------
    design : ncskit.design.Design
    W_f, W_g : ndarray
        The f and g parts (W_g is ignored when only f is learned).

    Returns
    -------
    ndarray of length ``design.regressor_size``

    Examples
    --------
    >>> import numpy as np
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> W = np.arange(d.regressor_size, dtype=float)
    >>> bool(np.array_equal(join_weights(d, *weight_parts(d, W)), W))
    True
    """
    return W_f if design.adaptation.learn == "f_only" else np.concatenate([W_f, W_g])


def set_radius(design, size: int) -> float:
    """sup ||W - W0||_2 over the projection set restricted to ``size`` of its coordinates: rho (ball) or
    rho sqrt(size) (box).

    Parameters
    ----------
    design : ncskit.design.Design
    size : int
        How many coordinates of W (p for the whole vector, l for one part).

    Returns
    -------
    float

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> set_radius(d, d.regressor_size) == d.adaptation.rho
    True
    """
    ad = design.adaptation
    return ad.rho if ad.projection == "ball" else ad.rho * math.sqrt(size)


def _psi_norm_factors(design) -> tuple:
    """sup over |v| <= U of ||(1, v)||_2 and ||(1, v)||_1: the factors between ||Phi|| and ||psi|| for
    psi = [Phi; v Phi] (both 1 when psi = Phi)."""
    if design.adaptation.learn == "f_only":
        return 1.0, 1.0
    U = float(design.plant.u_max)
    return float(np.sqrt(1.0 + U**2)), 1.0 + U


# ---- the checks of the assumptions ----------------------------------------------------------------------------

def assumption_checks(design, asm: Assumptions) -> list:
    """Assumption 3 (g_d >= |g| >= g0, sign of g) on a grid of Omega (T2b), and W* inside the projection set (T3).

    Parameters
    ----------
    design : ncskit.design.Design
    asm : Assumptions

    Returns
    -------
    list of Check
        ``assumption_g_bounds`` and ``projection_contains_W_star``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> [(c.name, c.passed) for c in assumption_checks(d, compute_assumptions(d))]
    [('assumption_g_bounds', True), ('projection_contains_W_star', True)]
    """
    plant = design.plant
    X = plant.omega.grid(41)
    g = np.array(plant.g_function()(X.T)).ravel()
    gd = np.array(plant.g_d_function()(X.T)).ravel()
    sg = plant.g_sign * g
    lo_margin = float(np.min(sg) - plant.g0)
    hi_margin = float(np.min(gd - np.abs(g)))
    out = [make_check(
        "assumption_g_bounds", min(lo_margin, hi_margin), 0.0, ">=",
        f"sign(g) g - g0 >= {lo_margin:.4g} and g_d - |g| >= {hi_margin:.4g} on a 41^n grid of Omega", "(T2b)")]
    ad = design.adaptation
    out.append(make_check(
        "projection_contains_W_star", asm.rho_star, ad.rho, "<=",
        f"{'||W*-W0||' if ad.projection == 'ball' else 'max|W*_i-W0_i|'} = {asm.rho_star:.4g} within the "
        f"{ad.projection} radius {ad.rho:g}; eps_bar = {asm.eps_bar:.4g}, delta_W = {asm.delta_W:.4g}", "(T3)"))
    return out


# ---- computing the assumptions from the true f, g -------------------------------------------------------------

@dataclass(frozen=True)
class _PlantSamples:
    """The dense grid of Omega and everything evaluated on it (N points, l basis functions)."""

    X: np.ndarray          # (N, n) grid points
    points: int            # per coordinate
    hw: np.ndarray         # half grid steps
    f0: np.ndarray         # f0 = f - A_s[n,:] x, its gradient (N, n) and Hessians (n, n, N)
    df0: np.ndarray
    H0: np.ndarray
    g: np.ndarray          # g, its gradient and Hessians
    dg: np.ndarray
    Hg: np.ndarray
    T3f: float             # bounds of the directional third derivatives of f0 and g
    T3g: float
    Phi: np.ndarray        # (N, l) basis values
    diff: np.ndarray       # (N, l, n) x - mu_i
    dPhi: np.ndarray       # (N, l, n) d Phi / dx
    third_phi: float       # sup over unit u of |d^3/dt^3 Phi_i(x + t u)|
    x: ca.SX               # the symbols and expressions of f0 and g (for the IPOPT maxima)
    f0_sx: ca.SX
    g_sx: ca.SX


def _plant_parts(design):
    """f0 = f - A_s[n,:] x and g as CasADi expressions of a symbol x."""
    x = ca.SX.sym("x", design.n)
    As_row = ca.DM(design.gains.A_s[-1, :]).T
    return x, design.plant.f(x) - ca.mtimes(As_row, x), design.plant.g(x)


def _third_bounds(design, X):
    """Bounds of the directional third derivatives of f0 and g on Omega: twice the sampled maximum of the
    Frobenius norm of the third-derivative tensor on a coarse grid (a sampled, not a proven, bound)."""
    n = design.n
    x, f0, g = _plant_parts(design)
    out = []
    for expr in (f0, g):
        H = ca.hessian(expr, x)[0]
        T = ca.jacobian(ca.reshape(H, n * n, 1), x)
        F = ca.Function("t3", [x], [ca.sumsqr(T)]).map(X[::7].shape[0])
        out.append(2.0 * float(np.sqrt(np.max(np.array(F(X[::7].T))))))
    return out


def _sample_plant(design) -> _PlantSamples:
    """Evaluate f0, g, their derivatives and the basis on the dense grid of Omega."""
    n = design.n
    plant = design.plant
    basis = design.basis
    lo, hi = np.array(plant.omega.lo), np.array(plant.omega.hi)
    pts = grid_points(design)
    X = plant.omega.grid(pts)
    x, f0, g = _plant_parts(design)
    parts = [f0, ca.jacobian(f0, x).T, ca.hessian(f0, x)[0], g, ca.jacobian(g, x).T, ca.hessian(g, x)[0]]
    res = ca.Function("plant_parts", [x], parts).map(X.shape[0])(X.T)
    T3f, T3g = _third_bounds(design, X)
    Phi = basis.phi_numpy(X)
    diff = X[:, None, :] - basis.centers[None, :, :]
    return _PlantSamples(
        X=X, points=pts, hw=0.5 * (hi - lo) / (pts - 1),
        f0=np.array(res[0]).ravel(), df0=np.array(res[1]).T, H0=np.array(res[2]).reshape(n, n, -1, order="F"),
        g=np.array(res[3]).ravel(), dg=np.array(res[4]).T, Hg=np.array(res[5]).reshape(n, n, -1, order="F"),
        T3f=T3f, T3g=T3g, Phi=Phi, diff=diff, dPhi=-Phi[:, :, None] * diff / basis.widths**2,
        # a Gaussian restricted to a line is a 1-D Gaussian of width >= eta_min: sup |z^3 - 3z| e^{-z^2/2} < 1.38
        third_phi=1.38 / float(np.min(basis.widths)) ** 3, x=x, f0_sx=f0, g_sx=g)


def _fit(Phi, target, W0, projection, rho):
    """Least squares W* = argmin ||Phi W - target|| restricted to the projection set of radius rho around W0.

    Ball: ridge towards W0, with the ridge weight raised by bisection until ||W - W0|| <= rho.
    Box: the unconstrained minimiser clipped into the box.
    """
    W_ls, *_ = np.linalg.lstsq(Phi, target, rcond=None)
    if projection == "box":
        return np.clip(W_ls, W0 - rho, W0 + rho)
    if np.linalg.norm(W_ls - W0) <= rho:
        return W_ls
    U, s, Vt = np.linalg.svd(Phi, full_matrices=False)
    r = target - Phi @ W0
    Ur = U.T @ r

    def W_of(kappa):
        return W0 + Vt.T @ (s / (s**2 + kappa) * Ur)

    lo, hi = 0.0, 1.0
    while np.linalg.norm(W_of(hi) - W0) > rho:
        hi *= 10.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.linalg.norm(W_of(mid) - W0) > rho:
            lo = mid
        else:
            hi = mid
    return W_of(hi)


def _fit_ideal_weight(design, s: _PlantSamples) -> tuple:
    """(W_f*, W_g*): the least-squares fit of f0 (and of g - g_c) on every 3rd grid point per coordinate, inside
    the projection set (any W* in the set is admissible: eps_bar is then evaluated for it on the full grid)."""
    ad = design.adaptation
    idx = np.arange(s.X.shape[0]).reshape((s.points,) * design.n)
    sub = idx[(slice(None, None, 3),) * design.n].ravel()
    W0f, W0g = weight_parts(design, design.prior)
    if ad.learn == "f_only":
        return _fit(s.Phi[sub], s.f0[sub], W0f, ad.projection, ad.rho), np.zeros(design.basis.size)
    # f and g jointly inside the set: the ball radius shared (split equally in squares), the box per entry
    rho_each = ad.rho if ad.projection == "box" else ad.rho / np.sqrt(2.0)
    return (_fit(s.Phi[sub], s.f0[sub], W0f, ad.projection, rho_each),
            _fit(s.Phi[sub], (s.g - ad.g_c)[sub], W0g, ad.projection, rho_each))


def _sup_margin(r, grad, hess, hw, third_bound):
    """sup over Omega of |r| from grid values, second-order Taylor around the nearest grid point (T2a)::

        max_j (|r_j| + sum_i |d_i r_j| hw_i + hw^T |H_j| hw / 2) + third_bound ||hw||^3 / 6

    where every point of Omega is within hw (componentwise) of a grid point and third_bound bounds the
    directional third derivative of r."""
    quad = 0.5 * np.einsum("i,ijk,j->k", hw, np.abs(hess), hw)
    return float(np.max(np.abs(r) + np.abs(grad) @ hw + quad) + third_bound * float(np.linalg.norm(hw)) ** 3 / 6.0)


def _rbf_hessian(Phi, diff, widths, W):
    """Hessian of W^T Phi at every grid point: sum_i W_i Phi_i (z_i z_i^T - D^-1), z_i = (x - mu_i)/eta^2 -> (n, n, N)."""
    z = diff / widths**2                                       # (N, l, n)
    H = np.einsum("nl,nli,nlj->ijn", Phi * W, z, z)
    H -= np.einsum("nl->n", Phi * W)[None, None, :] * np.diag(1.0 / widths**2)[:, :, None]
    return H


def _residual_sup(design, s: _PlantSamples, value, grad, hess, third, W) -> float:
    """sup_Omega |value - W^T Phi| (T2a), from the grid values, gradients and Hessians of ``value``."""
    return _sup_margin(value - s.Phi @ W, grad - np.einsum("nli,l->ni", s.dPhi, W),
                       hess - _rbf_hessian(s.Phi, s.diff, design.basis.widths, W), s.hw,
                       third + np.sum(np.abs(W)) * s.third_phi)


def _approximation_errors(design, s: _PlantSamples, Wf, Wg) -> tuple:
    """(eps_f, eps_g) of (T2): sup_Omega |f0 - W_f^T Phi| and sup_Omega |g - g_c - W_g^T Phi|."""
    eps_f = _residual_sup(design, s, s.f0, s.df0, s.H0, s.T3f, Wf)
    eps_g = _residual_sup(design, s, s.g - design.adaptation.g_c, s.dg, s.Hg, s.T3g, Wg)
    return eps_f, eps_g


def _taylor_margin(grad, hess, hw, third) -> np.ndarray:
    """Per grid point: how far a function can move within hw of it (first, second and third order)."""
    return np.abs(grad) @ hw + 0.5 * np.einsum("i,ijk,j->k", hw, np.abs(hess), hw) + \
        third * float(np.linalg.norm(hw)) ** 3 / 6


def _plant_ranges(design, s: _PlantSamples) -> tuple:
    """(sup_Omega |f|, min_Omega g, max_Omega g) with the Taylor margins of (T2a)."""
    row = design.gains.A_s[-1, :]
    f_margin = _taylor_margin(s.df0 + row[None, :], s.H0, s.hw, s.T3f)
    g_margin = _taylor_margin(s.dg, s.Hg, s.hw, s.T3g)
    f_abs_sup = float(np.max(np.abs(s.f0 + s.X @ row) + f_margin))
    return f_abs_sup, float(np.min(s.g - g_margin)), float(np.max(s.g + g_margin))


def _weight_error_bound(design, s: _PlantSamples, W_star) -> tuple:
    """(delta_W, phi_sup, psi_sup) of (T3): sup over x of max over the set of |(W* - W)^T psi|, with the
    Lipschitz margin of the sampled maxima (every term is Lipschitz with constant <= c L_Phi)."""
    ad = design.adaptation
    U = float(design.plant.u_max)
    rho = ad.rho
    dW = W_star - design.prior
    dWf, dWg = weight_parts(design, dW)
    norm2, norm1 = _psi_norm_factors(design)
    phi_norm = np.linalg.norm(s.Phi, axis=1)
    lin = np.abs(s.Phi @ dWf) + U * np.abs(s.Phi @ dWg)
    if ad.projection == "ball":
        vals = lin + rho * phi_norm * norm2
    else:
        vals = lin + rho * np.sum(s.Phi, axis=1) * norm1
    lphi = float(design.basis.lipschitz)
    step = float(np.linalg.norm(s.hw))
    c_lip = (np.linalg.norm(dW) + rho * np.sqrt(design.basis.size)) * norm1
    delta_W = float(np.max(vals) + c_lip * lphi * step)
    phi_sup = float(np.max(phi_norm) + lphi * step)
    return delta_W, phi_sup, phi_sup * norm2


def _grid_starts(s: _PlantSamples, U, indices) -> np.ndarray:
    """IPOPT starts (x, v) at grid points: index j < N is (X_j, -U), j >= N is (X_{j-N}, +U)."""
    N = s.X.shape[0]
    return np.array([np.concatenate([s.X[j % N], [(-U if j < N else U)]]) for j in indices])


def _jacobian_samples(design, s: _PlantSamples) -> list:
    """dh/dx on the grid at v = -U and v = +U (h is affine in v: its extremes over v lie there)."""
    U = float(design.plant.u_max)
    return [s.df0 + sgn * U * s.dg for sgn in (-1.0, 1.0)]


def _jacobian_symbolic(s: _PlantSamples):
    """(z, dh/dx) with z = (x, v): the Jacobian of h = f0 + g v as a CasADi expression."""
    v = ca.SX.sym("v")
    return ca.vertcat(s.x, v), ca.jacobian(s.f0_sx + s.g_sx * v, s.x).T


def _search_box(design):
    U = float(design.plant.u_max)
    lo, hi = np.array(design.plant.omega.lo), np.array(design.plant.omega.hi)
    return np.concatenate([lo, [-U]]), np.concatenate([hi, [U]])


def _jacobian_box(design, s: _PlantSamples) -> tuple:
    """(J_lo, J_hi) of (T6): componentwise extremes of dh/dx on R, the larger of the grid and IPOPT extremes."""
    U = float(design.plant.u_max)
    Jv = _jacobian_samples(design, s)
    J_lo = np.minimum(Jv[0].min(0), Jv[1].min(0))
    J_hi = np.maximum(Jv[0].max(0), Jv[1].max(0))
    z, Jh = _jacobian_symbolic(s)
    zlo, zhi = _search_box(design)
    for i in range(design.n):
        for sgn in (-1.0, 1.0):
            top = np.argsort(sgn * np.concatenate([Jv[0][:, i], Jv[1][:, i]]))[-4:]
            best, _ = maximize(z, sgn * Jh[i], zlo, zhi, _grid_starts(s, U, top))
            if sgn > 0:
                J_hi[i] = max(J_hi[i], best)
            else:
                J_lo[i] = min(J_lo[i], -best)
    return J_lo, J_hi


def _centred_lipschitz(design, s: _PlantSamples, K) -> tuple:
    """(L_h, its grid part) of (T6): sup_R ||dh/dx - K||, the larger of the grid and IPOPT maxima."""
    Jv = _jacobian_samples(design, s)
    dist = [np.linalg.norm(Jv[i] - K, axis=1) for i in (0, 1)]
    grid_Lh = float(max(dist[0].max(), dist[1].max()))
    top = np.argsort(np.concatenate(dist))[-6:]
    z, Jh = _jacobian_symbolic(s)
    zlo, zhi = _search_box(design)
    best, _ = maximize(z, ca.sumsqr(Jh - ca.DM(K)), zlo, zhi, _grid_starts(s, float(design.plant.u_max), top))
    return max(grid_Lh, float(np.sqrt(max(best, 0.0)))), grid_Lh


def _uncentred_lipschitz(design, s: _PlantSamples) -> float:
    """L_h^0 = sup_R ||dh/dx|| on the grid, for (T12)."""
    Jv = _jacobian_samples(design, s)
    return float(max(np.linalg.norm(Jv[0], axis=1).max(), np.linalg.norm(Jv[1], axis=1).max()))


def _compute(design) -> Assumptions:
    ad = design.adaptation
    plant = design.plant
    U = float(plant.u_max)
    s = _sample_plant(design)
    Wf, Wg = _fit_ideal_weight(design, s)
    W_star = join_weights(design, Wf, Wg)
    eps_f, eps_g = _approximation_errors(design, s, Wf, Wg)
    f_abs_sup, g_min, g_max = _plant_ranges(design, s)
    dW = W_star - design.prior
    rho_star = float(np.linalg.norm(dW)) if ad.projection == "ball" else float(np.max(np.abs(dW)))
    delta_W, phi_sup, psi_sup = _weight_error_bound(design, s, W_star)
    J_lo, J_hi = _jacobian_box(design, s)
    K = 0.5 * (J_lo + J_hi)
    L_h, L_h_grid = _centred_lipschitz(design, s, K)
    return Assumptions(
        W_star=W_star, rho_star=rho_star, eps_bar=eps_f + U * eps_g, eps_f=eps_f, eps_g=eps_g, delta_W=delta_W,
        b_d=float(plant.b_d), g0=float(plant.g0), U=U, J_lo=J_lo, J_hi=J_hi, K=K, L_h=L_h,
        phi_sup=phi_sup, psi_sup=psi_sup, grid_points=s.points, hw=s.hw, L_h_grid=L_h_grid, f_abs_sup=f_abs_sup,
        g_min=g_min, g_max=g_max, L_h_uncentred=_uncentred_lipschitz(design, s),
        source=f"computed from the true f, g on a {s.points}^{design.n} grid of Omega (least squares W* in the "
               "projection set)")


class _ByContent:
    """A design as a cache key: equal when everything ``compute_assumptions`` reads is equal."""

    def __init__(self, design):
        self.design = design
        x, f0, g = _plant_parts(design)
        plant, basis, ad = design.plant, design.basis, design.adaptation
        numbers = [plant.omega.lo, plant.omega.hi, plant.u_max, plant.b_d, plant.g0,
                   basis.centers.tolist(), basis.widths.tolist(), basis.grid_shape,
                   ad.learn, ad.projection, ad.rho, ad.g_c, design.prior.tolist()]
        blob = ca.Function("h", [x], [f0, g]).serialize() + json.dumps(numbers)
        self.key = hashlib.sha256(blob.encode()).hexdigest()

    def __hash__(self):
        return hash(self.key)

    def __eq__(self, other):
        return isinstance(other, _ByContent) and other.key == self.key


@functools.lru_cache(maxsize=8)
def _cached(by_content: _ByContent) -> Assumptions:
    return _compute(by_content.design)


def compute_assumptions(design) -> Assumptions:
    """The assumptions of the proof computed from the design's true f and g (see the module docstring).

    The last few results are kept, keyed by everything the computation reads (f0 and g exactly, Omega, U, b_d,
    g0, the basis, the projection set and g_c), so that designs differing elsewhere share them.

    Parameters
    ----------
    design : ncskit.design.Design

    Returns
    -------
    Assumptions

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> asm = compute_assumptions(pendulum_design())
    >>> bool(asm.rho_star <= pendulum_design().adaptation.rho)
    True
    """
    return _cached(_ByContent(design))
