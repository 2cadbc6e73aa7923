"""Every bad command line of ``cases.py``: the exit status, no traceback, one line naming the parameter or file,
and no file changed outside the output folder.

Cheap cases run ``ncskit.cli.main`` in this process; the ``heavy`` ones (which would hang or allocate without
bound if a size check were missing) run in a subprocess limited to 10 s and 1 GiB of address space beyond the
interpreter's own start-up.
"""
import contextlib
import hashlib
import io
import os
import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from ncskit.cli import main

from .cases import PENDULUM, all_cli_cases

CASES = all_cli_cases()


def tree(root: Path, skip: Path) -> dict:
    """Every file under ``root`` but ``skip``: path -> (kind, SHA-256 or link target)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        d = Path(dirpath)
        if d == skip or skip in d.parents:
            dirnames[:] = []
            continue
        for name in dirnames + filenames:
            p = d / name
            if p == skip:
                continue
            if p.is_symlink():
                out[str(p)] = ("link", os.readlink(p))
            elif p.is_file():
                try:
                    out[str(p)] = ("file", hashlib.sha256(p.read_bytes()).hexdigest())
                except OSError:
                    out[str(p)] = ("file", "unreadable")
            elif p.is_dir():
                out[str(p)] = ("dir", "")
    return out


def prepare(case, tmp: Path, cert_text: str) -> list:
    design = tmp / "pendulum.toml"
    shutil.copy(PENDULUM, design)
    cert = tmp / "cert.json"
    cert.write_text(cert_text)
    values = {"tmp": str(tmp), "design": str(design), "cert": str(cert), "out": str(tmp / "out")}
    if case.setup is not None:
        with_cert = getattr(case.setup, "needs_certificate", False)
        values.update(case.setup(tmp, cert_text) if with_cert else case.setup(tmp))
    return [a.format(**values) for a in case.argv]


def check_message(case, status: int, err: str):
    assert "Traceback" not in err, err
    if case.status == -1 and os.geteuid() == 0 and status == 0:
        return  # chmod 000 means nothing to root: the command ran
    expected = 2 if case.status == -1 else case.status
    assert status == expected, err
    lines = [line for line in err.splitlines() if line.strip() and "Warning" not in line]
    assert lines, "no message"
    message = lines[-1]
    assert message.startswith(("ncskit", "usage")), err
    for word in case.expect:
        assert word in message, f"{word!r} not in {message!r}"


@pytest.mark.parametrize("case", [c for c in CASES if not c.heavy], ids=lambda c: c.name)
def test_bad_command_line(case, tmp_path, cert_text, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = prepare(case, tmp_path, cert_text)
    if case.status == -1 and os.geteuid() == 0:
        pytest.skip("chmod 000 does not stop root from reading")
    before = tree(tmp_path, tmp_path / "out")
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main(argv)
    check_message(case, status, err.getvalue())
    assert tree(tmp_path, tmp_path / "out") == before
    if (tmp_path / "out").is_dir():  # a refused command claims nothing in its output folder
        assert not (tmp_path / "out" / ".ncskit-manifest").exists()


HEAVY = [c for c in CASES if c.heavy]


@pytest.fixture(scope="module")
def heavy_results(tmp_path_factory, cert_text):
    """Every heavy case run once in one subprocess under ``heavy_runner``'s limits: name -> (result, dir)."""
    batch, dirs = [], {}
    for i, case in enumerate(HEAVY):
        tmp = tmp_path_factory.mktemp(f"heavy{i}")
        batch.append({"name": case.name, "argv": prepare(case, tmp, cert_text), "cwd": str(tmp)})
        dirs[case.name] = (tmp, tree(tmp, tmp / "out"))
    spec = tmp_path_factory.mktemp("heavy") / "cases.json"
    spec.write_text(json.dumps(batch))
    proc = subprocess.run([sys.executable, str(Path(__file__).with_name("heavy_runner.py")), str(spec)],
                          capture_output=True, text=True, timeout=60 + 15 * len(HEAVY))
    assert proc.returncode == 0, proc.stderr[-2000:]
    return {r["name"]: (r, *dirs[r["name"]]) for r in json.loads(proc.stdout.splitlines()[-1])}


@pytest.mark.parametrize("case", HEAVY, ids=lambda c: c.name)
def test_refused_before_it_grows(case, heavy_results):
    result, tmp, before = heavy_results[case.name]
    assert result["status"] not in ("timeout", "memory limit"), result
    assert result["seconds"] < 10
    check_message(case, result["status"], result["stderr"])
    assert tree(tmp, tmp / "out") == before
