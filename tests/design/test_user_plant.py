"""A user's own plant in a design file: expressions (a safe parser) or a builder loaded by ``source``."""
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ncskit.design import Design, load_design, parse_expression, save_design

ROOT = Path(__file__).resolve().parents[2]
DUFFING = ROOT / "examples" / "duffing.toml"
ARM = ROOT / "examples" / "arm.toml"


def value(text, x, params=None):
    xs = ca.SX.sym("x", len(x))
    return float(ca.Function("e", [xs], [parse_expression(text, len(x), params or {})(xs)])(x))


@pytest.mark.parametrize("text, expected", [
    ("-x1^2", -4.0),                 # the power binds tighter than the unary minus
    ("2^3^2", 2.0 ** 9),             # and is right-associative
    ("2**-1 + x2", 3.5),
    ("x1 - x2 - 1", -2.0),           # left-associative
    ("8 / 2 / 2 * x2", 6.0),
    ("1.5e-1 * 2 + .5", 0.8),
    ("abs(-x1) + sqrt(x2 + 1) + exp(0) + log(1) + tanh(0) + tan(0)", 5.0),
    ("k * sin(pi / 2)^2 + cos(0)", 1.5),
    ("3", 3.0),                      # a constant is an expression of the state's type
])
def test_expressions_evaluate_as_written(text, expected):
    assert value(text, [2.0, 3.0], {"k": 0.5}) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("text, column, reason", [
    ("x1 +", 5, "unexpected end"),
    ("sin x1", 5, "function 'sin' needs '('"),
    ("x1 + x3", 6, "state 'x3' does not exist"),
    ("x0", 1, "unknown name 'x0' (known: x1..x2, pi, k, sin(), "),
    ("x1 $ 2", 4, "unexpected character '$'"),
    ("(x1 + 2", 8, "expected ')' to close the '(' of column 1"),
    ("foo(x1)", 1, "unknown name 'foo'"),
    ("__import__('os').system('true')", 12, "unexpected character \"'\""),   # never evaluated as Python
    ("__import__", 1, "unknown name '__import__'"),
    ("x1.real", 3, "unexpected character '.'"),
    ("x1 x2", 4, "unexpected 'x2'"),
    ("", 1, "empty expression"),
    ("lambda: 1", 7, "unexpected character ':'"),
])
def test_bad_expressions_get_one_line_with_the_column(text, column, reason):
    with pytest.raises(ValueError) as err:
        parse_expression(text, 2, {"k": 1.0}, "plant.f")
    message = str(err.value)
    assert message.startswith(f"plant.f = {text!r}, column {column}: ") and reason in message
    assert "\n" not in message


def test_a_parameter_may_not_shadow_a_state_or_function():
    with pytest.raises(ValueError, match="plant.params.x1"):
        parse_expression("x1", 2, {"x1": 1.0})
    with pytest.raises(ValueError, match="plant.params.sin"):
        parse_expression("x1", 2, {"sin": 1.0})


def test_duffing_example_is_the_plant_of_its_expressions():
    d = load_design(DUFFING)
    x = np.array([1.2, -0.7])
    assert float(d.plant.f_function()(x)) == pytest.approx(-0.2 * x[1] - x[0] - 0.8 * x[0] ** 3, rel=1e-14)
    assert float(d.plant.g_function()(x)) == pytest.approx(1 + 0.4 * math.sin(x[0]) ** 2, rel=1e-14)
    assert float(d.plant.g_d_function()(x)) == 1.5
    assert (d.plant.g_sign, d.plant.g0, d.timing.T, d.plant.b_d) == (1, 1.0, 0.06, 0.1)
    assert d.plant.omega.lo == (-1.5, -3.0) and d.plant.omega.hi == (1.5, 3.0)


def test_the_hash_covers_the_expressions_and_their_parameters(tmp_path):
    d = load_design(DUFFING)
    assert d.with_(plant={"f": "-c*x2 - x1 - eps*x1^3 + 0"}).hash != d.hash   # another expression text
    assert d.with_(plant={"params": {"c": 0.2, "eps": 0.81, "beta": 0.4}}).hash != d.hash
    again = load_design(save_design(d, tmp_path / "d.toml"))
    assert again == d and again.hash == d.hash


