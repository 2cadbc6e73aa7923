"""A single-link robot arm driven by a DC motor, as a plant builder for ``[plant] source = "arm.py:arm"``.

x1 is the link angle (rad), x2 its rate; J q'' = -b q' - m g_a l sin q + k_t u, so
f = -(b x2 + m g_a l sin x1) / J and g = k_t / J (constant, known only within the bound g_d).
"""
import casadi as ca


def arm(p):
    """The arm's f, g, g_d, g_sign, g0 from the parameters of ``[plant.params]``."""
    J = p["J"]

    def f(x):
        return -(p["b"] * x[1] + p["m"] * p["g_a"] * p["l"] * ca.sin(x[0])) / J

    def g(x):
        return p["k_t"] / J + 0 * x[0]

    return dict(f=f, g=g, g_d=lambda x: p["g_d"] + 0 * x[0], g_sign=1, g0=p["g0"])


# every parameter the builder reads, with its default; the design file may override any of them
arm.defaults = {"J": 0.5, "b": 0.2, "m": 1.0, "g_a": 9.81, "l": 0.3, "k_t": 0.5, "g_d": 1.5, "g0": 0.9}
# parameters that only make sense with one sign: a design giving J = 0 or b = -1 is refused by name
arm.positive = ("J", "m", "g_a", "l", "k_t", "g_d", "g0")
arm.nonnegative = ("b",)
