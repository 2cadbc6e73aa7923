import warnings

import pytest

warnings.filterwarnings("ignore", category=UserWarning, module="cvxpy")


@pytest.fixture(scope="session")
def pendulum():
    from ncskit.design import pendulum_design

    return pendulum_design()


@pytest.fixture(scope="session")
def cert(pendulum):
    from ncskit.verification import certify

    return certify(pendulum, starts=2)
