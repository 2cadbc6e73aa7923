"""The ncskit CLI: the demo runs and writes plots, errors are one line with a nonzero exit."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "ncskit", *args], capture_output=True, text=True, cwd=cwd)


def test_demo_table_and_plots(tmp_path):
    short = tmp_path / "short.toml"
    text = (ROOT / "examples" / "pendulum.toml").read_text().replace("t_final = 20.0", "t_final = 4.0")
    short.write_text(text)
    res = run("demo", str(short), "--out", "out", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    for label in ("NN rollout", "classic Smith", "no compensation", "true model (oracle baseline)",
                  "tuned LQR + Smith predictor"):
        assert label in res.stdout
    assert "max|e|" in res.stdout and "wall" in res.stdout
    assert (tmp_path / "out" / "demo_tracking.png").stat().st_size > 10_000
    # the certificate, its validation on the run, and the C export built and compared with Python
    assert "checks pass (PASSED)" in res.stdout
    assert res.stdout.count("conservatism") == 3
    assert (tmp_path / "out" / "certificate.json").is_file()
    assert "the C loop matches Python" in res.stdout and (tmp_path / "out" / "c" / "ncs_example").is_file()
    assert "notebooks" in res.stdout
    # a second run may replace its own files
    assert run("demo", str(short), "--out", "out", "--no-certify", cwd=tmp_path).returncode == 0


def test_demo_refuses_foreign_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "demo_tracking.png").write_text("somebody else's file")
    short = tmp_path / "short.toml"
    short.write_text((ROOT / "examples" / "pendulum.toml").read_text().replace("t_final = 20.0", "t_final = 1.0"))
    res = run("demo", str(short), "--out", "out", "--no-certify", cwd=tmp_path)
    assert res.returncode != 0
    assert (out / "demo_tracking.png").read_text() == "somebody else's file"
    assert "refusing to overwrite" in res.stderr
    assert "Traceback" not in res.stderr


def test_bad_design_is_one_readable_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "examples" / "pendulum.toml").read_text().replace("T = 0.05", "T = 0.0505"))
    res = run("demo", str(bad), cwd=tmp_path)
    assert res.returncode == 2
    lines = [l for l in res.stderr.splitlines() if l.strip()]
    assert len(lines) == 1 and "timing.T" in lines[0] and "not an integer multiple of h" in lines[0]
    missing = run("demo", str(tmp_path / "nope.toml"), cwd=tmp_path)
    assert missing.returncode == 2 and "no such file" in missing.stderr