def test_arm_source_is_relative_to_the_design_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                      # not where the design file is
    d = load_design(ARM)
    assert d.plant_settings.source == f"{ROOT / 'examples' / 'arm.py'}:arm"
    x = np.array([0.3, -0.4])
    p = {"J": 0.5, "b": 0.2, "m": 1.0, "g_a": 9.81, "l": 0.3, "k_t": 0.5}
    assert float(d.plant.f_function()(x)) == pytest.approx(-(p["b"] * x[1] + p["m"] * p["g_a"] * p["l"]
                                                              * math.sin(x[0])) / p["J"], rel=1e-14)
    assert d.plant.params["b"] == 0.2 and d.plant.params["k_t"] == 0.5   # builder defaults, design overrides
    # saved elsewhere, the file names its builder relative to itself; moving the design keeps its hash
    (tmp_path / "sub").mkdir()
    out = save_design(d, tmp_path / "sub" / "arm.toml")
    assert 'source = "../' in out.read_text()
    again = load_design(out)
    assert again == d and again.hash == d.hash


def test_source_from_an_importable_module(tmp_path, monkeypatch):
    (tmp_path / "myplants.py").write_text(
        "import casadi as ca\n"
        "def damped(p):\n"
        "    return dict(f=lambda x: -p['c'] * x[0], g=lambda x: 2 + 0 * x[0], g_d=lambda x: 3 + 0 * x[0],\n"
        "                g_sign=-1, g0=1.5)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    text = DUFFING.read_text()
    for line in ('f = "-c*x2 - x1 - eps*x1^3"\n', 'g = "1 + beta*sin(x1)^2"\n', 'g_d = "1.5"\n', "g0 = 1.0\n"):
        text = text.replace(line, "")
    text = text.replace('name = "duffing"', 'name = "damped"\nsource = "myplants:damped"')
    d = Design.from_toml(text)
    assert d.plant_settings.source == "myplants:damped" and d.plant.g_sign == -1
    assert float(d.plant.f_function()([2.0, 0.0])) == pytest.approx(-0.4)
    # the builder's g_sign and g0 are part of the hash (they are not in the settings)
    (tmp_path / "myplants2.py").write_text((tmp_path / "myplants.py").read_text().replace("g0=1.5", "g0=1.25"))
    other = Design.from_toml(text.replace("myplants:damped", "myplants2:damped"))
    assert other.hash != d.hash


def _file(tmp_path, **replace):
    text = DUFFING.read_text()
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / "plant.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("old, new, message", [
    ('g = "1 + beta*sin(x1)^2"\n', "", "[plant] f = '-c*x2 - x1 - eps*x1^3': needs g as well"),
    ("g0 = 1.0\n", "", "needs g0 as well"),
    ('name = "duffing"', 'name = "duffing"\nsource = "arm.py:arm"', "give either source or the expressions"),
    ('g = "1 + beta*sin(x1)^2"', 'g = "1 + beta*sin(x1"', "plant.g = '1 + beta*sin(x1', column 16: expected ')' to close the '(' of column 13"),
    ('g = "1 + beta*sin(x1)^2"', 'g = "1 + gamma*sin(x1)"', "column 5: unknown name 'gamma'"),
    ("g0 = 1.0", "g0 = -1.0", "plant.g0 = -1.0: must be > 0"),
])
def test_bad_plant_sections(tmp_path, old, new, message):
    with pytest.raises(ValueError) as err:
        load_design(_file(tmp_path, **{old: new}))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_bad_sources(tmp_path):
    base = ARM.read_text()
    cases = [
        ('source = "arm.py:arm"', 'source = "nowhere.py:arm"', "no such file"),
        ('source = "arm.py:arm"', 'source = "arm.py"', "need 'file.py:name' or 'package.module:name'"),
        ('source = "arm.py:arm"', 'source = "arm.py:missing"', "defines no callable 'missing'"),
        ('source = "arm.py:arm"', 'source = "no_such_module_xyz:arm"', "cannot import"),
        ("k_t = 0.5", "k_t = 0.5\nzeta = 1.0", "unknown parameter(s) ['zeta']"),
        ('source = "arm.py:arm"', 'source = "bad.py:wrong"', "the builder must return a dict with keys"),
        ('source = "arm.py:arm"', 'source = "bad.py:broken"', "the builder failed: KeyError"),
    ]
    (tmp_path / "arm.py").write_text((ROOT / "examples" / "arm.py").read_text())
    (tmp_path / "bad.py").write_text("def wrong(p):\n    return {'f': None}\n\ndef broken(p):\n    return p['nope']\n")
    for old, new, message in cases:
        path = tmp_path / "d.toml"
        path.write_text(base.replace(old, new))
        with pytest.raises(ValueError) as err:
            load_design(path)
        assert message in str(err.value), (new, str(err.value))


