"""An independent plain-numpy implementation of the controller step (tests only).

Written from the equations in design/closed_loop.py's docstring and DESIGN.md, without importing
any ncskit code that computes them: only the numbers of the design (gains, centres, settings) are
read from the Design object. The state vector uses the documented layout.
"""
from __future__ import annotations

import numpy as np


class NumpyController:
    def __init__(self, design, f=None, g=None):
        self.n = design.n
        self.h = design.timing.h
        self.q = design.timing.rk4_substeps
        self.m = design.timing.m
        self.kind = design.predictor.kind
        self.S = design.predictor.blocks
        gains = design.gains
        self.A_s, self.L, self.A_N, self.B_N, self.C_N = gains.A_s, gains.L, gains.A_N, gains.B_N, gains.C_N
        self.mu = design.basis.centers
        self.eta = design.basis.widths
        self.l = self.mu.shape[0]
        ad = design.adaptation
        self.learn, self.g_c, self.gamma, self.sigma = ad.learn, ad.g_c, ad.gamma, ad.sigma
        self.projection, self.rho = ad.projection, ad.rho
        self.p = self.l if self.learn == "f_only" else 2 * self.l
        self.W0 = np.array(ad.prior) if ad.prior else np.zeros(self.p)
        ctl = design.controller
        self.lam, self.k, self.g_lo = np.array(ctl.lam), ctl.k, ctl.g_lo
        self.u_max = design.plant_settings.u_max
        self.g_d_value = design.plant_settings.params.get("g_d")
        self.g_sign = 1
        self.f_true, self.g_true = f, g  # numpy callables for the true-model oracle

    # models ------------------------------------------------------------------------------------
    def phi(self, x):
        z = (x[None, :] - self.mu) / self.eta
        return np.exp(-0.5 * np.sum(z * z, axis=1))

    def psi(self, x, v):
        ph = self.phi(x)
        return ph if self.learn == "f_only" else np.concatenate([ph, v * ph])

    def f0_g(self, x, W):
        if self.kind == "true_model":
            f0 = self.f_true(x) - self.A_s[-1] @ x
            return f0, self.g_true(x)
        ph = self.phi(x)
        f0 = W[: self.l] @ ph
        g = self.g_c if self.learn == "f_only" else self.g_c + W[self.l:] @ ph
        return f0, g

    def rhs(self, x, v, W):
        f0, g = self.f0_g(x, W)
        out = self.A_s @ x
        out[-1] += f0 + g * v
        return out

    def rk4(self, x, v, W, dt, steps, extra=0.0):
        hh = dt / steps
        for _ in range(steps):
            k1 = self.rhs(x, v, W) + extra
            k2 = self.rhs(x + hh / 2 * k1, v, W) + extra
            k3 = self.rhs(x + hh / 2 * k2, v, W) + extra
            k4 = self.rhs(x + hh * k3, v, W) + extra
            x = x + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    # one step ----------------------------------------------------------------------------------
    def split(self, s):
        n, p, m = self.n, self.p, self.m
        i = 0
        xi = s[i:i + n]; i += n
        zeta = s[i:i + (n - 1) * p].reshape(p, n - 1).T; i += (n - 1) * p  # column j = entry j
        W = s[i:i + p]; i += p
        ubuf = s[i:i + 2 * m]; i += 2 * m
        zbuf = s[i:].reshape(2 * m + 1, n) if self.kind == "smith" else None
        return xi, zeta, W, ubuf, zbuf

    def step(self, y_m, r, valid, s):
        n, m, h = self.n, self.m, self.h
        xi, zeta, W, ubuf, zbuf = self.split(np.asarray(s, dtype=float))
        y_t = (y_m - xi[0]) if valid > 0.5 else 0.0
        chrono = ubuf[::-1]
        if self.kind in ("rollout", "true_model", "rollout_innovation") and m > 0:
            extra = self.L * y_t if self.kind == "rollout_innovation" else 0.0
            r_ = 2 * m // self.S
            Z = xi.copy()
            for j in range(self.S):
                ubar = np.sum(chrono[j * r_:(j + 1) * r_]) / r_
                Z = self.rk4(Z, ubar, W, r_ * h, self.q, extra)
            x_p = Z
        elif self.kind == "smith":
            x_p = zbuf[0] + xi - zbuf[2 * m]
        else:
            x_p = xi.copy()
        # control law
        e = x_p - r[:n]
        Lam = np.concatenate([self.lam, [1.0]])
        sv = Lam @ e
        f0, g = self.f0_g(x_p, W)
        f_hat = f0 + self.A_s[-1] @ x_p
        g_cl = min(max(g, self.g_lo), self.g_d_value)
        u_raw = (-f_hat + r[n] - np.sum(self.lam * e[1:]) - self.k * sv) / g_cl
        u = min(max(u_raw, -self.u_max), self.u_max)
        v = ubuf[-1] if m > 0 else u
        xi_n = self.rk4(xi, v, W, h, self.q) + h * self.L * y_t
        ps = self.psi(xi, v)
        if n > 1:
            psi_f = self.C_N @ zeta
            zeta_n = zeta + h * (self.A_N @ zeta + np.outer(self.B_N, ps))
        else:
            psi_f = ps
            zeta_n = np.zeros((0, self.p))
        if self.kind == "true_model":
            W_n = W.copy()
        else:
            Ws = W + h * self.gamma * (psi_f * y_t - self.sigma * (W - self.W0))
            if self.projection == "box":
                W_n = np.clip(Ws, self.W0 - self.rho, self.W0 + self.rho)
            else:
                dist = np.linalg.norm(Ws - self.W0)
                W_n = self.W0 + (Ws - self.W0) * min(1.0, self.rho / dist) if dist > 0 else Ws
        parts = [xi_n, zeta_n.T.ravel(), W_n]
        if m > 0:
            parts.append(np.concatenate([[u], ubuf[:-1]]))
        if self.kind == "smith":
            z_n = self.rk4(zbuf[0], u, W, h, self.q)
            parts.append(np.concatenate([z_n, zbuf[:2 * m].ravel()]))
        return u, np.concatenate(parts), x_p
