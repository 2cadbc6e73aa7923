"""A stable Jacobian box is not rejected by the predictor's nu search (T13, docs/theory.md, Lemma 2 (ii)).

Near the spectral abscissa of a wide box of stable vertex matrices there is no common P, but there is one at a
larger nu (at the largest symmetric-part eigenvalue P = I works). The search tries those values when nothing near
the abscissa is feasible.
"""
import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from ncskit.design import pendulum_design, register_plant
from ncskit.verification import certify
from ncskit.verification.identification import identify_prior, record_experiment
from ncskit.verification.prediction import box_vertices, lognorm_candidates, lognorm_lmi, prediction_bound

A_S = np.array([[0.0, 1.0], [-0.01, -0.2]])  # (s + 0.1)^2
B = np.array([0.0, 1.0])


def test_wide_stable_box_has_a_prediction_bound():
    J_lo, J_hi = np.array([-4.9, -0.3]), np.array([-0.5, -0.3])
    mats = [A_S + np.outer(B, th) for th in box_vertices(J_lo, J_hi)]
    assert all(np.max(np.linalg.eigvals(J).real) < 0 for J in mats)
    near, wide = lognorm_candidates(mats)
    assert not any(lognorm_lmi(mats, nu) for nu in near)  # the case the old search gave up on
    bound = prediction_bound(A_S, B, J_lo, J_hi, 0.1, 0.1, np.eye(2), 0.01)
    assert bound is not None
    # the bound it returns holds for the vertex flows: ||e_p||_P after H from ||e||_P <= 0.1, delta = 0
    for J in mats:
        P = bound.P
        L = np.linalg.cholesky(P)
        grow = np.linalg.norm(L.T @ expm(J * 0.1) @ np.linalg.inv(L.T), 2)
        assert grow <= np.exp(bound.nu * 0.1) * (1 + 1e-9)


@register_plant("stable_arm_test", defaults={"a": 4.9, "c": 0.3, "J": 1.0, "g_d": 2.0, "g0": 1.0})
def _stable_arm(p):
    """A single-link arm with viscous friction: x1'' = -a sin x1 - c x1' + u / J (stable about 0 in Omega)."""
    return dict(f=lambda x: -p["a"] * ca.sin(x[0]) - p["c"] * x[1], g=lambda x: 1 / p["J"] + 0 * x[0],
                g_d=lambda x: p["g_d"] + 0 * x[0], g_sign=1, g0=p["g0"])


@pytest.mark.parametrize("u_max", [8.0])
def test_stable_arm_certifies(u_max):
    design = pendulum_design().with_(plant={"name": "stable_arm_test", "u_max": u_max,
                                            "params": {"a": 4.9, "c": 0.3, "J": 1.0, "g_d": 2.0, "g0": 1.0}},
                                     adaptation={"prior": (), "g_c": 1.0})
    design = design.with_(adaptation={"prior": tuple(identify_prior(design, record_experiment(design)))})
    cert = certify(design)
    failed = [c.name for c in cert.checks if not c.passed]
    assert failed == [], failed
    assert cert.check("prediction_lognorm").passed
