"""What the proof takes as given (DESIGN 3, issue 3), and the helper that computes it honestly.

The proof assumes, on the region R = Omega x [-U, U] (U = u_max, v = u(t - 2T)):

- a weight W* in the projection set with |h(x,v) - h*(x,v)| <= eps_bar, where h = f0 + g v is the
  true input-affine nonlinearity, h*(x,v) = g_c v + W*^T psi(x,v) the NN model at W*  (T2);
- |d| <= b_d and g_d(x) >= |g(x)| >= g0 > 0 (Assumption 3);
- the Jacobian box: J_lo <= dh/dx <= J_hi on R, its centre K and the centred Lipschitz constant
  L_h = sup_R ||dh/dx - K||                                                         (T6);
- delta_W = sup_R max_{W in projection set} |(W* - W)^T psi(x, v)|                  (T3).

``compute_assumptions`` obtains these from the true f, g for the shipped benchmarks: W* by least squares on a
dense grid of Omega (constrained to the projection set), eps_bar as the grid maximum plus a first-order Taylor
margin between grid points plus a curvature margin (T2a), and the Jacobian box and L_h as the larger of the grid
and IPOPT-multistart maxima.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from .optimize import maximize

__all__ = ["Assumptions", "compute_assumptions", "grid_points"]


@dataclass(frozen=True)
class Assumptions:
    """The constants the theorems take as given (all on R = Omega x [-U, U]).

    Attributes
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
    source : str
        How the numbers were obtained.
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
    source: str = "computed"
    extra: dict = field(default_factory=dict)

    @property
    def delta_bar(self) -> float:
        """Total model-error bound eps_bar + delta_W + b_d (T4)."""
        return self.eps_bar + self.delta_W + self.b_d

    def to_dict(self) -> dict:
        d = asdict(self)
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}


def grid_points(design) -> int:
    """Points per coordinate of the dense grid of Omega (about 4e4 points in total)."""
    return max(9, int(round(40000 ** (1.0 / design.n))))


_CACHE: dict = {}


def _key(design) -> tuple:
    ad = design.adaptation
    import json
    d = design.to_dict()
    # gamma and sigma do not enter the assumptions
    ad = {k: v for k, v in d["adaptation"].items() if k not in ("gamma", "sigma")}
    return json.dumps([d["plant"], d["basis"], d["model"], ad], sort_keys=True)


def _plant_functions(design):
    n = design.n
    x = ca.SX.sym("x", n)
    As_row = ca.DM(design.gains.A_s[-1, :]).T
    f0 = design.plant.f(x) - ca.mtimes(As_row, x)
    g = design.plant.g(x)
    out = [f0, ca.jacobian(f0, x).T, ca.hessian(f0, x)[0], g, ca.jacobian(g, x).T, ca.hessian(g, x)[0]]
    fun = ca.Function("plant_parts", [x], out)
    return fun, x, f0, g


def _eval_grid(fun, X):
    F = fun.map(X.shape[0])
    res = F(X.T)
    n = X.shape[1]
    f0 = np.array(res[0]).ravel()
    df0 = np.array(res[1]).T
    H0 = np.array(res[2]).reshape(n, n, -1, order="F")
    g = np.array(res[3]).ravel()
    dg = np.array(res[4]).T
    Hg = np.array(res[5]).reshape(n, n, -1, order="F")
    return f0, df0, H0, g, dg, Hg


def _third_bounds(design, X):
    """Bounds of the directional third derivatives of f0 and g on Omega: twice the sampled maximum of the
    Frobenius norm of the third-derivative tensor on a coarse grid (a sampled, not a proven, bound)."""
    n = design.n
    x = ca.SX.sym("x", n)
    As_row = ca.DM(design.gains.A_s[-1, :]).T
    out = []
    for expr in (design.plant.f(x) - ca.mtimes(As_row, x), design.plant.g(x)):
        H = ca.hessian(expr, x)[0]
        T = ca.jacobian(ca.reshape(H, n * n, 1), x)
        F = ca.Function("t3", [x], [ca.sumsqr(T)]).map(X[::7].shape[0])
        out.append(2.0 * float(np.sqrt(np.max(np.array(F(X[::7].T))))))
    return out


