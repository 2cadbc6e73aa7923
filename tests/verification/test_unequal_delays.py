"""Unequal constant delays T_sc != T_ca are certified with the prediction horizon M h = T_sc + T_ca
(docs/theory.md, section 4): the same checks as for one delay each way, and the simulated run stays inside the
certified radii."""
import pytest

from ncskit.design import pendulum_design
from ncskit.simulation.networked import simulate
from ncskit.simulation.validation import validate
from ncskit.verification import certify


@pytest.fixture(scope="module")
def unequal():
    design = pendulum_design().with_(timing={"T_sc": 0.02, "T_ca": 0.06})
    return design, certify(design)


def test_unequal_delays_certify_with_the_horizon_t_sc_plus_t_ca(unequal):
    design, cert = unequal
    assert design.timing.M == 80 and cert.passed, [c.name for c in cert.failed()]
    assert "M h = 0.08 s" in cert.check("prediction_lognorm").explanation
    # the horizon of 80 ms is shorter than the equal delays' 100 ms: the prediction radius is smaller
    assert cert.radii["prediction"] < certify(pendulum_design()).radii["prediction"]


def test_the_run_stays_inside_the_certified_radii(unequal):
    design, cert = unequal
    traj = simulate(design, t_final=6.0)
    assert (traj.m_sc, traj.m_ca) == (20, 60)
    result = validate(traj, cert, t_ultimate=3.0)
    assert not [name for name, r in result.radii.items() if r.violated]


def test_a_horizon_beyond_the_margin_is_rejected():
    # 50 ms + 100 ms: beyond the 116 ms horizon that the equal-delay margin (58 ms each way) allows
    cert = certify(pendulum_design().with_(timing={"T_sc": 0.05, "T_ca": 0.10}, predictor={"block": 30}))
    assert not cert.passed and not cert.check("saturation_inactive").passed