@pytest.mark.parametrize("old, new, message", [
    ("eps = 0.8", "eps = -0.8", "plant.params.eps = -0.8: must be > 0 (declared in [plant])"),
    ("c = 0.2", "c = -0.2", "plant.params.c = -0.2: must be >= 0 (declared in [plant])"),
    ('positive = ["eps"]', 'positive = ["eps", "zeta"]',
     "plant.positive = ['eps', 'zeta']: 'zeta' is not a parameter of the plant (known: ['beta', 'c', 'eps'])"),
    ('positive = ["eps"]', 'positive = "eps"', "plant.positive = 'eps': must be a list of parameter names"),
    ('positive = ["eps"]', "positive = [1]", "plant.positive = [1]: must be a list of parameter names"),
])
def test_declared_parameter_signs_of_expressions(tmp_path, old, new, message):
    signed = {'omega_hi = [1.5, 3.0]\n': 'omega_hi = [1.5, 3.0]\npositive = ["eps"]\nnonnegative = ["c"]\n'}
    good = load_design(_file(tmp_path, **signed))
    assert good.plant_settings.positive == ("eps",) and good.plant_settings.nonnegative == ("c",)
    assert "positive" not in load_design(DUFFING).to_dict()["plant"]  # the keys appear only when set
    text = _file(tmp_path, **signed).read_text()
    assert text.count(old) == 1
    (tmp_path / "bad.toml").write_text(text.replace(old, new))
    with pytest.raises(ValueError) as err:
        load_design(tmp_path / "bad.toml")
    assert str(err.value) == message


def test_declared_parameter_signs_of_a_builder(tmp_path):
    (tmp_path / "arm.py").write_text((ROOT / "examples" / "arm.py").read_text())
    base = ARM.read_text()
    for old, new, message in [("J = 0.5", "J = 0.0", "plant.params.J = 0.0: must be > 0 (declared by "),
                              ("k_t = 0.5", "k_t = 0.5\nb = -0.2", "plant.params.b = -0.2: must be >= 0 (declared by ")]:
        assert base.count(old) == 1
        path = tmp_path / "d.toml"
        path.write_text(base.replace(old, new))
        with pytest.raises(ValueError) as err:
            load_design(path)
        assert str(err.value).startswith(message) and str(err.value).endswith("arm.py:arm)")
    (tmp_path / "bad.py").write_text((ROOT / "examples" / "arm.py").read_text() + "arm.positive = 'J'\n")
    path.write_text(base.replace('source = "arm.py:arm"', 'source = "bad.py:arm"'))
    with pytest.raises(ValueError, match=r"its attribute positive = 'J' must be a tuple of parameter names"):
        load_design(path)


def test_cli_runs_on_user_plants(tmp_path, capsys):
    """export-c from the CLI on both examples; a broken expression is one line and exit 2."""
    from ncskit.cli import main

    for example in (DUFFING, ARM):
        out = tmp_path / example.stem
        assert main(["export-c", str(example), "--no-certify", "--no-measure", "--out", str(out)]) == 0
        assert (out / "controller.c").is_file()
    bad = _file(tmp_path, **{'g_d = "1.5"': 'g_d = "1.5 +"'})
    capsys.readouterr()
    for command in ("certify", "simulate", "export-c", "demo", "identify", "experiment"):
        extra = ["--data", "x.csv"] if command == "identify" else []
        assert main([command, str(bad), *extra]) == 2
        err = capsys.readouterr().err
        assert err.strip() == f"ncskit {command}: error: plant.g_d = '1.5 +', column 6: unexpected end"
