"""An independent plain-numpy implementation of the controller step (tests only).

Written from the equations in design/closed_loop.py's docstring and docs/theory.md, without importing
any ncskit code that computes them: only the numbers of the design (gains, centres, settings), the
documented state layout and the registry's declarations (which kinds exist, which is an oracle) are
read. Every registered predictor kind has its own numpy prediction here (``PREDICTIONS``), written
again from its description.
"""
from __future__ import annotations

import numpy as np

from ncskit.design import controller_layout, predictor_kind


class NumpyController:
    def __init__(self, design, f=None, g=None):
        self.n = design.n
        self.h = design.timing.h
        self.q = design.timing.rk4_substeps
        self.m = design.timing.m
        self.kind = design.predictor.kind
        self.oracle = predictor_kind(self.kind).oracle
        self.layout = controller_layout(design)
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
        if self.oracle:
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

    # predictors --------------------------------------------------------------------------------
    def rollout(self, xi, chrono, W, extra=0.0):
        if self.m == 0:
            return xi.copy()
        r_ = 2 * self.m // self.S
        Z = xi.copy()
        for j in range(self.S):
            ubar = np.sum(chrono[j * r_:(j + 1) * r_]) / r_
            Z = self.rk4(Z, ubar, W, r_ * self.h, self.q, extra)
        return Z

    def smith_buffer(self, own):
        """[z_k, z_{k-1}, ..., z_{k-2m}] as rows."""
        return own["zbuf"].reshape(2 * self.m + 1, self.n)

    # one step ----------------------------------------------------------------------------------
    def step(self, y_m, r, valid, s):
        n, m, h = self.n, self.m, self.h
        fields = self.layout.unpack(np.asarray(s, dtype=float))
        xi, W, ubuf = fields["xi_hat"], fields["W"], fields["ubuf"]
        zeta = fields["zeta"].reshape(self.p, n - 1).T  # column j = entry j
        y_t = (y_m - xi[0]) if valid > 0.5 else 0.0
        chrono = ubuf[::-1]
        x_p = PREDICTIONS[self.kind](self, xi, chrono, W, y_t, fields)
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
        if self.oracle:
            W_n = W.copy()
        else:
            Ws = W + h * self.gamma * (psi_f * y_t - self.sigma * (W - self.W0))
            if self.projection == "box":
                W_n = np.clip(Ws, self.W0 - self.rho, self.W0 + self.rho)
            else:
                dist = np.linalg.norm(Ws - self.W0)
                W_n = self.W0 + (Ws - self.W0) * min(1.0, self.rho / dist) if dist > 0 else Ws
        values = dict(xi_hat=xi_n, zeta=zeta_n.T.ravel(), W=W_n, ubuf=np.concatenate([[u], ubuf])[:2 * m])
        values.update(UPDATES.get(self.kind, lambda *args: {})(self, fields, u, W))
        return u, self.layout.pack(**values), x_p


def _smith(ref, xi, chrono, W, y_t, own):
    zbuf = ref.smith_buffer(own)
    return zbuf[0] + xi - zbuf[2 * ref.m]


def _smith_update(ref, own, u, W):
    """The delay-free model one period ahead with u, shifted in front of the buffer."""
    zbuf = ref.smith_buffer(own)
    z_n = ref.rk4(zbuf[0], u, W, ref.h, ref.q)
    return {"zbuf": np.concatenate([z_n, zbuf[:2 * ref.m].ravel()])}


PREDICTIONS = {
    "rollout": lambda ref, xi, chrono, W, y_t, own: ref.rollout(xi, chrono, W),
    "rollout_innovation": lambda ref, xi, chrono, W, y_t, own: ref.rollout(xi, chrono, W, ref.L * y_t),
    "smith": _smith,
    "none": lambda ref, xi, chrono, W, y_t, own: xi.copy(),
    "true_model": lambda ref, xi, chrono, W, y_t, own: ref.rollout(xi, chrono, W),
}
"""x_p of every shipped predictor kind, from its description (design/predictors.py's table)."""

UPDATES = {"smith": _smith_update}
"""The next values of a kind's own state fields (kinds without fields keep none)."""
