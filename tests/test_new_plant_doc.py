"""docs/new_plant.md runs as written: its files, its commands in order, the figures it quotes."""
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from ncskit.cli import main

DOC = Path(__file__).resolve().parents[1] / "docs" / "new_plant.md"


def blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", DOC.read_text(), flags=re.S)


def test_the_page_runs_from_a_plant_file_to_a_certified_c_export(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    files = [b for b in blocks("toml") if b.startswith("# file: ")]
    assert files, "the page shows its design file"
    for text in files:
        name = text.splitlines()[0].removeprefix("# file: ").strip()
        Path(name).write_text(text.split("\n", 1)[1])
    commands = [line for b in blocks("sh") for line in b.splitlines() if line.startswith("ncskit ")]
    assert [c.split()[1] for c in commands] == ["experiment", "identify", "certify", "synthesize", "simulate",
                                                "export-c"]
    printed = {}
    for command in commands:
        status = main(shlex.split(command)[1:])
        out = capsys.readouterr()
        assert status == 0, f"{command}: exit {status}\n{out.out}\n{out.err}"
        printed[command.split()[1]] = out.out
    assert "30000 samples" in printed["experiment"]
    assert Path("tank_identified.toml").is_file() and "noise on y: sd 0.001" in printed["identify"]
    assert "PASSED: 21/21 checks pass" in printed["certify"] and Path("cert.json").is_file()
    assert "Pareto front" in printed["synthesize"] and "re-certified: PASSED" in printed["synthesize"]
    assert Path("synth/tank_identified_synthesized.toml").is_file()
    assert Path("synth/tank_identified_synthesized_cert.json").is_file()
    assert Path("sim/summary.md").is_file()
    assert "certificate: all checks passed" in printed["export-c"]
    if shutil.which("make") and shutil.which("cc"):
        subprocess.run(["make", "-C", "c"], check=True, capture_output=True)


def test_the_quoted_error_is_what_a_mistake_prints(tmp_path, capsys):
    text = next(b for b in blocks("toml") if b.startswith("# file: "))
    path = tmp_path / "tank.toml"
    path.write_text(text.replace('f = "-c*sqrt(x1)/A"', 'f = "-c*sqrt(x1/A"'))
    assert main(["certify", str(path)]) == 2
    quoted = re.search(r"`(plant\.f = .*?column 8)`", DOC.read_text().replace("\n", " ")).group(1)
    assert capsys.readouterr().err.strip() == f"ncskit certify: error: {quoted}"
