"""Validation against Certificate-shaped doubles and the real certify: shrunk radii must be flagged."""
import dataclasses
import math

import numpy as np
import pytest

from ncskit.simulation.validation import check_lyapunov, check_radius, validate


def test_check_radius_on_a_synthetic_signal():
    t = np.arange(100) * 0.1
    e = np.exp(-t) + 0.01
    r = check_radius("x", t, e, 0.1)
    assert r.entry_time == pytest.approx(t[np.argmax(e <= 0.1)])
    assert r.stays_inside and not r.violated and r.status == "holds"
    assert r.ultimate_bound == pytest.approx(e[t >= t[-1] / 2].max())
    assert r.conservatism == pytest.approx(0.1 / r.ultimate_bound)
    bump = e.copy()
    bump[80] = 0.5
    left = check_radius("x", t, bump, 0.1)
    assert left.violated and left.exit_time == pytest.approx(8.0) and not left.stays_inside
    never = check_radius("x", t, e, 1e-3)
    assert never.entry_time is None and never.violated and "never" in never.status
    vac = check_radius("x", t, e, math.inf)
    assert not vac.violated and not vac.certified and "vacuous" in vac.line()


def test_generous_certificate_holds(short_run, make_certificate):
    emp = {"observer": np.nanmax(short_run.observer_error[1000:]),
           "prediction": np.nanmax(short_run.prediction_error[1000:]),
           "tracking": np.max(short_run.tracking_norm[1000:])}
    cert = make_certificate({k: 3 * v for k, v in emp.items()})
    val = validate(short_run, cert)
    assert not val.violated, val.lines()
    for name, rc in val.radii.items():
        assert rc.stays_inside and rc.conservatism >= 1.0
        assert "conservatism" in rc.line()
    assert val.lyapunov.applicable and not val.lyapunov.violated


def test_shrunk_radius_is_flagged(short_run, make_certificate):
    ult = np.nanmax(short_run.observer_error[1500:])
    good = {"observer": 3 * ult, "prediction": 10.0, "tracking": 10.0}
    cert = make_certificate({**good, "observer": 0.5 * ult})
    val = validate(short_run, cert)
    rc = val.radii["observer"]
    assert val.violated and rc.violated
    assert rc.conservatism < 1.0
    assert "VIOLATED" in rc.line()
    assert not val.radii["tracking"].violated


def test_lyapunov_violation_reported_with_time_and_size(short_run, make_certificate):
    cert = make_certificate({"observer": 1.0, "prediction": 1.0, "tracking": 1.0}, alpha=50.0, beta=0.0)
    lyap = validate(short_run, cert).lyapunov
    assert lyap.violated and lyap.step_violations
    t0, size = lyap.step_violations[0]
    assert t0 >= short_run.t[short_run.m] and size > 0
    assert "VIOLATED" in lyap.line() and f"{t0:.4g}" in lyap.line()


def test_lyapunov_check_exact_comparison_solution():
    t = np.linspace(0, 5, 501)
    V = 2.0 * np.exp(-t) + 0.5 * (1 - np.exp(-t))  # solves V' = -V + 0.5
    assert not check_lyapunov(t, V, 1.0, 0.5).violated
    bad = check_lyapunov(t, V * (1 + 0.01 * (t > 3)), 1.0, 0.5)
    assert bad.violated and bad.step_violations[0][0] == pytest.approx(t[t > 3][0])


def test_missing_states_are_reported_not_skipped(design, make_certificate):
    from ncskit.simulation.networked import simulate

    tr = simulate(design, 0.5)
    val = validate(tr, make_certificate({"observer": 1.0, "prediction": 1.0, "tracking": 1.0}))
    assert not val.lyapunov.applicable and "return_states" in val.lyapunov.line()


def test_certificate_for_another_design_is_refused(short_run, make_certificate):
    cert = make_certificate({"observer": 1.0, "prediction": 1.0, "tracking": 1.0})
    cert.design_hash = "0" * 64
    with pytest.raises(ValueError, match="certificate is for design"):
        validate(short_run, cert)


@pytest.mark.parametrize("poles", [None, (-80.0, -160.0)], ids=["shipped", "fast_observer"])
def test_real_certificate(design, short_run, poles):
    """The verification layer's certify, as is and with its radii shrunk below the run's bounds.

    The shipped pendulum design is not certified (radii inf, reported as vacuous); with observer
    poles at -80, -160 the radii are finite and must hold on the run.
    """
    from ncskit.simulation.networked import simulate
    from ncskit.verification import certify

    if poles is not None:
        design = design.with_(observer={"poles": list(poles)})
        short_run = simulate(design, 3.0, return_states=True)
    cert = certify(design)
    val = validate(short_run, cert)
    for rc in val.radii.values():
        if math.isfinite(rc.radius):
            assert rc.conservatism == pytest.approx(rc.radius / rc.ultimate_bound)
            if poles is not None:  # a certified radius that the run leaves is a finding, not noise
                assert not rc.violated, rc.line()
    assert set(val.radii) == {"observer", "prediction", "tracking"}
    for rc in val.radii.values():
        assert rc.violated == (math.isfinite(rc.radius) and (rc.entry_time is None or not rc.stays_inside))
    shrunk_radii = dict(cert.radii)
    for name, rc in val.radii.items():
        shrunk_radii[name] = 0.5 * rc.ultimate_bound
    shrunk = dataclasses.replace(cert, radii=shrunk_radii)
    sval = validate(short_run, shrunk)
    assert all(rc.violated for rc in sval.radii.values())
    lines = sval.lines()
    assert sum("conservatism" in line for line in lines) == 3
