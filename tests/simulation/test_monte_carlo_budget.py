"""A Monte Carlo called through the API is held to the same memory and time budget as the command line."""
import time

import pytest

from ncskit.design import pendulum_design
from ncskit.simulation.monte_carlo import monte_carlo


def test_an_oversized_monte_carlo_is_refused_before_any_allocation():
    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"--mc 1000000000 runs .* more than the budget"):
        monte_carlo(pendulum_design(), 10**9, progress=False)
    assert time.perf_counter() - start < 5.0
