"""The layers import only downwards: design -> verification -> simulation -> export -> command line (ncskit/).

Every module's imports are read from its source (ast), so an import inside a function counts too.
"""
from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# source folder -> (package name, layer rank)
LAYERS = {"design": ("ncskit.design", 0), "verification": ("ncskit.verification", 1),
          "simulation": ("ncskit.simulation", 2), "export": ("ncskit.export", 3), "ncskit": ("ncskit", 4)}


def _rank(module: str) -> int | None:
    """Layer of an absolute module name inside ncskit (None for other packages)."""
    if module != "ncskit" and not module.startswith("ncskit."):
        return None
    for package, rank in sorted(LAYERS.values(), key=lambda pr: -len(pr[0])):
        if module == package or module.startswith(package + "."):
            return rank
    raise AssertionError(module)


def _imports(path: Path, package: str):
    """Absolute names of the ncskit modules ``path`` imports (relative imports resolved)."""
    parts = package.split(".")  # the package the file is in (an __init__.py is its own package)
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = parts[:len(parts) - (node.level - 1)]
                yield ".".join(base + ([node.module] if node.module else []))
            else:
                yield node.module


@pytest.mark.parametrize("folder", list(LAYERS))
def test_no_module_imports_a_higher_layer(folder):
    package, rank = LAYERS[folder]
    bad = []
    for path in sorted((ROOT / folder).rglob("*.py")):
        sub = ".".join((package, *path.relative_to(ROOT / folder).parent.parts))
        for module in _imports(path, sub.rstrip(".")):
            other = _rank(module)
            if other is not None and other > rank:
                bad.append(f"{path.relative_to(ROOT)} imports {module}")
    assert not bad, bad


def test_the_checker_sees_relative_and_nested_imports(tmp_path):
    src = tmp_path / "mod.py"
    src.write_text("from .codegen import generate_c\nfrom .. import cli\n\ndef f():\n    from ncskit.export import export_c\n")
    assert list(_imports(src, "ncskit.design")) == ["ncskit.design.codegen", "ncskit", "ncskit.export"]
    assert _rank("ncskit.export.render") == 3 and _rank("ncskit.cli") == 4 and _rank("numpy") is None


def test_every_installed_package_is_a_layer():
    """Each folder that pyproject.toml installs under ``ncskit`` is one of the layers, so no module escapes."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert config["package-dir"] == {package: folder for folder, (package, _) in LAYERS.items()}
    for package in config["packages"]:
        folder = next(f for f, (p, _) in LAYERS.items() if package == p or package.startswith(p + "."))
        assert (ROOT / folder).is_dir(), package
