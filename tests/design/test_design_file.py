"""Designs round-trip through TOML, hashes are stable, shipped examples match the code."""
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ncskit.design import (
    BENCHMARK_DESIGNS,
    DESIGN_FORMAT,
    Design,
    load_design,
    register_plant,
    save_design,
)
from ncskit.design.file_format import DesignFormatWarning
from ncskit.simulation.networked import simulate, tracking_metrics

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", sorted(BENCHMARK_DESIGNS))
def test_examples_are_the_shipped_designs(name):
    shipped = load_design(EXAMPLES / f"{name}.toml")
    assert shipped.hash == BENCHMARK_DESIGNS[name]().hash
    assert shipped.to_dict() == BENCHMARK_DESIGNS[name]().to_dict()


@pytest.mark.parametrize("name", sorted(BENCHMARK_DESIGNS))
def test_round_trip(name, tmp_path):
    d = BENCHMARK_DESIGNS[name]()
    path = save_design(d, tmp_path / "d.toml")
    again = load_design(path)
    assert again == d and again.hash == d.hash
    with pytest.raises(FileExistsError):
        save_design(d, path)
    save_design(d.with_(timing={"T": 0.03}), path, overwrite=True)
    assert load_design(path).timing.T == 0.03


def test_hash_changes_with_any_setting(pendulum):
    seen = {pendulum.hash}
    for change in [{"timing": {"T": 0.04}}, {"controller": {"k": 11.0}}, {"adaptation": {"gamma": 1e4}},
                   {"plant": {"params": {"m": 0.11}}}, {"basis": {"widths": [0.3, 0.7]}}]:
        h = pendulum.with_(**change).hash
        assert h not in seen
        seen.add(h)


def test_settings_are_frozen(pendulum):
    with pytest.raises(AttributeError):
        pendulum.timing.T = 0.1


def test_user_defined_plant_in_a_few_lines():
    @register_plant("test_damped_pendulum", defaults={"c": 0.5, "g_d": 2.0})
    def damped(p):
        return dict(f=lambda x: -p["c"] * x[1] - ca.sin(x[0]), g=lambda x: 1.0 + 0.2 * ca.cos(x[0]),
                    g_d=lambda x: p["g_d"] + 0 * x[0], g_sign=1, g0=0.8)

    data = BENCHMARK_DESIGNS["pendulum"]().to_dict()
    data["plant"] = {**data["plant"], "name": "test_damped_pendulum", "params": {"c": 0.3}}
    d = Design.from_dict(data)
    assert d.plant.params == {"c": 0.3, "g_d": 2.0}
    tr = simulate(d.with_(predictor={"kind": "true_model"}), t_final=3.0)
    assert np.all(np.isfinite(tr.x))
    assert tracking_metrics(tr, after=1.5)["max_tracking"] < 0.05


DATA = Path(__file__).resolve().parent / "data"


def test_format_1_file_is_read_with_a_one_line_notice(tmp_path):
    """A file of ncskit-design/1 ([model], predictor.substeps, adaptation.radius) still loads, as the same design
    (its start-up is today's "fill", its substeps = 5 over the horizon of 100 samples are blocks of 20)."""
    old = DATA / "pendulum_format1.toml"
    assert 'format = "ncskit-design/1"' in old.read_text() and "[model]" in old.read_text()
    with pytest.warns(DesignFormatWarning) as caught:
        design = load_design(old)
    assert len(caught) == 1
    message = str(caught[0].message)
    assert "\n" not in message and caught[0].filename == str(old)
    for rename in ("[model] -> [companion]", "predictor.substeps = 5 -> predictor.block = 20",
                   "adaptation.radius -> adaptation.rho", 'timing.startup = "fill"'):
        assert rename in message
    new = load_design(EXAMPLES / "pendulum.toml")
    assert design == new and design.hash == new.hash
    assert design.companion.poles == (-0.1, -0.1) and design.predictor.block == 20 and design.adaptation.rho == 0.005
    assert design.timing.startup == "fill"
    # saving writes the current format, which reads back without a notice
    path = save_design(design, tmp_path / "upgraded.toml")
    assert f'format = "{DESIGN_FORMAT}"' in path.read_text() and "[companion]" in path.read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_design(path) == new


