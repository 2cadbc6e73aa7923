"""The controller's internal models: the NN model (DESIGN 3) and the true-model oracle.

NN model: h_hat(x, v) = g_c v + W^T psi(x, v), psi = [Phi(x); v Phi(x)] (or Phi(x) when only f
is learned), so f0_hat = W_f^T Phi and g_hat = g_c + W_g^T Phi. Both models expose
``rhs(x, v) = A_s x + b [f0_hat(x) + g_hat(x) v]`` and ``f_hat``/``g_hat`` for the control law,
where ``f_hat(x) = f0_hat(x) + [A_s x]_n`` estimates the paper's f.
"""
from __future__ import annotations

import casadi as ca

from .layout import weight_layout
__all__ = ["regressor", "NNModel", "TrueModel", "rk4"]


def regressor(design, x, v):
    """psi(x, v) as a CasADi column."""
    phi = design.basis.phi(x)
    if design.adaptation.learn == "f_only":
        return phi
    return ca.vertcat(phi, v * phi)


class NNModel:
    """The learned model with weights ``W`` (symbolic or numeric)."""

    def __init__(self, design, W):
        self.design = design
        self.W = W
        self.A_s = ca.DM(design.gains.A_s)
        self._split = weight_layout(design)
        self._folded = {}

    def _weights(self, part: str):
        """W_f or W_g, folded once for ``basis.weighted_sum(..., folded=True)``."""
        if part not in self._folded:
            W = self._split.get(self.W, "W_" + part)
            self._folded[part] = self.design.basis.fold_weights(W)
        return self._folded[part]

    def f0_hat(self, x):
        return self.design.basis.weighted_sum(self._weights("f"), x, folded=True)

    def g_hat(self, x):
        g_c = self.design.adaptation.g_c
        if self.design.adaptation.learn == "f_only":
            return g_c + 0 * x[0]
        return g_c + self.design.basis.weighted_sum(self._weights("g"), x, folded=True)

    def f_hat(self, x):
        return self.f0_hat(x) + ca.mtimes(self.A_s[-1, :], x)

    def held(self, v):
        """``x -> rhs(x, v)`` for an input v held over several evaluations (the stages of RK4).

        f0_hat + g_hat v = g_c v + (W_f + v W_g)^T Phi, so the weights are combined once per held
        input and every evaluation is one ``basis.weighted_sum``.
        """
        W_v = self._weights("f")
        if self.design.adaptation.learn == "f_and_g":
            W_v = W_v + v * self._weights("g")
        g_c_v = self.design.adaptation.g_c * v
        basis = self.design.basis

        def rhs(x):
            e_n = _e_n(x.shape[0])
            # the NN term last: one addition after it on the RK4 stage's critical path
            return (ca.mtimes(self.A_s, x) + e_n * g_c_v) + e_n * basis.weighted_sum(W_v, x, folded=True)

        return rhs

    def rhs(self, x, v):
        return self.held(v)(x)


def _e_n(n: int) -> ca.DM:
    e_n = ca.DM.zeros(n, 1)
    e_n[-1] = 1.0
    return e_n


class TrueModel:
    """The plant's own f and g (oracle; a baseline for comparison only)."""

    def __init__(self, design):
        self.design = design
        self.plant = design.plant
        self.A_s = ca.DM(design.gains.A_s)

    def f_hat(self, x):
        return self.plant.f(x)

    def g_hat(self, x):
        return self.plant.g(x)

    def f0_hat(self, x):
        return self.plant.f(x) - ca.mtimes(self.A_s[-1, :], x)

    def rhs(self, x, v):
        return self.plant.dynamics(x, v, 0.0)

    def held(self, v):
        """``x -> rhs(x, v)`` (input held)."""
        return lambda x: self.rhs(x, v)


def rk4(rhs, x, dt: float, steps: int):
    """``steps`` classical RK4 steps of size ``dt/steps`` for ``x' = rhs(x)`` (input held)."""
    hh = dt / steps
    for _ in range(steps):
        k1 = rhs(x)
        k2 = rhs(x + hh / 2 * k1)
        k3 = rhs(x + hh / 2 * k2)
        k4 = rhs(x + hh * k3)
        x = x + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x

