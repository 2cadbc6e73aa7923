"""Shipped example plants and their designs (examples/*.toml are these designs, saved).

- ``pendulum``: inverted pendulum on a cart, the usual adaptive-control benchmark.
- ``van_der_pol``: a second-order Van der Pol-type oscillator with state-dependent input gain.
- ``third_order``: n = 3, so that N(s) has degree 2 and b0 is non-trivial.
"""
from __future__ import annotations

import math

import casadi as ca

from .plant_registry import register_plant

__all__ = ["pendulum_design", "pendulum_fast_design", "van_der_pol_design", "third_order_design", "BENCHMARK_DESIGNS"]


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




# W0 for the pendulum: batch least squares on the shipped recorded (y, u) data,
# ncskit.verification.identification.identify_prior(pendulum_design()) on verification/data/pendulum_id.csv
# (tests/verification/test_identification.py checks that it reproduces these numbers).
PENDULUM_PRIOR = [
    -352.848322716533, 285.4126284565381, 253.5241045865082, -609.5418337422216,
    281.84732458583863, 1242.8377880634685, -948.7059573107073, -1336.6819161035694,
    2728.132128682969, -1360.7452851702815, -2518.811512438146, 2476.2181968895216,
    1864.1861875231573, -4829.5311018279635, 2651.50995895706, 3387.9411679181153,
    -4357.498714238914, -528.4454150778324, 4612.61104754702, -2958.7468821094126,
    -3050.5528324534807, 4836.3001020437205, -1379.547722947513, -2343.8458190134716,
    2030.4892138899772, 1681.3087422489766, -3107.3213232784847, 1639.0839778645484,
    444.92442088419244, -833.7204878262698, -409.85379271227293, 852.2494481911444,
    -538.6145973765007, 1.8833240593889968, 193.15468541447564, -11.698814964628582,
    4.665917863606865, -17.881561572476016, 26.287103715102717, -26.798729995122017,
    56.379863868902305, -50.428251093816925, 109.83650576702928, -130.93111082748783,
    112.57289930659135, -149.43790644820797, 207.22056333731143, -349.0618326602853,
    349.0520929359268, -248.37940491864447, 246.99655199082406, -423.24735417337934,
    637.8983284285357, -573.726836946617, 351.89183127622846, -259.03841502704245,
    495.94282777558124, -706.710907924652, 596.4776899727445, -329.0497385484231,
    164.95666050392902, -336.411342646089, 464.04606234810717, -375.94951512039825,
    192.45202823157842, -50.47800330336031, 106.78359218480364, -144.33546730896478,
    113.7442622531562, -55.307509956981214,
]


def pendulum_design():
    """The pendulum benchmark: T = 50 ms each way, h = 1 ms, y_d = (pi/30) sin t, d = 0.1 sin 2t.

    The certifiability-related settings (u_max, observer poles, learn f and g, gamma, sigma, the ball of radius
    rho = 0.005 around the identified prior, the 7x5 basis, A_s from (s+0.1)^2) are those for which
    ``ncskit.verification.certify`` passes every check; see docs/theory.md.

    Returns
    -------
    Design
        The design of examples/pendulum.toml.

    Examples
    --------
    >>> d = pendulum_design()
    >>> d.timing.m, d.predictor.kind, d.adaptation.rho
    (50, 'rollout', 0.005)
    """
    from .design import Design

    return Design.from_dict(
        {
            "plant": {"name": "pendulum", "u_max": 15.0, "b_d": 0.1, "omega_lo": [-0.6, -1.5], "omega_hi": [0.6, 1.5],
                      "params": {"g_a": 9.8, "m_c": 1.0, "m": 0.1, "l": 0.5, "g_d": 2.0, "g0": 1.15}},
            "timing": {"h": 0.001, "T": 0.05, "rk4_substeps": 1},
            "companion": {"poles": [-0.1, -0.1]},
            "basis": {"lo": [-0.6, -1.5], "hi": [0.6, 1.5], "points": [7, 5], "widths": [0.5, 1.5]},
            "observer": {"filter_roots": [-100.0], "alpha0": 200.0},
            "adaptation": {"learn": "f_and_g", "g_c": 1.35, "gamma": 2e3, "sigma": 1e-2, "projection": "ball",
                           "rho": 0.005, "prior": PENDULUM_PRIOR},
            # 5 blocks of 20 ms over the 2T = 100 ms horizon: max|e| 0.00401 vs 0.00400 with 20 and
            # 0.00400 with 100 (bench/RESULTS.md, Tracking), at a quarter of the rollout's cost
            "predictor": {"kind": "rollout", "blocks": 5},
            "controller": {"lam": [10.0], "k": 10.0, "g_lo": 0.5},
            "reference": {"amplitude": math.pi / 30, "omega": 1.0},
            "scenario": {"t_final": 20.0, "x0": [0.05, 0.0], "xhat0": [0.05, 0.0], "disturbance": "sine",
                         "d_amplitude": 0.1, "d_omega": 2.0, "initial_radius": 0.01},
        }
    )


# W0 for the Van der Pol design: batch least squares (ncskit.verification.identification.identify_prior) on the
# simulated identification experiment record_experiment(van_der_pol_design()) (30 s multisine sweep of Omega);
# tests/tracking/test_tracking.py regenerates it and checks these numbers.
VAN_DER_POL_PRIOR = [
    2.065699777189593, 2.4233565780183666, -0.6361377060088488, 1.8950038350528982, -3.015632372031867,
    -2.5706595954570255, -0.5259070987637288, -0.07040034287082164, -0.06414349269330501, 2.661602147660719,
    2.9818647376375367, -2.8012287129565743, 2.417337518277762, -2.9279280366676295, 1.6951247445045186,
    -6.741974378223956, 4.502437449720759, -3.033837350811607, 4.023014741658606, -0.22683701897017153,
    5.665633148003931, -4.444421881526133, 1.9746855979429763, -3.842081418775398, -1.0394355045548176,
]


