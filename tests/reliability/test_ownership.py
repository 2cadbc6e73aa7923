"""Multi-step output-folder scenarios and cache conditions: nothing of the user's is overwritten, created or run."""
import contextlib
import io
import os
import subprocess
import warnings
from pathlib import Path

import casadi as ca
import pytest

from ncskit.cli import main
from ncskit.export import OutputDir
from ncskit.export.output_dir import MANIFEST
from ncskit.simulation import compiled

from .cases import PENDULUM


def cli(*argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main([str(a) for a in argv])
    assert "Traceback" not in err.getvalue()
    return status, err.getvalue()


def test_refused_export_claims_nothing(tmp_path):
    out = tmp_path / "c"
    out.mkdir()
    (out / "main.c").write_text("/* the user's */")
    status, err = cli("export-c", PENDULUM, "--no-certify", "--out", out)
    assert status == 2 and "main.c" in err and "refusing" in err
    assert not (out / MANIFEST).exists()
    (out / "plant.c").write_text("/* the user's too */")
    status, err = cli("export-c", PENDULUM, "--no-certify", "--out", out)
    assert status == 2
    assert (out / "plant.c").read_text() == "/* the user's too */" and (out / "main.c").read_text() == "/* the user's */"


def test_failed_certify_claims_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(PENDULUM.read_text().replace("T = 0.05", "T = -1.0"))
    status, err = cli("certify", bad, "--json", tmp_path / "d" / "cert.json")
    assert status == 2 and "timing.T" in err
    assert not (tmp_path / "d" / MANIFEST).exists()
    (tmp_path / "d").mkdir(exist_ok=True)
    (tmp_path / "d" / "cert.json").write_text("the user's")
    with pytest.raises(FileExistsError, match="not written by ncskit"):
        OutputDir(tmp_path / "d").write_text("cert.json", "{}")
    assert (tmp_path / "d" / "cert.json").read_text() == "the user's"


def test_a_claimed_name_replaced_by_a_symlink_is_not_followed(tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("precious")
    out = OutputDir(tmp_path / "out")
    out.write_text("summary.md", "ours")
    (tmp_path / "out" / "summary.md").unlink()
    os.symlink(outside, tmp_path / "out" / "summary.md")
    with pytest.raises(FileExistsError, match="symbolic link"):
        OutputDir(tmp_path / "out", overwrite=True).write_text("summary.md", "again")
    assert outside.read_text() == "precious"


def test_a_dangling_symlink_creates_nothing_outside(tmp_path):
    (tmp_path / "out").mkdir()
    os.symlink(tmp_path / "elsewhere" / "created.c", tmp_path / "out" / "controller.c")
    (tmp_path / "elsewhere").mkdir()
    status, err = cli("export-c", PENDULUM, "--no-certify", "--out", tmp_path / "out", "--force")
    assert status == 2 and "symbolic link" in err
    assert not (tmp_path / "elsewhere" / "created.c").exists()
    assert not (tmp_path / "out" / MANIFEST).exists()


def test_names_outside_the_folder_are_refused(tmp_path):
    out = OutputDir(tmp_path / "out")
    for name in ("../escape.txt", "/tmp/x", "..", MANIFEST, ""):
        with pytest.raises(ValueError, match="plain file name"):
            out.write_text(name, "x")
    assert not (tmp_path / "escape.txt").exists()


@pytest.mark.parametrize("garbage", ["{not json", "[1, 2]", '{"a": 1}', '["../../etc/passwd"]', "\udcff"])
def test_a_garbage_manifest_owns_nothing(tmp_path, garbage):
    d = tmp_path / "out"
    d.mkdir()
    (d / MANIFEST).write_text(garbage, errors="surrogateescape")
    (d / "a.txt").write_text("the user's")
    out = OutputDir(d)
    assert out.owned == []
    with pytest.raises(FileExistsError):
        out.write_text("a.txt", "ours")
    out.write_text("b.txt", "ours")
    assert OutputDir(d).owned == ["b.txt"] and (d / "a.txt").read_text() == "the user's"


def test_a_failed_write_is_not_recorded(tmp_path):
    out = OutputDir(tmp_path)

    def half(path):
        path.write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        out.write_with("big.npz", half)
    assert not (tmp_path / "big.npz").exists() and out.owned == []
    assert [p.name for p in tmp_path.iterdir()] == []  # no partial file left


# the cache -----------------------------------------------------------------------------------------------
def twice(name):
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [2 * x])


def build(directory, name="ncs_cache_probe"):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        f = compiled.compile_function(twice(name), "reliab", directory)
        assert float(f(1.5)) == 3.0
    return [str(w.message) for w in caught if issubclass(w.category, compiled.CacheWarning)]


def library(directory):
    (lib,) = Path(directory).glob("*.so")
    return lib


def replace_file(path: Path, data: bytes):
    """Replace ``path`` by a new file (as another process would; a library loaded here keeps its mapping)."""
    tmp = path.with_name(path.name + ".new")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def predicted_library(directory: Path, fun, key: str = "reliab") -> Path:
    """Where the cache puts ``fun``'s library: a name anyone can compute."""
    import hashlib

    flags = compiled._cflags()
    src_hash = hashlib.sha256(compiled._generate(fun) + " ".join(flags).encode() + ca.__version__.encode())
    return directory / f"{key[:16]}-{fun.name()}-{src_hash.hexdigest()[:12]}.so"


def test_a_truncated_library_is_rebuilt_with_a_notice(tmp_path):
    assert build(tmp_path) == []
    lib = library(tmp_path)
    replace_file(lib, lib.read_bytes()[:100])
    compiled._external.cache_clear()
    notices = build(tmp_path, "ncs_cache_probe")
    assert len(notices) == 1 and "rebuilt" in notices[0] and str(lib) in notices[0]
    assert build(tmp_path) == []  # repaired


def test_a_planted_library_is_never_loaded(tmp_path):
    marker = tmp_path / "constructor-ran"
    directory = tmp_path / "c"
    directory.mkdir(mode=0o700)
    lib = predicted_library(directory, twice("ncs_planted"))
    evil = tmp_path / "evil.c"
    evil.write_text(f'#include <stdio.h>\n__attribute__((constructor)) static void run(void) {{ '
                    f'FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n'
                    'int ncs_planted(void) { return 0; }\n')
    subprocess.run(["gcc", "-shared", "-fPIC", str(evil), "-o", str(lib)], check=True)
    lib.with_suffix(".sha256").write_text("0" * 64 + " " + "0" * 64 + "\n")  # a made-up record does not help
    notices = build(directory, "ncs_planted")
    assert not marker.exists()
    assert len(notices) == 1 and "rebuilt" in notices[0]


def test_a_library_without_its_record_is_rebuilt(tmp_path):
    build(tmp_path, "ncs_no_record")
    library(tmp_path).with_suffix(".sha256").unlink()
    compiled._external.cache_clear()
    assert len(build(tmp_path, "ncs_no_record")) == 1


def test_a_symlinked_library_is_not_followed(tmp_path):
    directory = tmp_path / "c"
    directory.mkdir(mode=0o700)
    lib = predicted_library(directory, twice("ncs_linked"))
    build(tmp_path / "elsewhere", "ncs_linked")
    os.symlink(library(tmp_path / "elsewhere"), lib)
    assert len(build(directory, "ncs_linked")) == 1
    assert not lib.is_symlink()


def test_a_cache_that_is_a_file_falls_back_to_a_private_directory(tmp_path, monkeypatch):
    monkeypatch.setattr(compiled, "_PRIVATE", [])
    monkeypatch.setattr(compiled, "_NOTICED", set())
    not_a_dir = tmp_path / "file"
    not_a_dir.write_text("x")
    notices = build(not_a_dir / "compiled", "ncs_fallback")
    assert len(notices) == 1 and "private" in notices[0]
    private = compiled._PRIVATE[0]
    assert private != Path("/tmp/ncskit-cache") and oct(private.stat().st_mode & 0o777) == "0o700"
    assert private.stat().st_uid == os.getuid()


def test_a_read_only_cache_is_reported_once(tmp_path, monkeypatch):
    monkeypatch.setattr(compiled, "_PRIVATE", [])
    monkeypatch.setattr(compiled, "_NOTICED", set())
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    real_access = os.access  # root can write anywhere: say no for this directory
    monkeypatch.setattr(compiled.os, "access", lambda path, mode, **kw: False if Path(path) == ro
                        else real_access(path, mode, **kw))
    first = build(ro, "ncs_ro_one")
    second = build(ro, "ncs_ro_two")
    assert len(first) == 1 and "read-only" in first[0] and second == []
    assert not any(ro.iterdir())


def test_a_cache_open_to_others_is_made_private(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    assert build(shared, "ncs_shared") == []
    assert oct(shared.stat().st_mode & 0o777) == "0o700"


def test_the_default_cache_is_per_user_and_private(tmp_path, monkeypatch):
    monkeypatch.setenv("NCSKIT_CACHE", str(tmp_path / "home-cache"))
    build(None, "ncs_default")
    directory = tmp_path / "home-cache" / "compiled"
    assert oct(directory.stat().st_mode & 0o777) == "0o700"


# a forged certificate: edited and its digest recomputed ----------------------------------------------------
def test_verify_catches_a_forged_certificate(tmp_path, cert_text):
    from ncskit.verification import Certificate

    forged = Certificate.from_json(cert_text)
    forged.radii["tracking"] = 1e-3  # tighter than certify proves, with a fresh digest
    path = tmp_path / "forged.json"
    path.write_text(forged.to_json())
    Certificate.load(path)  # a recomputed digest passes the integrity check: only re-running the checks can tell
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main(["certify", str(PENDULUM), "--starts", "2", "--verify", str(path)])
    assert status == 1 and "DIFFERS" in out.getvalue() and "radii.tracking" in out.getvalue(), out.getvalue()
