"""Shipped example plants (DESIGN 7) and their designs.

- ``pendulum``: inverted pendulum on a cart, the usual adaptive-control benchmark.
- ``van_der_pol``: a second-order Van der Pol-type oscillator with state-dependent input gain.
- ``third_order``: n = 3, so that N(s) has degree 2 and b0 is non-trivial.
"""
from __future__ import annotations

import math

import casadi as ca

from .plant_registry import register_plant

__all__ = ["pendulum_design", "van_der_pol_design", "third_order_design", "BENCHMARK_DESIGNS"]


@register_plant("pendulum", defaults={"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5, "g_d": 1.5, "g0": 1.15})
def _pendulum(p: dict) -> dict:
    ga, mc, m, l = p["g_a"], p["m_c"], p["m"], p["l"]

    def S(x):
        return l * (4.0 / 3.0 - m * ca.cos(x[0]) ** 2 / (mc + m))

    def f(x):
        return (ga * ca.sin(x[0]) - m * l * x[1] ** 2 * ca.cos(x[0]) * ca.sin(x[0]) / (mc + m)) / S(x)

    def g(x):
        return (ca.cos(x[0]) / (mc + m)) / S(x)

    return dict(f=f, g=g, g_d=lambda x: p["g_d"] + 0 * x[0], g_sign=1, g0=p["g0"])


@register_plant("van_der_pol", defaults={"mu": 1.0, "beta": 0.3, "g_d": 1.35, "g0": 1.0})
def _van_der_pol(p: dict) -> dict:
    mu, beta = p["mu"], p["beta"]

    def f(x):
        return -x[0] + mu * (1 - x[0] ** 2) * x[1]

    def g(x):
        return 1.0 + beta * x[0] ** 2 / (1 + x[0] ** 2)

    return dict(f=f, g=g, g_d=lambda x: p["g_d"] + 0 * x[0], g_sign=1, g0=p["g0"])


@register_plant("third_order", defaults={"a": 1.0, "b": 0.5, "c": 0.3, "g_d": 2.6, "g0": 1.4})
def _third_order(p: dict) -> dict:
    a, b, c = p["a"], p["b"], p["c"]

    def f(x):
        return -a * x[0] + b * ca.sin(x[0]) * x[1] - c * x[2] + 0.2 * ca.tanh(x[1] * x[2])

    def g(x):
        return 2.0 + 0.5 * ca.cos(x[0])

    return dict(f=f, g=g, g_d=lambda x: p["g_d"] + 0 * x[0], g_sign=1, g0=p["g0"])




def pendulum_design():
    """The DESIGN 7 benchmark: T = 50 ms each way, h = 1 ms, y_d = (pi/30) sin t, d = 0.1 sin 2t."""
    from .design import Design

    return Design.from_dict(
        {
            "plant": {"name": "pendulum", "u_max": 50.0, "b_d": 0.1, "omega_lo": [-0.6, -1.5], "omega_hi": [0.6, 1.5],
                      "params": {"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5, "g_d": 2.0, "g0": 1.15}},
            "timing": {"h": 0.001, "T": 0.05, "rk4_substeps": 1},
            "model": {"poles": [-2.0, -2.0]},
            "basis": {"lo": [-0.6, -1.5], "hi": [0.6, 1.5], "points": [5, 5], "widths": [0.3, 0.75]},
            "observer": {"filter_roots": [-20.0], "alpha0": 40.0},
            "adaptation": {"learn": "f_only", "g_c": 1.35, "gamma": 2e4, "sigma": 1e-4, "projection": "box", "radius": 50.0},
            "predictor": {"kind": "rollout", "substeps": 20},
            "controller": {"lam": [10.0], "k": 10.0, "g_lo": 0.5},
            "reference": {"amplitude": math.pi / 30, "omega": 1.0},
            "scenario": {"t_final": 20.0, "x0": [0.05, 0.0], "xhat0": [0.0, 0.0], "disturbance": "sine",
                         "d_amplitude": 0.1, "d_omega": 2.0, "initial_radius": 0.05},
        }
    )


def van_der_pol_design():
    """Van der Pol-type plant, T = 20 ms each way."""
    from .design import Design

    return Design.from_dict(
        {
            "plant": {"name": "van_der_pol", "u_max": 30.0, "b_d": 0.1, "omega_lo": [-1.5, -2.0], "omega_hi": [1.5, 2.0],
                      "params": {"mu": 1.0, "beta": 0.3, "g_d": 1.35, "g0": 1.0}},
            "timing": {"h": 0.001, "T": 0.02, "rk4_substeps": 1},
            "model": {"poles": [-2.0, -2.0]},
            "basis": {"lo": [-1.5, -2.0], "hi": [1.5, 2.0], "points": [5, 5], "widths": [0.75, 1.0]},
            "observer": {"filter_roots": [-20.0], "alpha0": 40.0},
            "adaptation": {"learn": "f_only", "g_c": 1.15, "gamma": 1e4, "sigma": 1e-4, "projection": "box", "radius": 50.0},
            "predictor": {"kind": "rollout", "substeps": 20},
            "controller": {"lam": [5.0], "k": 5.0, "g_lo": 0.5},
            "reference": {"amplitude": 0.5, "omega": 1.0},
            "scenario": {"t_final": 20.0, "x0": [0.2, 0.0], "xhat0": [0.0, 0.0], "disturbance": "sine",
                         "d_amplitude": 0.1, "d_omega": 2.0, "initial_radius": 0.2},
        }
    )


def third_order_design():
    """Third-order plant (n = 3, N(s) of degree 2), T = 20 ms each way."""
    from .design import Design

    return Design.from_dict(
        {
            "plant": {"name": "third_order", "u_max": 40.0, "b_d": 0.05, "omega_lo": [-1.0, -1.0, -1.5],
                      "omega_hi": [1.0, 1.0, 1.5], "params": {"a": 1.0, "b": 0.5, "c": 0.3, "g_d": 2.6, "g0": 1.4}},
            "timing": {"h": 0.001, "T": 0.02, "rk4_substeps": 1},
            "model": {"poles": [-0.5, -0.5, -0.5]},
            "basis": {"lo": [-1.0, -1.0, -1.5], "hi": [1.0, 1.0, 1.5], "points": [3, 3, 3], "widths": [0.7, 0.7, 1.0]},
            "observer": {"filter_roots": [-15.0, -20.0], "alpha0": 40.0},
            "adaptation": {"learn": "f_only", "g_c": 2.2, "gamma": 5e3, "sigma": 1e-4, "projection": "box", "radius": 50.0},
            "predictor": {"kind": "rollout", "substeps": 20},
            "controller": {"lam": [4.0, 4.0], "k": 4.0, "g_lo": 1.0},
            "reference": {"amplitude": 0.3, "omega": 1.0},
            "scenario": {"t_final": 20.0, "x0": [0.1, 0.0, 0.0], "xhat0": [0.0, 0.0, 0.0], "disturbance": "sine",
                         "d_amplitude": 0.05, "d_omega": 2.0, "initial_radius": 0.1},
        }
    )


BENCHMARK_DESIGNS = {"pendulum": pendulum_design, "van_der_pol": van_der_pol_design, "third_order": third_order_design}