def test_format_1_notice_is_one_line_on_stderr():
    """As a user of the command line sees it: one line, naming the file."""
    import subprocess
    import sys

    old = DATA / "pendulum_format1.toml"
    code = f"from ncskit.design import load_design; load_design({str(old)!r})"
    err = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stderr
    assert err.count("\n") == 1 and err.startswith(f"{old}:0: DesignFormatWarning: read ncskit-design/1")


def test_format_2_file_must_use_the_new_names(tmp_path):
    text = (EXAMPLES / "pendulum.toml").read_text()
    assert f'format = "{DESIGN_FORMAT}"' in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("[companion]", "[model]"))
    with pytest.raises(ValueError, match=r"unknown section\(s\) \['model'\]"):
        load_design(bad)
    bad.write_text(text.replace("block = 20", "substeps = 5"))
    with pytest.raises(ValueError, match=r"\[predictor\] unknown key\(s\) \['substeps'\]"):
        load_design(bad)
    bad.write_text(text.replace("block = 20", "blocks = 5"))
    with pytest.raises(ValueError, match=r"\['blocks'\].*predictor.blocks to predictor.block = M / blocks"):
        load_design(bad)
    bad.write_text(text.replace(DESIGN_FORMAT, "ncskit-design/9"))
    with pytest.raises(ValueError, match="format = 'ncskit-design/9'"):
        load_design(bad)
    both = (DATA / "pendulum_format1.toml").read_text() + '\n[companion]\npoles = [-0.1, -0.1]\n'
    bad.write_text(both)
    with pytest.raises(ValueError, match=r"both \[model\]"):
        load_design(bad)


def test_old_names_in_python_are_refused_naming_the_new_one(pendulum):
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['substeps'\].*predictor.substeps to predictor.block = M"):
        pendulum.with_(predictor={"substeps": 10})
    with pytest.raises(ValueError, match=r"unknown section 'model'.*renamed \[model\] to \[companion\]"):
        pendulum.with_(model={"poles": [-1.0, -1.0]})
    assert not hasattr(pendulum, "model") and "model" not in pendulum.to_dict()



def test_format_1_defaults_convert_too(tmp_path):
    """A /1 file without substeps had 20 blocks; one whose substeps do not divide 2T/h is refused."""
    text = (DATA / "pendulum_format1.toml").read_text()
    plain = tmp_path / "plain.toml"
    plain.write_text(text.replace("substeps = 5\n", ""))
    with pytest.warns(DesignFormatWarning, match="predictor.substeps = 20 -> predictor.block = 5"):
        assert load_design(plain).predictor.block == 5
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("substeps = 5", "substeps = 7"))
    with pytest.raises(ValueError, match="predictor.substeps = 7: must be an integer >= 1 dividing the horizon"):
        load_design(bad)


def test_new_settings_round_trip_and_stay_out_of_files_at_their_defaults(pendulum, tmp_path):
    """The options of the extended controller survive save/load; at their defaults they are not written."""
    data = pendulum.to_dict()
    for section, key in [("timing", "T_sc"), ("timing", "T_ca"), ("timing", "settle"), ("observer", "disturbance"),
                         ("observer", "poles"), ("observer", "d_max"), ("adaptation", "law"),
                         ("adaptation", "rate_limit"), ("basis", "normalized"), ("controller", "shaping_poles")]:
        assert key not in data[section], (section, key)
    d = pendulum.with_(
        timing={"T_sc": 0.03, "T_ca": 0.01, "startup": "hold", "settle": 0.02},
        observer={"disturbance": "estimate", "poles": [-140.0, [-150.0, 10.0], [-150.0, -10.0]], "d_max": 5.0},
        adaptation={"law": "disturbance", "rate_limit": 2.0, "gamma": 10.0},
        basis={"normalized": True}, controller={"shaping_poles": [-3.0, -3.5]})
    again = load_design(save_design(d, tmp_path / "new.toml"))
    assert again == d and again.hash == d.hash
    assert d.observer.poles == (-140.0, complex(-150.0, 10.0), complex(-150.0, -10.0))
    assert d.timing.T is None and (d.timing.m_sc, d.timing.m_ca, d.timing.M) == (30, 10, 40)
    # one spelling per design: equal delays are T alone
    same = d.with_(timing={"T_sc": 0.02, "T_ca": 0.02})
    assert same.timing.T == 0.02 and same.timing.T_sc is None and same.timing == same.with_(timing={"T": 0.02}).timing
    assert d.with_(timing={"T": 0.04}).timing.M == 80
