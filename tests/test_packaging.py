"""Packaging: building and installing print no setuptools warning; the wheel ships its data and installs alone.

The source tree is copied first (without .venv, build output and caches), so the build sees what a fresh
clone has and writes nothing into the working tree.
"""
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ncskit", "ncskit.design", "ncskit.verification", "ncskit.simulation", "ncskit.export")
# a line of the build log that setuptools (or pip) prints when something is off
WARNING = re.compile(r"(?i)warning|deprecat|would be ignored")


def _env():
    """The environment without PYTHONDONTWRITEBYTECODE: with it, setuptools warns that it skips byte-compiling."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _run(args, **kw):
    res = subprocess.run([str(a) for a in args], capture_output=True, text=True, env=_env(), **kw)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return res.stdout + res.stderr


def _warnings(log: str) -> list:
    return [line for line in log.splitlines() if WARNING.search(line)]


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    src = tmp_path_factory.mktemp("src") / "ncskit"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis", "ncskit-out"))
    return src


@pytest.fixture(scope="module")
def wheel(source, tmp_path_factory):
    dist = tmp_path_factory.mktemp("dist")
    log = _run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", dist, source], cwd=dist)
    assert "Successfully built" in log
    assert not _warnings(log), _warnings(log)
    wheels = list(dist.glob("ncskit-*.whl"))
    assert len(wheels) == 1
    return wheels[0]


@pytest.mark.slow
def test_pip_install_prints_no_warning(source, tmp_path):
    log = _run([sys.executable, "-m", "pip", "install", "-v", "--no-deps", "--no-build-isolation", "--no-index",
                "--target", tmp_path / "target", source], cwd=tmp_path)
    assert "Successfully installed ncskit" in log
    assert not _warnings(log), _warnings(log)


@pytest.mark.slow
def test_wheel_ships_templates_commands_and_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {f"ncskit/export/templates/{p.name}" for p in (ROOT / "export" / "templates").glob("*.in")}
    expected |= {f"ncskit/commands/{p.name}" for p in (ROOT / "ncskit" / "commands").glob("*.py")}
    expected |= {f"ncskit/verification/data/{p.name}" for p in (ROOT / "verification" / "data").iterdir()}
    expected |= {f"ncskit/simulation/c/{p.name}" for p in (ROOT / "simulation" / "c").glob("*.c")}
    assert len(expected) > 10 and expected <= names, sorted(expected - names)
    assert not any(n.startswith(("design/", "verification/", "simulation/", "export/", "tests/")) for n in names)


@pytest.mark.slow
def test_wheel_installs_into_fresh_venv(wheel, tmp_path):
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv])
    py = venv / "bin" / "python"
    _run([py, "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel])
    # The dependencies (casadi, numpy, ...) come from the test environment, appended *after* the fresh venv's
    # site-packages by a .pth file, so ncskit itself must be imported from the wheel.
    purelib = _run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).strip()
    (Path(purelib) / "test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    code = (
        f"import {', '.join(PACKAGES)}, ncskit.cli;"
        f"assert ncskit.__file__.startswith({str(venv)!r}), ncskit.__file__;"
        "assert ncskit.design.pendulum_design().n == 2;"
        "import importlib.util as u; assert u.find_spec('design') is None, 'generic top-level name leaked';"
        "print(ncskit.__version__)"
    )
    version = _run([py, "-c", code], cwd=tmp_path).strip()
    assert version == wheel.name.split("-")[1]
    usage = _run([venv / "bin" / "ncskit", "--help"], cwd=tmp_path)
    for command in ("demo", "export-c", "simulate", "certify"):
        assert command in usage
