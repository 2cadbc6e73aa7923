"""The start-up hold (timing.startup = "hold", settle 0, no shaping) is covered: the analysis starts at the first
measurement, where xi_hat_1 = y(0), so hypothesis (H2) of docs/theory.md holds by construction."""
import numpy as np
import pytest


@pytest.fixture(scope="module")
def hold(pendulum):
    return pendulum.with_(timing={"startup": "hold"})


def test_hold_is_covered_settle_and_shaping_are_not(hold):
    from ncskit.verification.proof_coverage import covered_by_proof

    assert covered_by_proof(hold).passed
    for change, name in (({"timing": {"startup": "hold", "settle": 0.05}}, "timing.settle"),
                         ({"controller": {"shaping_poles": [-3.0, -3.5]}}, "controller.shaping_poles")):
        c = covered_by_proof(hold.with_(**change))
        assert not c.passed and any(r.startswith(name + " = ") for r in c.data["reasons"])


def test_estimate_at_start_follows_the_code(hold):
    """The estimate the controller steps from at its first valid sample has xi_hat_1 = y(0) (the code's own run)."""
    from ncskit.design.startup import estimate_at_start
    from ncskit.simulation import simulate

    d = hold.with_(scenario={"xhat0": [0.3, 0.2], "t_final": 0.2})
    tr = simulate(d, return_states=True)
    m = d.timing.m_sc
    assert np.array_equal(tr.xi_hat[m], [0.3, 0.2])  # held until the step m that gets y(0)
    assert estimate_at_start(d, d.x0).tolist() == [0.05, 0.2]
    assert abs(tr.xi_hat[m + 1][0] - tr.x[0][0]) < 1e-3  # one step after the reset to y(0)
    assert np.isnan(tr.observer_error[m]) and np.isfinite(tr.observer_error[m + 1])


def test_initial_set_uses_the_reset_estimate(pendulum, hold):
    """A wrong xhat0_1 is harmless with the hold (the first measurement replaces it) and is rejected with the
    fill start-up by containment_initial, named."""
    from ncskit.verification import certify

    far = {"xhat0": [0.3, 0.0]}
    with_fill = certify(pendulum.with_(scenario=far))
    assert not with_fill.passed
    assert [c.name for c in with_fill.checks if not c.passed] == ["containment_initial"]
    with_hold = certify(hold.with_(scenario=far))
    assert with_hold.passed
    assert with_hold.radii["observer_all_time"] == certify(hold).radii["observer_all_time"]


def test_hold_run_stays_in_its_certificate(hold):
    """The hold design's own run, validated against its certificate from the first true-data sample on."""
    from ncskit.simulation import simulate, validate
    from ncskit.verification import certify

    short = hold.with_(scenario={"t_final": 4.0})
    v = validate(simulate(short, return_states=True), certify(short))
    assert not v.violated, v.lines()
    assert v.lyapunov.applicable


def test_transient_search_decides_for_hold_designs(hold):
    """With the hold the transient search (T20c) is part of the verdict: the shipped pendulum passes it, and the
    counterexample x0 = xhat0 = (-0.57, 0) (inside Omega, saturating at once) fails it, named. With fill the check
    is not in the certificate (its start-up is outside the theorems)."""
    from ncskit.verification import certify

    cert = certify(hold)
    transient = [c for c in cert.checks if c.name == "counterexample_transient"]
    assert cert.passed and len(transient) == 1 and transient[0].value < 1
    bad = certify(hold.with_(scenario={"x0": [-0.57, 0.0], "xhat0": [-0.57, 0.0]}))
    assert not bad.passed
    assert [c.name for c in bad.checks if not c.passed] == ["counterexample_transient"]
    fill = certify(hold.with_(timing={"startup": "fill"}))
    assert "counterexample_transient" not in [c.name for c in fill.checks]
