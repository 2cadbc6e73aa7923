"""``ncskit simulate``: npz, summary, plots and one "conservatism" line per certified radius."""
import numpy as np

from ncskit.cli import main
from ncskit.verification.certificate import ERROR_RADII


def test_simulate_command(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["simulate", "examples/pendulum.toml", "--t-final", "2", "--scenario", "random", "--seed", "3",
               "--mc", "3", "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    lines = [line for line in text.splitlines() if "conservatism" in line]
    assert sum(line.strip().split("] ")[-1].startswith(name) for line in lines
               for name in ERROR_RADII) >= 3
    for name in ("trajectories.npz", "summary.md", "run.png", "run.pdf", "baselines.png", "baselines.pdf",
                 "mc_envelope.png", "mc_envelope.pdf"):
        assert (out / name).is_file(), name
    data = np.load(out / "trajectories.npz")
    assert data["design/x"].shape == (2000, 2) and data["mc/tracking"].shape[0] == 3
    assert "Baselines" in (out / "summary.md").read_text()


def test_simulate_errors_exit_2(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "missing.toml"), "--out", str(tmp_path)]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["simulate", "examples/pendulum.toml", "--mc", "-1", "--out", str(tmp_path)]) == 2
