"""The transient counterexample search (T20c) finds the runs that break a premise of the theorems."""
from ncskit.design import pendulum_design, third_order_design
from ncskit.verification.transient_search import transient_counterexample, transient_starts


def test_a_start_near_the_edge_of_omega_is_refuted():
    # x0 = xhat0 = (-0.57, 0) lies inside Omega (|x1| <= 0.6); the loop from it saturates and leaves Omega
    design = pendulum_design().with_(scenario={"x0": (-0.57, 0.0), "xhat0": (-0.57, 0.0)})
    check = transient_counterexample(design, horizon=0.3)
    assert check.name == "counterexample_transient" and not check.passed
    assert check.value > 5 and "x0 = [-0.58, 0.0]" in check.explanation


def test_the_shipped_start_up_saturates():
    check = transient_counterexample(pendulum_design(), horizon=0.05)
    assert not check.passed and "saturates" in check.explanation and 1.0 < check.value < 1.2


def test_a_small_quiet_start_is_not_refuted():
    # the pendulum started on the reference with the observer exact and a tiny ball: nothing saturates
    design = pendulum_design().with_(scenario={"x0": (0.0, 0.0), "xhat0": (0.0, 0.0), "initial_radius": 1e-4})
    check = transient_counterexample(design, horizon=0.3)
    assert check.passed and check.value < 1


def test_starts_are_the_centre_and_the_axis_points():
    S = transient_starts(third_order_design())
    assert S.shape == (7, 3)
