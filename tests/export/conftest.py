"""Fixtures of the export tests: the inputs of ncskit's loop as the C example computes them, and the Python loop."""
from __future__ import annotations

import math

import numpy as np
import pytest


def _loop_inputs(design, N):
    """Reference rows and disturbance samples with math.sin (glibc, as the C example), in ncskit's operation order."""
    h, n = design.timing.h, design.n
    ref, sc = design.reference, design.scenario
    t = np.arange(N) * h
    R = np.array([[ref.amplitude * ref.omega**k * math.sin(ref.omega * tk + k * np.pi / 2) for tk in t]
                  for k in range(n + 1)])
    R[0] = R[0] + ref.offset
    D = np.array([sc.d_amplitude * math.sin(sc.d_omega * tk) for tk in t]) if sc.disturbance == "sine" \
        else np.zeros(N)
    return R, D[None, :]


@pytest.fixture(scope="session")
def loop_inputs():
    """``loop_inputs(design, N) -> (R, D)``: the reference (n+1, N) and the disturbance (1, N) of the C example."""
    return _loop_inputs


@pytest.fixture(scope="session")
def pendulum_python_loop(pendulum):
    """The pendulum's 20 s benchmark through ``loop_rollout``: inputs R, diagnostics G (steps x fields), N."""
    from ncskit.design import initial_loop_state, loop_rollout

    N = int(round(pendulum.scenario.t_final / pendulum.timing.h))
    R, D = _loop_inputs(pendulum, N)
    _, G = loop_rollout(pendulum, N)(initial_loop_state(pendulum), R, D)
    return {"R": R, "D": D, "G": np.asarray(G).T, "N": N}
