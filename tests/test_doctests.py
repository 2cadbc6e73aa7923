"""The Examples of every docstring run and print what they say (doctest), module by module.

An example marked ``# doctest: +SKIP`` (a full certificate sweep, a long run) is shown but not run.
"""
from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

PACKAGES = ("ncskit.design", "ncskit.verification", "ncskit.simulation", "ncskit.export", "ncskit")
SKIP = {"ncskit.__main__"}  # running it is running the command line


def _modules() -> list:
    out = []
    for package in PACKAGES:
        pkg = importlib.import_module(package)
        out.append(package)
        prefix = package + "."
        out += [m.name for m in pkgutil.walk_packages(pkg.__path__, prefix) if m.name not in SKIP]
    return sorted(set(out))


@pytest.mark.parametrize("name", _modules())
def test_examples_run(name, tmp_path, monkeypatch):
    module = importlib.import_module(name)
    monkeypatch.chdir(tmp_path)  # an example that writes files writes them here
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report = []
    for test in finder.find(module, name):
        runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)
