import os
import shutil
import sys
import tempfile

import pytest

sys.path.insert(0, os.path.dirname(__file__))

# Compiled libraries of the test session go to a temporary cache, never into the user's ~/.cache/ncskit.
# Set before any test module imports ncskit.simulation.compiled (which reads it when it compiles or loads).
_CACHE = tempfile.mkdtemp(prefix="ncskit-test-cache-")
os.environ["NCSKIT_CACHE"] = _CACHE


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_CACHE, ignore_errors=True)


@pytest.fixture(scope="session")
def pendulum():
    from ncskit.design import pendulum_design

    return pendulum_design()


@pytest.fixture(scope="session")
def third_order():
    from ncskit.design import third_order_design

    return third_order_design()
