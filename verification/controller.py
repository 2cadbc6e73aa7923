"""Theorem 2: the sliding variable of the true future state, the tracking radius (T15-T17), and the
saturation / clipping conditions on the ultimate set (T18)."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .checks import make_check
from .filters import l1_gain
from .optimize import maximize
from .predictor import box_vertices

__all__ = ["controller_radius", "tracking_gain", "saturation_checks"]


def closed_loop_matrix(lam, k) -> np.ndarray:
    """A_cl: companion matrix of (s + k)(s^{n-1} + lam_{n-1} s^{n-2} + ... + lam_1) (T16)."""
    lam_poly = np.concatenate([[1.0], np.asarray(lam, float)[::-1]])
    poly = np.polymul(lam_poly, [1.0, k])
    n = poly.size - 1
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -poly[1:][::-1]
    return A


def tracking_gain(lam, k) -> np.ndarray:
    """Per-component L1 gains of eps = (sI - A_cl)^-1 b w (T16): |eps_i|_sup <= gain_i |w|_sup."""
    A = closed_loop_matrix(lam, k)
    n = A.shape[0]
    b = np.zeros(n)
    b[-1] = 1.0
    return l1_gain(A, b, np.eye(n))


def controller_radius(design, asm, pred):
    """Bracket bound B (T15), r_s = B/k, and the componentwise tracking bounds (T16) from the prediction bound."""
    ctl = design.controller
    Lam = ctl.Lambda
    cvec = ctl.k * Lam
    cvec[1:] += np.asarray(ctl.lam, float)
    row = design.gains.A_s[-1, :]
    # Jacobian box of H = f + g u is the box of h shifted by the A_s row
    verts = box_vertices(asm.J_lo + row, asm.J_hi + row)
    Pinv = np.linalg.inv(pred["P"])
    lip = max(math.sqrt(float((cvec + th) @ Pinv @ (cvec + th))) for th in verts)
    B = lip * pred["r_pP"] + asm.delta_bar
    gains = tracking_gain(ctl.lam, ctl.k)
    track = gains * B
    lamP = math.sqrt(float(Lam @ Pinv @ Lam))
    return dict(r_s=B / ctl.k, bracket=B, track_box=track.tolist(), r_track=float(np.linalg.norm(track)),
                gains=gains.tolist(), lip=lip, Lam_e_p=lamP * pred["r_pP"])


def _phase_ref(design, phi):
    ref = design.reference
    n = design.n
    return [ref.amplitude * ref.omega**k * ca.sin(phi + k * math.pi / 2) + (ref.offset if k == 0 else 0)
            for k in range(n + 1)]


def control_law_sx(design, x_p, r, W):
    """The code's control law (closed_loop._control_law) as SX, with the model at weights W."""
    from ncskit.design.closed_loop import _control_law
    from ncskit.design.model import NNModel

    return _control_law(design, NNModel(design, W), x_p, ca.vertcat(*r))


def _tube_sup(design, phases: int = 3601) -> float:
    """sup over the reference tube of |f(x_d) - y_d^(n)|: dense phase grid + derivative margin (sampled)."""
    n = design.n
    ph = ca.SX.sym("ph")
    r = _phase_ref(design, ph)
    expr = design.plant.f(ca.vertcat(*r[:n])) - r[n]
    F = ca.Function("tube", [ph], [expr, ca.jacobian(expr, ph)]).map(phases)
    grid = np.linspace(0, 2 * math.pi, phases)
    v, dv = (np.abs(np.array(x)).ravel() for x in F(grid.reshape(1, -1)))
    return float(v.max() + 2.0 * dv.max() * math.pi / (phases - 1))


