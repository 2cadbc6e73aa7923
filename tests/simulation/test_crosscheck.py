"""The CVODES cross-check agrees with the RK4-stepped plant on the benchmark."""
from ncskit.simulation.crosscheck import TOLERANCE, crosscheck


def test_cvodes_agrees_with_stepped_plant(design, short_run):
    cc = crosscheck(design, short_run, closed_loop=True)
    assert cc.one_step_error < TOLERANCE
    assert cc.closed_loop_error < TOLERANCE
    assert cc.passed and "agrees" in cc.summary()


def test_crosscheck_can_fail(design, short_run):
    """A trajectory that is not the stepped plant (states drifted by up to 1e-4) must be reported."""
    import dataclasses

    import numpy as np

    noisy = dataclasses.replace(short_run, x=short_run.x + 1e-4 * np.arange(short_run.t.size)[:, None] / short_run.t.size)
    cc = crosscheck(design, noisy, closed_loop=False)
    assert not cc.passed and "DISAGREES" in cc.summary()
