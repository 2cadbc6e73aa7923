"""The same bad inputs through the Python API: each is one ``ValueError`` line naming the parameter or the file."""
import json
import math

import pytest

from ncskit.design import load_design, pendulum_design
from ncskit.export import export_c
from ncskit.simulation import simulate
from ncskit.verification import Certificate, certify

from .cases import CERTIFICATE_EDITS, DESIGN_EDITS, _tamper

HEAVY_EDITS = {"rk4_substeps = 1e9", "h = 1e-9", "T = 1000", "basis 1000 x 1000"}
LOADABLE = HEAVY_EDITS | {"alpha0 = 1e308"}  # valid files: the work on them is what must be refused


def one_line_value_error(call, expect):
    with pytest.raises(Exception) as info:
        call()
    assert type(info.value) is ValueError, f"{type(info.value).__name__}: {info.value}"
    message = str(info.value)
    assert "\n" not in message.strip(), message
    for word in expect:
        assert word in message, f"{word!r} not in {message!r}"
    return message


@pytest.mark.parametrize("edit", [e for e in DESIGN_EDITS if e.name not in LOADABLE], ids=lambda e: e.name)
def test_bad_design_file(edit, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(edit.text())
    one_line_value_error(lambda: load_design(path), edit.expect)


@pytest.mark.parametrize("edit", [e for e in DESIGN_EDITS if e.name in HEAVY_EDITS], ids=lambda e: e.name)
@pytest.mark.parametrize("operation", ["simulate", "export_c", "certify"])
def test_too_large_is_refused_before_work(edit, operation, tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(edit.text())
    design = load_design(path)  # a large design is a valid design; the work on it is what is refused
    call = {"simulate": lambda: simulate(design, t_final=1.0),
            "export_c": lambda: export_c(design, tmp_path / "out", compute_certificate=False),
            "certify": lambda: certify(design, starts=1)}[operation]
    one_line_value_error(call, ("budget",))
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_overflowing_value_is_named(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(next(e for e in DESIGN_EDITS if e.name == "alpha0 = 1e308").text())
    one_line_value_error(lambda: certify(load_design(path), starts=1), ("observer.alpha0",))


@pytest.mark.parametrize("name,edit,expect", CERTIFICATE_EDITS, ids=[c[0] for c in CERTIFICATE_EDITS])
def test_bad_certificate(name, edit, expect, tmp_path, cert_text):
    bad = _tamper(edit)(tmp_path, cert_text)["bad"]
    one_line_value_error(lambda: Certificate.load(bad, design=pendulum_design()), expect)


API_CASES = [
    ("simulate x0 nan", lambda d, tmp: simulate(d, t_final=0.1, x0=[math.nan, 0.0]), ("x0",)),
    ("simulate xhat0 inf", lambda d, tmp: simulate(d, t_final=0.1, xhat0=[math.inf, 0.0]), ("xhat0",)),
    ("simulate x0 strings", lambda d, tmp: simulate(d, t_final=0.1, x0=["a", "b"]), ("x0",)),
    ("simulate t_final < 0", lambda d, tmp: simulate(d, t_final=-1.0), ("t_final",)),
    ("simulate t_final nan", lambda d, tmp: simulate(d, t_final=math.nan), ("t_final",)),
    ("simulate t_final 1e9", lambda d, tmp: simulate(d, t_final=1e9), ("t_final", "budget")),
    ("simulate disturbance wrong length", lambda d, tmp: simulate(d, t_final=0.1, disturbance=[0.0]),
     ("disturbance",)),
    ("certify starts 0", lambda d, tmp: certify(d, starts=0), ("starts",)),
    ("certify starts 1.5", lambda d, tmp: certify(d, starts=1.5), ("starts",)),
    ("export real quad", lambda d, tmp: export_c(d, tmp / "o", real="quad", compute_certificate=False), ("real",)),
    ("export prefix", lambda d, tmp: export_c(d, tmp / "o", prefix="9x", compute_certificate=False), ("prefix",)),
    ("export certificate missing", lambda d, tmp: export_c(d, tmp / "o", certificate=tmp / "none.json"),
     ("none.json",)),
    ("export certificate directory", lambda d, tmp: export_c(d, tmp / "o", certificate=tmp), ("directory",)),
    ("with_ h a string", lambda d, tmp: d.with_(timing={"h": "x"}), ("timing.h",)),
    ("with_ l = 0", lambda d, tmp: d.with_(plant={"params": {"l": 0.0}}), ("plant.params.l",)),
    ("with_ m_c < 0", lambda d, tmp: d.with_(plant={"params": {"m_c": -1.0}}), ("plant.params.m_c",)),
    ("with_ u_max 10**400", lambda d, tmp: d.with_(plant={"u_max": 10**400}), ("plant.u_max",)),
    ("with_ unknown section", lambda d, tmp: d.with_(nothing={"a": 1}), ("nothing",)),
    ("with_ points 0", lambda d, tmp: d.with_(basis={"points": [0, 5]}), ("basis.points",)),
    ("from_json not a dict", lambda d, tmp: Certificate.from_json("[]"), ("format",)),
    ("from_json empty", lambda d, tmp: Certificate.from_json(""), ("JSON",)),
]


@pytest.mark.parametrize("name,call,expect", API_CASES, ids=[c[0] for c in API_CASES])
def test_bad_api_call(name, call, expect, tmp_path):
    one_line_value_error(lambda: call(pendulum_design(), tmp_path), expect)


def test_old_certificate_format_loads_with_a_warning(tmp_path, cert_text):
    from ncskit.verification import CertificateFormatWarning

    d = json.loads(cert_text)
    d["format"] = "ncskit-certificate/1"
    del d["digest"]
    path = tmp_path / "old.json"
    path.write_text(json.dumps(d))
    with pytest.warns(CertificateFormatWarning, match="no content digest"):
        cert = Certificate.load(path, design=pendulum_design())
    assert cert.passed
    d["radii"]["tracking"] = "nan"  # the numbers are still checked
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="radii.tracking"):
        Certificate.load(path)


def test_certificate_round_trip_keeps_its_digest(cert_text):
    again = Certificate.from_json(cert_text).to_json()
    assert again == cert_text


@pytest.mark.parametrize("errno_,reason", [(13, "permission denied"), (5, "cannot be read")])
def test_a_file_that_cannot_be_opened_is_named(errno_, reason, tmp_path, monkeypatch):
    """chmod 000 stops nobody when the tests run as root: the refusal of open() is simulated."""
    from ncskit.design import input_file

    path = tmp_path / "locked.toml"
    path.write_text("x = 1")

    def refuse(*args, **kwargs):
        raise OSError(errno_, "refused", str(path))

    monkeypatch.setattr(input_file, "open", refuse, raising=False)
    one_line_value_error(lambda: load_design(path), ("locked.toml", reason))
    one_line_value_error(lambda: Certificate.load(path), ("locked.toml", reason))