def _fit(Phi, target, W0, projection, radius):
    """Least squares W* = argmin ||Phi W - target|| restricted to the projection set around W0.

    Ball: ridge towards W0, with the ridge weight raised by bisection until ||W - W0|| <= radius.
    Box: the unconstrained minimiser clipped into the box.
    """
    W_ls, *_ = np.linalg.lstsq(Phi, target, rcond=None)
    if projection == "box":
        return np.clip(W_ls, W0 - radius, W0 + radius)
    if np.linalg.norm(W_ls - W0) <= radius:
        return W_ls
    U, s, Vt = np.linalg.svd(Phi, full_matrices=False)
    r = target - Phi @ W0
    Ur = U.T @ r

    def W_of(kappa):
        return W0 + Vt.T @ (s / (s**2 + kappa) * Ur)

    lo, hi = 0.0, 1.0
    while np.linalg.norm(W_of(hi) - W0) > radius:
        hi *= 10.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.linalg.norm(W_of(mid) - W0) > radius:
            lo = mid
        else:
            hi = mid
    return W_of(hi)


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


def compute_assumptions(design) -> Assumptions:
    """The assumptions of the proof computed from the design's true f and g (see module docstring)."""
    key = _key(design)
    if key in _CACHE:
        return _CACHE[key]
    n = design.n
    plant = design.plant
    basis = design.basis
    ad = design.adaptation
    U = float(plant.u_max)
    l = basis.size
    W0 = design.prior
    lo, hi = np.array(plant.omega.lo), np.array(plant.omega.hi)
    pts = grid_points(design)
    X = plant.omega.grid(pts)
    hw = 0.5 * (hi - lo) / (pts - 1)
    fun, xs, f0s, gs = _plant_functions(design)
    f0, df0, H0, g, dg, Hg = _eval_grid(fun, X)
    Phi = basis.phi_numpy(X)
    # d Phi / dx on the grid: (N, l, n)
    diff = X[:, None, :] - basis.centers[None, :, :]
    dPhi = -Phi[:, :, None] * diff / basis.widths**2
    # sup over unit u of |d^3/dt^3 Phi_i(x + t u)| <= 1.38 / eta_min^3 (1-D Gaussian of width >= eta_min)
    third_phi = 1.38 / float(np.min(basis.widths)) ** 3
    T3f, T3g = _third_bounds(design, X)

    # W* and the approximation errors (T2, T2a); W* is fitted on every 3rd grid point per coordinate (any W* in
    # the set is admissible: eps_bar is then evaluated for it on the full grid)
    idx = np.arange(X.shape[0]).reshape((pts,) * n)
    sub = idx[(slice(None, None, 3),) * n].ravel()
    radius = ad.radius
    if ad.learn == "f_only":
        Wf = _fit(Phi[sub], f0[sub], W0[:l], ad.projection, radius)
        Wg = np.zeros(l)
        W_star = Wf
    else:
        # fit f and g jointly inside the set: ball radius shared (split equally in squares), box per entry
        r_each = radius if ad.projection == "box" else radius / np.sqrt(2.0)
        Wf = _fit(Phi[sub], f0[sub], W0[:l], ad.projection, r_each)
        Wg = _fit(Phi[sub], (g - ad.g_c)[sub], W0[l:], ad.projection, r_each)
        W_star = np.concatenate([Wf, Wg])
    rf = f0 - Phi @ Wf
    grf = df0 - np.einsum("nli,l->ni", dPhi, Wf)
    Hrf = H0 - _rbf_hessian(Phi, diff, basis.widths, Wf)
    eps_f = _sup_margin(rf, grf, Hrf, hw, T3f + np.sum(np.abs(Wf)) * third_phi)
    rg = g - ad.g_c - Phi @ Wg
    grg = dg - np.einsum("nli,l->ni", dPhi, Wg)
    Hrg = Hg - _rbf_hessian(Phi, diff, basis.widths, Wg)
    eps_g = _sup_margin(rg, grg, Hrg, hw, T3g + np.sum(np.abs(Wg)) * third_phi)
    eps_bar = eps_f + U * eps_g
    # ranges of f and g on Omega (second-order Taylor margins as for eps)
    fvals = f0 + X @ design.gains.A_s[-1, :]
    fgrad = df0 + design.gains.A_s[-1, :][None, :]
    quad_f = np.abs(fgrad) @ hw + 0.5 * np.einsum("i,ijk,j->k", hw, np.abs(H0), hw) + T3f * float(np.linalg.norm(hw)) ** 3 / 6
    quad_g = np.abs(dg) @ hw + 0.5 * np.einsum("i,ijk,j->k", hw, np.abs(Hg), hw) + T3g * float(np.linalg.norm(hw)) ** 3 / 6
    f_abs_sup = float(np.max(np.abs(fvals) + quad_f))
    g_min, g_max = float(np.min(g - quad_g)), float(np.max(g + quad_g))
    dW = W_star - W0
    rho_star = float(np.linalg.norm(dW)) if ad.projection == "ball" else float(np.max(np.abs(dW)))

    # delta_W (T3): sup over x of max over the set of |(W* - W)^T psi|; psi = Phi or [Phi; v Phi]
    phi_norm = np.linalg.norm(Phi, axis=1)
    phi_l1 = np.sum(Phi, axis=1)
    lphi = float(basis.lipschitz)
    if ad.learn == "f_only":
        lin = np.abs(Phi @ dW)
        if ad.projection == "ball":
            vals = lin + radius * phi_norm
        else:
            vals = lin + radius * phi_l1
        vfac = 1.0
    else:
        a = Phi @ dW[:l]
        b = Phi @ dW[l:]
        lin = np.abs(a) + U * np.abs(b)
        if ad.projection == "ball":
            vals = lin + radius * phi_norm * np.sqrt(1.0 + U**2)
        else:
            vals = lin + radius * phi_l1 * (1.0 + U)
        vfac = 1.0 + U
    # Lipschitz margin of the sampled maximum: every term above is Lipschitz with constant <= c * L_Phi
    c_lip = (np.linalg.norm(dW) + radius * np.sqrt(l)) * vfac
    delta_W = float(np.max(vals) + c_lip * lphi * float(np.linalg.norm(hw)))
    phi_sup = float(np.max(phi_norm) + lphi * float(np.linalg.norm(hw)))
    psi_sup = phi_sup * (1.0 if ad.learn == "f_only" else float(np.sqrt(1.0 + U**2)))

    # Jacobian box of h = f0 + g v over R (h is affine in v: extremes at v = +-U) (T6)
    Jv = [df0 + s * U * dg for s in (-1.0, 1.0)]
    J_lo = np.minimum(Jv[0].min(0), Jv[1].min(0))
    J_hi = np.maximum(Jv[0].max(0), Jv[1].max(0))
    v = ca.SX.sym("v")
    z = ca.vertcat(xs, v)
    Jh = ca.jacobian(f0s + gs * v, xs).T
    zlo, zhi = np.concatenate([lo, [-U]]), np.concatenate([hi, [U]])
    for i in range(n):
        for sgn in (-1.0, 1.0):
            vals_i = sgn * np.concatenate([Jv[0][:, i], Jv[1][:, i]])
            top = np.argsort(vals_i)[-4:]
            starts = np.array([np.concatenate([X[j % X.shape[0]], [(-U if j < X.shape[0] else U)]]) for j in top])
            best, _ = maximize(z, sgn * Jh[i], zlo, zhi, starts)
            if sgn > 0:
                J_hi[i] = max(J_hi[i], best)
            else:
                J_lo[i] = min(J_lo[i], -best)
    K = 0.5 * (J_lo + J_hi)
    dist = [np.linalg.norm(Jv[s] - K, axis=1) for s in (0, 1)]
    grid_Lh = float(max(dist[0].max(), dist[1].max()))
    top = np.argsort(np.concatenate(dist))[-6:]
    starts = np.array([np.concatenate([X[j % X.shape[0]], [(-U if j < X.shape[0] else U)]]) for j in top])
    best, _ = maximize(z, ca.sumsqr(Jh - ca.DM(K)), zlo, zhi, starts)
    L_h = max(grid_Lh, float(np.sqrt(max(best, 0.0))))

    out = Assumptions(
        W_star=W_star, rho_star=rho_star, eps_bar=eps_bar, eps_f=eps_f, eps_g=eps_g, delta_W=delta_W,
        b_d=float(plant.b_d), g0=float(plant.g0), U=U, J_lo=J_lo, J_hi=J_hi, K=K, L_h=L_h,
        phi_sup=phi_sup, psi_sup=psi_sup,
        source=f"computed from the true f, g on a {pts}^{n} grid of Omega (least squares W* in the projection set)",
        extra={"grid_points": pts, "hw": hw.tolist(), "L_h_grid": grid_Lh, "f_abs_sup": f_abs_sup, "g_min": g_min, "g_max": g_max, "L_h_uncentred": float(
            max(np.linalg.norm(Jv[0], axis=1).max(), np.linalg.norm(Jv[1], axis=1).max()))},
    )
    _CACHE[key] = out
    return out