def _G_sup(design, ec, s_max, pts: int = 31, phases: int = 181) -> float:
    """sup |G| over phase in [0, 2 pi) and e_c in the box |e_c,i| <= ec_i with |Lambda^T e_c| <= s_max,
    x_p = x_d(phase) + e_c (T18a). Grid points are kept when within one grid step of the slab.

    Grid maximum plus a first-order margin: |dG/d e_c| and |dG/d phase| are bounded by their grid maxima
    times 2 (sampled), times the half grid steps."""
    n = design.n
    ctl = design.controller
    plant = design.plant
    e = ca.SX.sym("e", n)
    ph = ca.SX.sym("ph")
    r = _phase_ref(design, ph)
    xd = ca.vertcat(*r[:n])
    xp = xd + e
    Lam = ctl.Lambda
    G = -plant.f(xp) + r[n] - sum(ctl.lam[i] * e[i + 1] for i in range(n - 1)) - ctl.k * ca.dot(ca.DM(Lam), e)
    z = ca.vertcat(e, ph)
    F = ca.Function("G", [z], [G, ca.jacobian(G, z)])
    axes = [np.linspace(-c, c, pts) for c in ec] + [np.linspace(0, 2 * math.pi, phases, endpoint=False)]
    Z = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
    Lam_np = np.asarray(Lam, float)
    step = np.asarray(ec) * 2 / (pts - 1)
    keep = np.abs(Z[:, :n] @ Lam_np) <= s_max + float(np.abs(Lam_np) @ step)
    Z = Z[keep]
    Gv, Jv = F.map(Z.shape[0])(Z.T)
    Gv = np.abs(np.array(Gv).ravel())
    Jv = np.abs(np.array(Jv)).reshape(Z.shape[0], n + 1) if np.array(Jv).shape[0] == Z.shape[0] else \
        np.abs(np.array(Jv).T).reshape(Z.shape[0], n + 1)
    hw = np.concatenate([np.asarray(ec) / (pts - 1), [math.pi / phases]])
    return float(Gv.max() + 2.0 * Jv.max(axis=0) @ hw)


def _f_abs_sup_box(design, lo, hi, pts: int = 41) -> float:
    """sup |f| on the box [lo, hi] clipped to Omega: grid maximum + first-order margin + a curvature margin
    from twice the sampled maximum Hessian norm (sampled, not proven)."""
    plant = design.plant
    lo = np.maximum(lo, plant.omega.lo)
    hi = np.minimum(hi, plant.omega.hi)
    n = design.n
    axes = [np.linspace(a, b, pts) for a, b in zip(lo, hi)]
    X = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
    hw = 0.5 * (hi - lo) / (pts - 1)
    x = ca.SX.sym("x", n)
    f = plant.f(x)
    F = ca.Function("fgh", [x], [f, ca.jacobian(f, x), ca.sumsqr(ca.hessian(f, x)[0])]).map(X.shape[0])
    fv, gv, hv = (np.array(v) for v in F(X.T))
    grad = np.abs(gv.reshape(X.shape[0], n)) if gv.shape[0] == X.shape[0] else np.abs(gv.T.reshape(X.shape[0], n))
    H = 2.0 * float(np.sqrt(np.max(hv)))
    return float(np.max(np.abs(fv.ravel()) + grad @ hw) + 0.5 * H * float(hw @ hw))