def van_der_pol_design():
    """Van der Pol-type plant, T = 20 ms each way.

    A_s from (s+0.1)^2 (so f0 = f + 0.01 x1 + 0.2 x2 is nearly f), g_c = 1.03 (g is in [1, 1.07] on the reference
    tube), sigma = 1e-5 with gamma = 1e5 and the identified prior VAN_DER_POL_PRIOR (the weights start at the
    batch least-squares fit, so learning only refines): tuned with bench/tracking.py (bench/RESULTS.md
    "Tracking").

    Returns
    -------
    Design
        The design of examples/van_der_pol.toml.

    Examples
    --------
    >>> van_der_pol_design().timing.m
    20
    """
    from .design import Design

    return Design.from_dict(
        {
            "plant": {"name": "van_der_pol", "u_max": 30.0, "b_d": 0.1, "omega_lo": [-1.5, -2.0], "omega_hi": [1.5, 2.0],
                      "params": {"mu": 1.0, "beta": 0.3, "g_d": 1.35, "g0": 1.0}},
            "timing": {"h": 0.001, "T": 0.02, "rk4_substeps": 1},
            "companion": {"poles": [-0.1, -0.1]},
            "basis": {"lo": [-1.5, -2.0], "hi": [1.5, 2.0], "points": [5, 5], "widths": [0.75, 1.0]},
            "observer": {"filter_roots": [-20.0], "alpha0": 40.0},
            "adaptation": {"learn": "f_only", "g_c": 1.03, "gamma": 1e5, "sigma": 1e-5, "projection": "box", "rho": 50.0,
                           "prior": VAN_DER_POL_PRIOR},
            "predictor": {"kind": "rollout", "blocks": 20},
            "controller": {"lam": [5.0], "k": 5.0, "g_lo": 0.5},
            "reference": {"amplitude": 0.5, "omega": 1.0},
            "scenario": {"t_final": 20.0, "x0": [0.2, 0.0], "xhat0": [0.0, 0.0], "disturbance": "sine",
                         "d_amplitude": 0.1, "d_omega": 2.0, "initial_radius": 0.2},
        }
    )


def third_order_design():
    """Third-order plant (n = 3, N(s) of degree 2), T = 20 ms each way.

    A_s from (s+0.1)^3, g_c = 2.48 (g = 2 + 0.5 cos x1 near the tube), gamma = 2e7 with sigma = 1.5e-8: the filtered
    regressor N(s)^-1 psi is ~300x smaller than psi, so the adaptation gain must be that large. The predictor is the
    innovation-held rollout: it beats the plain rollout in tracking and in delay margin on this plant (empirical,
    outside the theorems; bench/RESULTS.md "Tracking").

    Returns
    -------
    Design
        The design of examples/third_order.toml.

    Examples
    --------
    >>> third_order_design().n
    3
    """
    from .design import Design

    return Design.from_dict(
        {
            "plant": {"name": "third_order", "u_max": 40.0, "b_d": 0.05, "omega_lo": [-1.0, -1.0, -1.5],
                      "omega_hi": [1.0, 1.0, 1.5], "params": {"a": 1.0, "b": 0.5, "c": 0.3, "g_d": 2.6, "g0": 1.4}},
            "timing": {"h": 0.001, "T": 0.02, "rk4_substeps": 1},
            "companion": {"poles": [-0.1, -0.1, -0.1]},
            "basis": {"lo": [-1.0, -1.0, -1.5], "hi": [1.0, 1.0, 1.5], "points": [3, 3, 3], "widths": [0.7, 0.7, 1.0]},
            "observer": {"filter_roots": [-15.0, -20.0], "alpha0": 40.0},
            "adaptation": {"learn": "f_only", "g_c": 2.48, "gamma": 2e7, "sigma": 1.5e-8, "projection": "box", "rho": 50.0},
            "predictor": {"kind": "rollout_innovation", "blocks": 20},
            "controller": {"lam": [4.0, 4.0], "k": 4.0, "g_lo": 1.0},
            "reference": {"amplitude": 0.3, "omega": 1.0},
            "scenario": {"t_final": 20.0, "x0": [0.1, 0.0, 0.0], "xhat0": [0.0, 0.0, 0.0], "disturbance": "sine",
                         "d_amplitude": 0.05, "d_omega": 2.0, "initial_radius": 0.1},
        }
    )


def pendulum_fast_design():
    """The best-tracking pendulum variant: ``pendulum_design()`` with the innovation-held rollout.

    Everything else is the certified design. The held innovation L y~ over the 2T horizon acts as a constant
    disturbance estimate; it is outside the theorems (``covered_by_proof`` fails for it), so this design is
    empirical only. Shipped as examples/pendulum_fast.toml; bench/RESULTS.md "Tracking" has its numbers.

    Returns
    -------
    Design

    Examples
    --------
    >>> pendulum_fast_design().predictor.kind
    'rollout_innovation'
    """
    return pendulum_design().with_(predictor={"kind": "rollout_innovation"})


BENCHMARK_DESIGNS = {"pendulum": pendulum_design, "van_der_pol": van_der_pol_design, "third_order": third_order_design}
"""The shipped benchmark designs by name (each the design of ``examples/<name>.toml``)."""
