import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))


@pytest.fixture(scope="session")
def pendulum():
    from ncskit.design import pendulum_design

    return pendulum_design()


@pytest.fixture(scope="session")
def third_order():
    from ncskit.design import third_order_design

    return third_order_design()
