"""Every invalid design value is rejected with a ValueError naming the parameter, the value and the reason."""
import math

import numpy as np
import pytest

from ncskit.design import DESIGN_FORMAT, Design, load_design, pendulum_design


def changed(section, **values):
    data = pendulum_design().to_dict()
    data[section] = {**data[section], **values}
    return data


CASES = [
    # (section, changes, words that must appear in the message)
    ("controller", {"lam": [-10.0]}, ["controller.lam", "not Hurwitz", "-10"]),
    ("observer", {"filter_roots": [20.0]}, ["observer.filter_roots", "not Hurwitz"]),
    ("observer", {"alpha0": -40.0}, ["observer.alpha0", "-40", "> 0"]),
    ("companion", {"poles": [2.0, -2.0]}, ["companion.poles", "not Hurwitz"]),
    ("timing", {"T": 0.0505}, ["timing.T", "0.0505", "not an integer multiple of h"]),
    ("timing", {"h": 0.0}, ["timing.h", "> 0"]),
    ("timing", {"h": -0.001}, ["timing.h", "-0.001", "> 0"]),
    ("plant", {"u_max": 0.0}, ["plant.u_max", "> 0"]),
    ("plant", {"u_max": -5.0}, ["plant.u_max", "-5"]),
    ("basis", {"widths": [0.3, 0.0]}, ["basis.widths", "> 0"]),
    ("basis", {"widths": [0.3, -0.75]}, ["basis.widths", "-0.75"]),
    ("basis", {"lo": [-0.6, -1.5, 0.0], "hi": [0.6, 1.5, 1.0], "points": [5, 5, 2], "widths": [0.3, 0.75, 1.0]},
     ["basis.lo", "3 entries", "n = 2"]),
    ("basis", {"widths": [0.3]}, ["basis.widths", "need 2"]),
    ("plant", {"omega_lo": [0.6, -1.5], "omega_hi": [0.6, 1.5]}, ["plant.omega", "empty region"]),
    ("basis", {"lo": [0.6, -1.5], "hi": [-0.6, 1.5]}, ["basis box", "empty region"]),
    ("predictor", {"block": 30}, ["predictor.block", "30", "divide"]),
    ("predictor", {"block": 0}, ["predictor.block", "0", ">= 1"]),
    ("timing", {"T": None}, ["timing.T", "required unless both T_sc and T_ca"]),
    ("timing", {"T_sc": 0.0105}, ["timing.T_sc", "0.0105", "not an integer multiple of h"]),
    ("timing", {"T_ca": -0.01}, ["timing.T_ca", "-0.01", ">= 0"]),
    ("timing", {"startup": "warm"}, ["timing.startup", "warm", "hold"]),
    ("timing", {"settle": 0.05}, ["timing.settle", "only with startup = 'hold'"]),
    ("timing", {"startup": "hold", "settle": 0.0005}, ["timing.settle", "0.0005", "not an integer multiple"]),
    ("observer", {"disturbance": "maybe"}, ["observer.disturbance", "maybe"]),
    ("observer", {"disturbance": "estimate"}, ["observer.poles", "required"]),
    ("observer", {"disturbance": "estimate", "poles": [-1.0, -2.0]}, ["observer.poles", "2 entries", "3 are needed"]),
    ("observer", {"disturbance": "estimate", "poles": [-1.0, -2.0, 3.0]}, ["observer.poles", "not Hurwitz"]),
    ("observer", {"disturbance": "estimate", "poles": [-1.0, -1.0, -2.0]}, ["observer.poles", "placement failed"]),
    ("observer", {"disturbance": "estimate", "poles": [-1.0, [-2.0, 1.0], [-2.0, 2.0]]},
     ["conjugate pairs"]),
    ("observer", {"disturbance": "estimate", "poles": [-1.0, -2.0, -3.0], "d_max": 0.0}, ["observer.d_max", "> 0"]),
    ("observer", {"d_max": 1.0}, ["observer.d_max", "only with disturbance = 'estimate'"]),
    ("adaptation", {"law": "gradient"}, ["adaptation.law", "gradient"]),
    ("adaptation", {"law": "disturbance"}, ["adaptation.law", "observer.disturbance = 'estimate'"]),
    ("adaptation", {"rate_limit": 1.0}, ["adaptation.rate_limit", "only with law = 'disturbance'"]),
    ("basis", {"normalized": "yes"}, ["basis.normalized", "yes", "true or false"]),
    ("controller", {"shaping_poles": [-1.0]}, ["controller.shaping_poles", "1 entries", "2 are needed"]),
    ("controller", {"shaping_poles": [-1.0, 0.5]}, ["controller.shaping_poles", "not Hurwitz"]),
    ("controller", {"shaping_poles": [-1.0, -2.0]}, ["controller.shaping_poles", "only with timing.startup = 'hold'"]),
    ("predictor", {"kind": "magic"}, ["predictor.kind", "magic"]),
    ("adaptation", {"learn": "everything"}, ["adaptation.learn", "everything"]),
    ("adaptation", {"prior": [1.0, 2.0]}, ["adaptation.prior", "2 entries"]),
    ("controller", {"g_lo": 5.0}, ["controller.g_lo", "empty"]),
    ("plant", {"name": "no_such_plant"}, ["plant.name", "no_such_plant", "registered"]),
    ("plant", {"params": {"g_a": 9.8, "bogus": 1.0}}, ["plant.params", "bogus"]),
    ("timing", {"typo": 1.0}, ["timing", "typo"]),
]


