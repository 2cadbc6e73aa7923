"""The shipped pendulum design passes every check with finite radii inside Omega; the certificate's JSON format."""
import json
import math

import numpy as np
import pytest

from ncskit.verification import CERTIFICATE_FORMAT, ERROR_RADII, Certificate


def test_every_check_passes(cert):
    assert cert.passed, [(c.name, c.value, c.threshold, c.explanation) for c in cert.failed()]
    assert cert.failed() == []
    names = [c.name for c in cert.checks]
    assert len(names) == len(set(names))
    for c in cert.checks:
        assert c.equation.startswith("(T"), c.name


def test_radii_finite_and_inside_omega(cert, pendulum):
    for key in ERROR_RADII:
        assert math.isfinite(cert.radii[key]) and cert.radii[key] > 0
    room = cert.check("containment_ultimate").data["room"]
    need = cert.check("containment_ultimate").data["need"]
    assert all(n < r for n, r in zip(need, room))
    assert cert.alpha > 0 and 0 < cert.beta < math.inf


def test_json_round_trip(cert, pendulum):
    text = cert.to_json()
    d = json.loads(text)
    assert d["format"] == CERTIFICATE_FORMAT and d["design_hash"] == pendulum.hash
    assert {"name", "passed", "value", "threshold"} <= set(d["checks"][0])
    back = Certificate.from_json(text, design=pendulum)
    assert back.passed == cert.passed
    assert [c.name for c in back.checks] == [c.name for c in cert.checks]
    assert [c.value for c in back.checks] == pytest.approx([c.value for c in cert.checks])
    assert back.radii == pytest.approx(cert.radii)
    assert np.allclose(back.P, cert.P)
    assert back.to_json() == text


def test_refuses_other_design_hash(cert, pendulum):
    other = pendulum.with_(controller={"k": 11.0})
    with pytest.raises(ValueError, match="not for this design"):
        Certificate.from_json(cert.to_json(), design=other)


def test_refuses_bad_format_and_tampered_verdict(cert):
    d = json.loads(cert.to_json())
    d["format"] = "something-else/9"
    with pytest.raises(ValueError, match="format"):
        Certificate.from_json(json.dumps(d))
    d = json.loads(cert.to_json())
    d["checks"][0]["passed"] = False
    with pytest.raises(ValueError, match="disagrees"):
        Certificate.from_json(json.dumps(d))
    with pytest.raises(ValueError, match="JSON"):
        Certificate.from_json("{not json")


def test_digest_and_lyapunov(cert, pendulum):
    from ncskit.design import controller_layout, initial_controller_state

    dig = cert.digest()
    assert dig["design_hash"] == pendulum.hash and dig["passed"] is True and "tracking" in dig["radii"]
    cs = np.tile(initial_controller_state(pendulum), (3, 1))
    xi = np.array([pendulum.xhat0, pendulum.xhat0 + [0.01, 0.0], pendulum.xhat0 + [0.0, 0.1]])
    V = cert.lyapunov(xi, cs)
    assert V.shape == (3,) and V[0] == 0.0 and np.all(V[1:] > 0)
    assert cs.shape[1] == controller_layout(pendulum).size
    e = xi[1] - pendulum.xhat0
    assert V[1] == pytest.approx(e @ cert.P @ e)


def test_shipped_toml_is_the_certified_design(pendulum):
    from pathlib import Path

    from ncskit.design import load_design

    toml = Path(__file__).resolve().parents[2] / "examples" / "pendulum.toml"
    assert load_design(toml).hash == pendulum.hash
