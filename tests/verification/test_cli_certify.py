"""``ncskit certify``: table, JSON, exit status, no overwriting, one-line errors (run in-process)."""
import json
from pathlib import Path

from ncskit.cli import main

ROOT = Path(__file__).resolve().parents[2]
PENDULUM = str(ROOT / "examples" / "pendulum.toml")


def test_certify_pendulum_writes_json(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["certify", PENDULUM, "--json", "c.json", "--starts", "2"]) == 0
    out = capsys.readouterr().out
    assert "gain_condition" in out and "PASSED" in out
    lmi = next(line for line in out.splitlines() if line.startswith("adaptive_lmi"))
    assert "(feasible)" in lmi and "inf" not in lmi  # a feasibility check reads as one, not "< inf"
    d = json.loads((tmp_path / "c.json").read_text())
    assert d["passed"] is True and d["checks"]
    (tmp_path / "mine.json").write_text("keep me")
    assert main(["certify", PENDULUM, "--json", "mine.json"]) == 2
    err = capsys.readouterr().err
    assert (tmp_path / "mine.json").read_text() == "keep me"
    assert len(err.strip().splitlines()) == 1 and "--force" in err
    # --force replaces it (a failing design keeps this test fast; the exit status says it failed)
    bad = tmp_path / "bad.toml"
    from ncskit.design import pendulum_design

    bad.write_text(pendulum_design().with_(observer={"filter_roots": [-5.0], "alpha0": 10.0}).to_toml())
    assert main(["certify", str(bad), "--json", "mine.json", "--force", "--starts", "2"]) == 1
    assert json.loads((tmp_path / "mine.json").read_text())["passed"] is False


def test_failing_design_exits_nonzero(tmp_path, pendulum, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(pendulum.with_(observer={"filter_roots": [-5.0], "alpha0": 10.0}).to_toml())
    assert main(["certify", str(bad), "--starts", "2"]) == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "gain_condition" in out.split("FAILED")[-1]


def test_missing_file_one_line_error(tmp_path, capsys):
    assert main(["certify", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no such file" in err