def saturation_checks(design, asm, ctrl, pred, starts: int = 6, seed: int = 0):
    """``clip_inactive`` and ``saturation_inactive`` on the ultimate set (T18).

    The ultimate set: x_p = x_d(phase) + eps - e_p with ||eps|| <= r_track, |Lambda^T eps| <= r_s,
    ||e_p||_P <= r_pP, W in the projection set. IPOPT maximises |u_raw| (and the clip margins) from several
    starts; a bound from norms sits beside it and the verdict requires the bound below u_max.
    """
    n, p = design.n, design.regressor_size
    ad = design.adaptation
    plant = design.plant
    ctl = design.controller
    W0 = design.prior
    rng = np.random.default_rng(seed)
    checks = []
    sgn = plant.g_sign
    # ---- clipping of g_hat: needs g_lo <= sgn g_hat <= g_d on Omega x set (T18b)
    X = plant.omega.grid(41)
    gd_min = float(np.min(np.array(plant.g_d_function()(X.T)).ravel()))
    set_r = ad.radius if ad.projection == "ball" else ad.radius * math.sqrt(design.basis.size)
    if ad.learn == "f_only":
        g_lo_v = g_hi_v = sgn * ad.g_c
    else:
        # g_hat = g - r_g - (W_g* - W_g)^T Phi, |r_g| <= eps_g, ||W_g* - W_g|| <= rho* + set radius
        spread = asm.eps_g + (asm.rho_star + set_r) * asm.phi_sup
        g_lo_v = (asm.g_min if sgn > 0 else -asm.g_max) - spread
        g_hi_v = (asm.g_max if sgn > 0 else -asm.g_min) + spread
    margin = min(g_lo_v - ctl.g_lo, gd_min - g_hi_v)
    checks.append(make_check(
        "clip_inactive", margin, 0.0, ">",
        f"sign(g) g_hat in [{g_lo_v:.4g}, {g_hi_v:.4g}] inside the clip interval [{ctl.g_lo:.4g}, {gd_min:.4g}] "
        f"on Omega x set", "(T18b)"))
    # ---- saturation: bound from norms (T18a)
    lam = np.asarray(ctl.lam, float)
    # g_hat u_raw = -f_hat(x_p) + y_d^(n) - c_G^T e_c,  c_G = k Lambda + (0, lam_1..lam_{n-1}),  e_c = eps - e_p
    # -f(x_p) = -f(x_d) - theta^T e_c (mean value, theta in the Jacobian box of f), so (T18a)
    # |g_hat u_raw| <= sup_tube |f(x_d) - y_d^(n)| + max_theta [ L1((c_G+theta)^T (sI-A_cl)^-1 b) B
    #                  + ||c_G + theta||_{P^-1} r_pP ] + model error
    model_err = asm.eps_f + (asm.rho_star + set_r) * asm.phi_sup
    cG = ctl.k * ctl.Lambda
    cG[1:] += lam
    row = design.gains.A_s[-1, :]
    verts = box_vertices(asm.J_lo + row, asm.J_hi + row)
    # Jacobian box of f alone (v = 0 part): use the h box at v in [-U, U] shifted by the A_s row (contains it)
    A_cl = closed_loop_matrix(ctl.lam, ctl.k)
    bvec = np.zeros(n)
    bvec[-1] = 1.0
    Pinv = np.linalg.inv(pred["P"])
    lin = 0.0
    for th in verts:
        cc = cG + th
        l1 = float(l1_gain(A_cl, bvec, cc.reshape(1, n))[0])
        lin = max(lin, l1 * ctrl["bracket"] + math.sqrt(float(cc @ Pinv @ cc)) * pred["r_pP"])
    tube_term = _tube_sup(design)
    g_min = max(ctl.g_lo, g_lo_v)
    bound = (tube_term + lin + model_err) / g_min
    # ---- IPOPT maximisation of |u_raw| over the ultimate set
    phi = ca.SX.sym("phi")
    eps = ca.SX.sym("eps", n)
    ep = ca.SX.sym("ep", n)
    W = ca.SX.sym("W", p)
    z = ca.vertcat(phi, eps, ep, W)
    r = _phase_ref(design, phi)
    xd = ca.vertcat(*r[:n])
    x_p = xd + eps - ep
    u, u_raw, g_clip, f_hat, s = control_law_sx(design, x_p, r, W)
    Pp = ca.DM(pred["P"])
    Lam = ca.DM(ctl.Lambda)
    dWv = W - ca.DM(W0)
    cons = [ca.sumsqr(eps) - ctrl["r_track"] ** 2, ca.dot(Lam, eps) ** 2 - ctrl["r_s"] ** 2,
            ca.mtimes([ep.T, Pp, ep]) - pred["r_pP"] ** 2]
    if ad.projection == "ball":
        cons.append(ca.sumsqr(dWv) - ad.radius**2)
        wlo, whi = W0 - ad.radius, W0 + ad.radius
    else:
        wlo, whi = W0 - ad.radius, W0 + ad.radius
    cons_sx = ca.vertcat(*cons)
    lo = np.concatenate([[0.0], -np.full(n, ctrl["r_track"]), -np.full(n, 1e3), wlo])
    hi = np.concatenate([[2 * math.pi], np.full(n, ctrl["r_track"]), np.full(n, 1e3), whi])
    finite = np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.isfinite(ctrl["r_track"])
    if finite and ctrl["r_track"] < 1e3:
        S = lo + rng.uniform(0, 1, (starts, z.shape[0])) * (hi - lo)
        S[:, 1 + n:1 + 2 * n] = 0.0
        S[:, 1 + 2 * n:] = W0
        best, _ = maximize(z, u_raw**2, lo, hi, S, cons_sx, np.zeros(len(cons)))
        u_opt = math.sqrt(max(best, 0.0))
    else:
        u_opt = math.inf
    checks.append(make_check(
        "saturation_inactive", bound, plant.u_max, "<",
        f"|u_raw| on the ultimate set: norm bound {bound:.4g}, IPOPT maximum {u_opt:.4g}, vs u_max = {plant.u_max:g}",
        "(T18a)", extra_ok=u_opt < plant.u_max, data={"ipopt_max": u_opt}))
    return checks
