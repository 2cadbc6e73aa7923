"""An independent plain-numpy implementation of the controller step (tests only).

Written from the equations in design/closed_loop.py's docstring, design/startup.py, design/adaptation_law.py,
design/shaping.py and docs/theory.md, without importing any ncskit code that computes them: only the numbers of
the design (gains, centres, settings), the documented state layout and the registry's declarations (which kinds
exist, which is an oracle) are read. Every registered predictor kind has its own numpy prediction here
(``PREDICTIONS``), written again from its description. The reference shaping's expm(A h) is computed here from
the poles (scipy), and the normalized basis directly as Phi / sum(Phi).

``NumpyController.events`` counts the steps where an option actually acted (the d_hat clip, the rate limit, the
hold, ...), so a test can check that it exercised them.
"""
from __future__ import annotations

import math
from collections import Counter

import numpy as np
from scipy.linalg import expm

from ncskit.design import controller_layout, predictor_kind


class NumpyController:
    def __init__(self, design, f=None, g=None):
        self.n = design.n
        tm = design.timing
        self.h, self.q, self.M = tm.h, tm.rk4_substeps, tm.m_sc + tm.m_ca
        self.hold = tm.startup == "hold"
        self.settle = int(round(tm.settle / tm.h))
        self.kind = design.predictor.kind
        self.oracle = predictor_kind(self.kind).oracle
        self.layout = controller_layout(design)
        self.block = design.predictor.block
        obs = design.observer
        self.eso = obs.disturbance == "estimate"
        if self.eso:
            self.L, self.l_d, self.d_max = design.eso.L, design.eso.l_d, obs.d_max
        else:
            self.L = design.gains.L
        self.A_s = design.companion.matrix
        ad = design.adaptation
        self.law = ad.law
        if self.law == "observer_error":
            self.A_N, self.B_N, self.C_N = design.gains.A_N, design.gains.B_N, design.gains.C_N
        self.rate_limit = ad.rate_limit
        self.mu = design.basis.centers
        self.eta = design.basis.widths
        self.normalized = design.basis_settings.normalized
        self.l = self.mu.shape[0]
        self.learn, self.g_c, self.gamma, self.sigma = ad.learn, ad.g_c, ad.gamma, ad.sigma
        self.projection, self.rho = ad.projection, ad.rho
        self.p = self.l if self.learn == "f_only" else 2 * self.l
        self.W0 = np.array(ad.prior) if ad.prior else np.zeros(self.p)
        ctl = design.controller
        self.lam, self.k, self.g_lo = np.array(ctl.lam), ctl.k, ctl.g_lo
        self.shaping = bool(ctl.shaping_poles)
        if self.shaping:
            coeffs = np.real(np.poly(np.array(ctl.shaping_poles, dtype=complex)))
            A = np.zeros((self.n, self.n))
            A[:-1, 1:] = np.eye(self.n - 1)
            A[-1, :] = -coeffs[1:][::-1]
            self.A_o, self.Phi_o = A, expm(A * self.h)
        self.u_max = design.plant_settings.u_max
        self.g_d_value = design.plant_settings.params.get("g_d")
        self.g_sign = 1
        self.f_true, self.g_true = f, g  # numpy callables for the true-model oracle
        self.e_n = np.zeros(self.n)
        self.e_n[-1] = 1.0
        self.events = Counter()

    # models ------------------------------------------------------------------------------------
    def phi(self, x):
        z = (x[None, :] - self.mu) / self.eta
        ph = np.exp(-0.5 * np.sum(z * z, axis=1))
        return ph / np.sum(ph) if self.normalized else ph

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
        if self.M == 0:
            return xi.copy()
        r_ = self.block
        Z = xi.copy()
        for j in range(self.M // r_):
            ubar = np.sum(chrono[j * r_:(j + 1) * r_]) / r_
            Z = self.rk4(Z, ubar, W, r_ * self.h, self.q, extra)
        return Z

    def held_disturbance(self, d_c):
        """b d_c over the rollout horizon (0 without the disturbance estimate)."""
        return 0.0 if d_c is None else self.e_n * d_c

    def smith_buffer(self, own):
        """[z_k, z_{k-1}, ..., z_{k-M}] as rows."""
        return own["zbuf"].reshape(self.M + 1, self.n)

    # one step ----------------------------------------------------------------------------------
    def step(self, y_m, r, valid, s):
        n, M, h = self.n, self.M, self.h
        fields = self.layout.unpack(np.asarray(s, dtype=float))
        fields = {k: v.copy() for k, v in fields.items()}
        xi, W, ubuf = fields["xi_hat"].copy(), fields["W"], fields["ubuf"]
        chrono = ubuf[::-1]
        # start-up
        started, control_on, first_on = True, True, False
        if self.hold:
            was, now = fields["started"][0] > 0.5, valid > 0.5
            started = was or now
            if now and not was:
                xi[0] = y_m  # the first measurement
                self.events["first"] += 1
            age = fields["age"][0] if self.settle else 0.0
            control_on = started and age >= self.settle
            first_on = control_on and (age == self.settle if self.settle else not was)
        y_t = (y_m - xi[0]) if valid > 0.5 else 0.0
        d_hat = d_c = None
        if self.eso:
            d_hat = fields["d_hat"][0]
            d_c = min(max(d_hat, -self.d_max), self.d_max)
            self.events["d_clipped"] += d_c != d_hat
        x_p = PREDICTIONS[self.kind](self, xi, chrono, W, y_t, fields, d_c)
        # reference shaping
        ref = np.array(r, dtype=float)
        if self.shaping:
            o = (x_p - ref[:n]) if first_on else fields["offset"]
            ref = np.concatenate([ref[:n] + o, [ref[n] + self.A_o[-1] @ o]])
        # control law
        e = x_p - ref[:n]
        Lam = np.concatenate([self.lam, [1.0]])
        sv = Lam @ e
        f0, g = self.f0_g(x_p, W)
        f_hat = f0 + self.A_s[-1] @ x_p
        g_cl = min(max(g, self.g_lo), self.g_d_value)
        u_raw = (-f_hat - (d_c or 0.0) + ref[n] - np.sum(self.lam * e[1:]) - self.k * sv) / g_cl
        u = min(max(u_raw, -self.u_max), self.u_max) if control_on else 0.0
        v = ubuf[-1] if M > 0 else u
        new_ubuf = np.concatenate([[u], ubuf])[:M]
        if not started:
            self.events["held"] += 1
            fields["ubuf"] = new_ubuf
            return u, self.layout.pack(**fields), x_p
        # observer
        xi_n = self.rk4(xi, v, W, h, self.q, self.held_disturbance(d_hat)) + h * self.L * y_t
        values = dict(xi_hat=xi_n, ubuf=new_ubuf)
        if self.eso:
            values["d_hat"] = d_hat + h * self.l_d * y_t
        # adaptation
        if self.law == "observer_error":
            zeta = fields["zeta"].reshape(self.p, n - 1).T  # column j = entry j
            ps = self.psi(xi, v)
            if n > 1:
                step = h * self.gamma * (self.C_N @ zeta) * y_t
                values["zeta"] = (zeta + h * (self.A_N @ zeta + np.outer(self.B_N, ps))).T.ravel()
            else:
                step = h * self.gamma * ps * y_t
                values["zeta"] = np.zeros(0)
        else:
            ps = self.psi(xi, v)
            step = h * self.gamma * ps * d_c / (1 + ps @ ps)
            if self.rate_limit != math.inf:
                change = abs(ps @ step)
                scale = min(1.0, h * self.rate_limit / change) if change > 0 else 1.0
                self.events["rate_limited"] += scale < 1.0
                step = step * scale
        if self.oracle or not control_on:
            W_n = W.copy()
        else:
            Ws = W + step - h * self.gamma * self.sigma * (W - self.W0)
            if self.projection == "box":
                W_n = np.clip(Ws, self.W0 - self.rho, self.W0 + self.rho)
            else:
                dist = np.linalg.norm(Ws - self.W0)
                W_n = self.W0 + (Ws - self.W0) * min(1.0, self.rho / dist) if dist > 0 else Ws
        values["W"] = W_n
        if self.shaping:
            values["offset"] = self.Phi_o @ o if control_on else fields["offset"]
            self.events["shaping_started"] += first_on
        if self.hold:
            values["started"] = 1.0
            if self.settle:
                values["age"] = min(age + 1, self.settle + 1)
        values.update(UPDATES.get(self.kind, lambda *args: {})(self, fields, u, W))
        fields.update(values)
        return u, self.layout.pack(**fields), x_p


def _smith(ref, xi, chrono, W, y_t, own, d_c):
    zbuf = ref.smith_buffer(own)
    return zbuf[0] + xi - zbuf[ref.M]


def _smith_update(ref, own, u, W):
    """The delay-free model one period ahead with u, shifted in front of the buffer."""
    zbuf = ref.smith_buffer(own)
    z_n = ref.rk4(zbuf[0], u, W, ref.h, ref.q)
    return {"zbuf": np.concatenate([z_n, zbuf[:ref.M].ravel()])}


PREDICTIONS = {
    "rollout": lambda ref, xi, chrono, W, y_t, own, d_c: ref.rollout(xi, chrono, W, ref.held_disturbance(d_c)),
    "rollout_innovation": lambda ref, xi, chrono, W, y_t, own, d_c: ref.rollout(
        xi, chrono, W, ref.L * y_t + ref.held_disturbance(d_c)),
    "smith": _smith,
    "none": lambda ref, xi, chrono, W, y_t, own, d_c: xi.copy(),
    "true_model": lambda ref, xi, chrono, W, y_t, own, d_c: ref.rollout(xi, chrono, W, ref.held_disturbance(d_c)),
}
"""x_p of every shipped predictor kind, from its description (design/predictors.py's table)."""

UPDATES = {"smith": _smith_update}
"""The next values of a kind's own state fields (kinds without fields keep none)."""
