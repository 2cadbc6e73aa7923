"""The controller's internal models: the NN model and the true-model oracle, and the RK4 step.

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
    """The regressor psi(x, v) = [Phi(x); v Phi(x)] (Phi(x) when only f is learned), as in ``weight_layout``.

    Parameters
    ----------
    design : Design
    x : SX column
        State (length n).
    v : SX or float
        Input.

    Returns
    -------
    SX column
        Length ``design.regressor_size``.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> regressor(d, ca.SX.sym("x", 2), 1.0).shape == (d.regressor_size, 1)
    True
    """
    phi = design.basis.phi(x)
    if design.adaptation.learn == "f_only":
        return phi
    return ca.vertcat(phi, v * phi)


class NNModel:
    """The learned model h_hat(x, v) = g_c v + W^T psi(x, v) with weights ``W`` (symbolic or numeric).

    Parameters
    ----------
    design : Design
    W : SX/DM column or array
        The weights [W_f; W_g] (``weight_layout``).

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> d = pendulum_design()
    >>> model = NNModel(d, ca.DM(d.prior))
    >>> float(model.g_hat(ca.DM([0.0, 0.0]))) > 0
    True
    """

    def __init__(self, design, W):
        self.design = design
        self.W = W
        self.A_s = ca.DM(design.companion.matrix)
        self._split = weight_layout(design)
        self._folded = {}

    def _weights(self, part: str):
        """W_f or W_g, folded once for ``basis.weighted_sum(..., folded=True)``."""
        if part not in self._folded:
            W = self._split.get(self.W, "W_" + part)
            self._folded[part] = self.design.basis.fold_weights(W)
        return self._folded[part]

    def f0_hat(self, x):
        """The learned f0: f0_hat(x) = W_f^T Phi(x).

        Parameters
        ----------
        x : SX/DM column
            Where the NN is evaluated.

        Returns
        -------
        SX/DM scalar
        """
        return self.design.basis.weighted_sum(self._weights("f"), x, folded=True)

    def g_hat(self, x):
        """The learned input gain g_hat(x) = g_c + W_g^T Phi(x) (g_c when only f is learned).

        Parameters
        ----------
        x : SX/DM column
            Where the gain is evaluated.

        Returns
        -------
        SX/DM scalar
            Before the clip to [g_lo, g_d] of the control law.
        """
        g_c = self.design.adaptation.g_c
        if self.design.adaptation.learn == "f_only":
            return g_c + 0 * x[0]
        return g_c + self.design.basis.weighted_sum(self._weights("g"), x, folded=True)

    def f_hat(self, x):
        """The estimate of the plant's f: f_hat(x) = f0_hat(x) + [A_s x]_n.

        Parameters
        ----------
        x : SX/DM column
            Point of the estimate (the control law uses x_p).

        Returns
        -------
        SX/DM scalar
        """
        return self.f0_hat(x) + ca.mtimes(self.A_s[-1, :], x)

    def held(self, v):
        """``x -> rhs(x, v)`` for an input v held over several evaluations (the stages of RK4).

        f0_hat + g_hat v = g_c v + (W_f + v W_g)^T Phi, so the weights are combined once per held
        input and every evaluation is one ``basis.weighted_sum``.

        Parameters
        ----------
        v : SX or float
            The held input.

        Returns
        -------
        callable
            ``rhs(x)``.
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
        """A_s x + b [f0_hat(x) + g_hat(x) v].

        Parameters
        ----------
        x : SX/DM column
            State.
        v : SX or float
            Input.

        Returns
        -------
        SX/DM column
        """
        return self.held(v)(x)


def _e_n(n: int) -> ca.DM:
    e_n = ca.DM.zeros(n, 1)
    e_n[-1] = 1.0
    return e_n


class TrueModel:
    """The plant's own f and g in the place of the NN model (oracle; a baseline for comparison only).

    Parameters
    ----------
    design : Design

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> float(TrueModel(pendulum_design()).f_hat(ca.DM([0.0, 0.0])))
    0.0
    """

    def __init__(self, design):
        self.design = design
        self.plant = design.plant
        self.A_s = ca.DM(design.companion.matrix)

    def f_hat(self, x):
        """The plant's f, used in the place of the estimate.

        Parameters
        ----------
        x : SX/DM column
            Point where f is evaluated.

        Returns
        -------
        SX/DM scalar
            f(x).
        """
        return self.plant.f(x)

    def g_hat(self, x):
        """The plant's g, used in the place of the estimate.

        Parameters
        ----------
        x : SX/DM column
            Point where g is evaluated.

        Returns
        -------
        SX/DM scalar
            g(x).
        """
        return self.plant.g(x)

    def f0_hat(self, x):
        """The plant's f0 = f - [A_s x]_n.

        Parameters
        ----------
        x : SX/DM column
            Point where f0 is evaluated.

        Returns
        -------
        SX/DM scalar
            f0(x).
        """
        return self.plant.f(x) - ca.mtimes(self.A_s[-1, :], x)

    def rhs(self, x, v):
        """The plant's own right-hand side, with input v and d = 0.

        Parameters
        ----------
        x : SX/DM column
            Plant state.
        v : SX or float
            Applied input.

        Returns
        -------
        SX/DM column
            x'.
        """
        return self.plant.dynamics(x, v, 0.0)

    def held(self, v):
        """The plant's right-hand side as a function of x alone, v held.

        Parameters
        ----------
        v : SX or float
            Input held over the evaluations.

        Returns
        -------
        callable
            ``x -> rhs(x, v)``.
        """
        return lambda x: self.rhs(x, v)


def rk4(rhs, x, dt: float, steps: int):
    """``steps`` classical RK4 steps of size ``dt/steps`` for ``x' = rhs(x)`` (input held).

    Parameters
    ----------
    rhs : callable
        ``rhs(x)``, symbolic or numeric.
    x : SX/DM column or array
        Initial state.
    dt : float
        Interval.
    steps : int
        Number of RK4 steps over ``dt``.

    Returns
    -------
    SX/DM column or array
        The state after ``dt``.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(rk4(lambda x: -x, np.array([1.0]), 1.0, 10)[0]), 6)  # exp(-1) = 0.367879...
    0.36788
    """
    hh = dt / steps
    for _ in range(steps):
        k1 = rhs(x)
        k2 = rhs(x + hh / 2 * k1)
        k3 = rhs(x + hh / 2 * k2)
        k4 = rhs(x + hh * k3)
        x = x + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x