@pytest.mark.parametrize("section,values,words", CASES, ids=[f"{c[0]}-{'-'.join(c[1])}-{i}" for i, c in enumerate(CASES)])
def test_invalid_value_is_named(section, values, words):
    with pytest.raises(ValueError) as info:
        Design.from_dict(changed(section, **values))
    msg = str(info.value)
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"


NAN_FIELDS = [
    ("timing", "h"), ("timing", "T"), ("plant", "u_max"), ("plant", "b_d"), ("observer", "alpha0"),
    ("adaptation", "gamma"), ("adaptation", "sigma"), ("adaptation", "g_c"), ("adaptation", "rho"),
    ("controller", "k"), ("controller", "g_lo"), ("reference", "amplitude"), ("reference", "omega"),
    ("scenario", "t_final"),
]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("section,key", NAN_FIELDS, ids=[f"{s}.{k}" for s, k in NAN_FIELDS])
def test_nan_and_inf_scalars_are_rejected(section, key, bad):
    with pytest.raises(ValueError) as info:
        Design.from_dict(changed(section, **{key: bad}))
    assert f"{section}.{key}" in str(info.value)
    assert "finite" in str(info.value)


VECTOR_FIELDS = [("companion", "poles"), ("observer", "filter_roots"), ("controller", "lam"), ("basis", "widths"),
                 ("basis", "lo"), ("plant", "omega_hi"), ("scenario", "x0")]


@pytest.mark.parametrize("section,key", VECTOR_FIELDS, ids=[f"{s}.{k}" for s, k in VECTOR_FIELDS])
def test_nan_in_vectors_is_rejected(section, key):
    value = list(pendulum_design().to_dict()[section][key])
    value[0] = math.nan
    with pytest.raises(ValueError) as info:
        Design.from_dict(changed(section, **{key: value}))
    assert f"{section}.{key}" in str(info.value) and "finite" in str(info.value)


def test_nan_plant_parameter_is_rejected():
    with pytest.raises(ValueError, match=r"plant\.params\.l.*finite"):
        Design.from_dict(changed("plant", params={"l": math.nan}))


def test_bad_files_are_reported(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_design(tmp_path / "missing.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("[timing\nh = 1")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_design(broken)
    other = tmp_path / "other.toml"
    other.write_text(pendulum_design().to_toml().replace(DESIGN_FORMAT, "ncskit-design/99"))
    with pytest.raises(ValueError, match="format"):
        load_design(other)


def test_nothing_is_lost_on_error():
    """A rejected change leaves the original design untouched."""
    d = pendulum_design()
    before = d.hash
    with pytest.raises(ValueError):
        d.with_(timing={"T": 0.0505})
    assert d.hash == before and d.timing.T == 0.05
    assert np.isclose(d.with_(timing={"T": 0.06}).timing.m, 60)
