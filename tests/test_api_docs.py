"""docs/api.md lists exactly the public API (the ``__all__`` of each layer) and is what scripts/api_docs.py writes."""
import importlib
import re
import runpy
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parents[1]


def _script():
    """scripts/api_docs.py as a namespace (it is a script, not a module of the package)."""
    return SimpleNamespace(**runpy.run_path(str(ROOT / "scripts" / "api_docs.py")))


def test_api_md_lists_exactly_the_public_names():
    script = _script()
    text = (ROOT / "docs" / "api.md").read_text()
    for package in script.PACKAGES:
        section = text.split(f"## `{package}`\n", 1)[1].split("\n## ", 1)[0]
        listed = re.findall(r"^- `([^`]+)` \(", section, re.M)
        assert listed == list(importlib.import_module(package).__all__), \
            f"docs/api.md, {package}: run python scripts/api_docs.py"


def test_api_md_is_up_to_date():
    assert (ROOT / "docs" / "api.md").read_text() == _script().render(), \
        "docs/api.md is out of date: run python scripts/api_docs.py"


def test_every_public_name_has_a_summary():
    script = _script()
    empty = [f"{p}.{name}" for p in script.PACKAGES for name, _, _, summary in script.public_names(p) if not summary]
    assert not empty, empty
