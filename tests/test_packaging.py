"""The wheel installs into a fresh virtual environment and exposes ncskit.design/.verification/.simulation."""
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_wheel_installs_into_fresh_venv(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist), str(ROOT)],
                   check=True, capture_output=True, cwd=tmp_path)
    wheels = list(dist.glob("ncskit-*.whl"))
    assert len(wheels) == 1
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheels[0])], check=True)
    # The dependencies (casadi, numpy, ...) come from the test environment, appended *after* the
    # fresh venv's site-packages, so ncskit itself must be imported from the wheel.
    deps = sysconfig.get_paths()["purelib"]
    code = (
        f"import sys; sys.path.append({deps!r});"
        "import ncskit, ncskit.design, ncskit.verification, ncskit.simulation, ncskit.cli;"
        f"assert ncskit.__file__.startswith({str(venv)!r}), ncskit.__file__;"
        "assert ncskit.design.pendulum_design().n == 2;"
        "import importlib.util as u; assert u.find_spec('design') is None, 'generic top-level name leaked';"
        "print('ok')"
    )
    out = subprocess.run([str(py), "-c", code], check=True, capture_output=True, text=True, cwd=tmp_path)
    assert out.stdout.strip() == "ok"
    listing = subprocess.run([str(py), "-m", "pip", "show", "-f", "ncskit"], capture_output=True, text=True).stdout
    assert "ncskit/design/closed_loop.py" in listing
    assert "ncskit/verification/__init__.py" in listing and "ncskit/simulation/__init__.py" in listing
