"""The repository speaks of itself alone: no tracked file cites a note, an issue or a path outside it.

Every reference goes to a file of the repository (docs/design.md, docs/theory.md, ...) or states the content
itself. ALLOWED holds the few lines where a flagged word has its ordinary meaning.
"""
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SELF = Path(__file__).resolve().relative_to(ROOT).as_posix()

PATTERNS = {
    "a design note outside the repository": r"\bDESIGN\b",
    "an issue number": r"(?i)\bissues? #?\d",
    "a contract": r"(?i)(?<!fp-)\bcontract\b",
    "the shared folder": r"\.\./shared\b|(?<![\w.-])shared/",
    "the source paper's file": r"\bseed/\d",
    "a path outside the repository": r"(?<![\w.~-])/(work|home|root|Users|mnt)/",
    "a team role": r"(?i)\bthe lead\b|\blead's\b|\(lead\)|\b(export|simulation|verification|tracking|design) helper\b",
}

# (file, text of the line) -> why the word is fine there
ALLOWED = {
    ("LICENSE", "WHETHER IN CONTRACT"): "the license text",
    ("export/templates/fmi2FunctionTypes.h.in", "WHETHER IN CONTRACT"): "the FMI standard header's BSD license text",
    ("export/templates/fmi2Functions.h.in", "WHETHER IN CONTRACT"): "the FMI standard header's BSD license text",
    ("export/templates/fmi2TypesPlatform.h.in", "WHETHER IN CONTRACT"): "the FMI standard header's BSD license text",
    ("design/basis.py", "contract the first axis"): "contract as a verb: a tensor contraction",
    ("tests/export/fuzz_driver.c", "Fuzz and contract driver"): "the C wrapper's pre- and postconditions",
    ("tests/export/fuzz_driver.c", "the wrapper's contract"): "the C wrapper's pre- and postconditions",
}


def tracked_files() -> list:
    """The files git tracks (with the working tree's content), or every file when this is not a checkout."""
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
        names = [n for n in out.decode().split("\0") if n]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", ".venv", "build", "dist", "__pycache__", ".pytest_cache", ".hypothesis", "ncskit-out"}
        names = [p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*")
                 if p.is_file() and not skip & set(p.relative_to(ROOT).parts)]
    return sorted(n for n in names if n != SELF and (ROOT / n).is_file())


def _text(path: Path) -> str | None:
    data = path.read_bytes()
    if b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def findings(name: str, text: str) -> list:
    """(line number, what, line) of every flagged reference in ``text`` that ALLOWED does not cover."""
    out = []
    for number, line in enumerate(text.splitlines(), 1):
        for what, pattern in PATTERNS.items():
            if re.search(pattern, line) and not any(f == name and part in line for f, part in ALLOWED):
                out.append((number, what, line.strip()[:160]))
    return out


def test_no_reference_outside_the_repository():
    bad = []
    for name in tracked_files():
        text = _text(ROOT / name)
        if text is not None:
            bad += [f"{name}:{n}: {what}: {line}" for n, what, line in findings(name, text)]
    assert not bad, "\n".join(bad)


def test_every_allowed_line_is_still_there():
    stale = [f"{f}: {part!r}" for f, part in ALLOWED if part not in ((ROOT / f).read_text() if (ROOT / f).is_file()
                                                                    else "")]
    assert not stale, stale


@pytest.mark.parametrize("line", [
    "see DESIGN §7", "The symbols follow DESIGN.md", "(simulation helper, issue 4)", "by the team contract",
    "read ../shared/notes.md", "/work/main/design", "requested in CONTRACT.md", "the lead's rule",
])
def test_the_patterns_catch_outside_references(line):
    assert findings("docs/example.md", line)


@pytest.mark.parametrize("line", [
    "DESIGN_FORMAT = 'ncskit-design/2'", "the design of the controller", "-ffp-contract=off",
    "see docs/design.md §3", "compiled into /tmp/ncskit-cache", "the issue of the delay",
])
def test_ordinary_words_pass(line):
    assert not findings("docs/example.md", line)
