"""The learning benchmark (bench/learning.py): its family members, its three controllers, its lines. Short runs."""
from __future__ import annotations

import contextlib
import doctest
import io
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

from ncskit.design import pendulum_design  # noqa: E402

import learning  # noqa: E402


def test_doctests():
    assert doctest.testmod(learning).failed == 0


def test_members_are_the_corners_then_seeded_draws():
    family = {"m": (0.08, 0.15), "l": (0.4, 0.6)}
    a, b = learning.members(family, 3, 7), learning.members(family, 3, 7)
    assert a == b and len(a) == 4 + 3
    assert {tuple(sorted(m.params.items())) for m in a[:4]} == {
        (("l", lo), ("m", mo)) for lo in (0.4, 0.6) for mo in (0.08, 0.15)}
    assert all(0.08 <= m.params["m"] <= 0.15 and 0.4 <= m.params["l"] <= 0.6 for m in a[4:])
    assert learning.members(family, 3, 8)[4:] != a[4:]


def test_the_three_controllers_differ_only_where_they_should():
    d = pendulum_design()
    ds = learning.member_designs(d, learning.Member("x", {"m": 0.12}))
    assert all(x.plant.params["m"] == 0.12 for x in ds.values())
    assert ds["off"].adaptation.gamma == 0.0 and ds["on"].adaptation.gamma == d.adaptation.gamma
    assert ds["oracle"].predictor.kind == "true_model" and ds["on"].predictor.kind == d.predictor.kind
    assert list(ds["on"].prior) == list(d.prior)  # the prior stays the nominal plant's


def test_bad_family_is_refused():
    with pytest.raises(SystemExit, match="'mass' is not a parameter"):
        learning.parse_family(["mass=1,2"], pendulum_design())
    with pytest.raises(SystemExit, match="need finite lo <= hi"):
        learning.parse_family(["m=0.2,0.1"], pendulum_design())


def test_lines(tmp_path):
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert learning.main(["--family", "m=0.08,0.15", "--members", "1", "--t-final", "0.3", "--after", "0.15",
                              "--out", str(tmp_path)]) == 0
    text = printed.getvalue()
    rows = re.findall(r"^LEARNING member=(\d) on=(\S+) off=(\S+) oracle=(\S+)", text, re.M)
    assert [r[0] for r in rows] == ["0", "1", "2"] and all(float(v) > 0 for r in rows for v in r[1:])
    for name in ("LEARNING_GAP_CLOSED", "LEARNING_RATIO_TO_ORACLE", "LEARNING_PRIOR_LOSS"):
        assert re.search(rf"^{name} \S+$", text, re.M), name
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "learning_model.pdf", "learning_model.png", "learning_weights.pdf", "learning_weights.png"]
    with pytest.raises(SystemExit, match="inside the repository"):
        learning.main(["--members", "0", "--out", str(ROOT / "bench" / "plots")])
