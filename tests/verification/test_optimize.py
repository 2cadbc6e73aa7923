"""The IPOPT multistart of the falsification searches (verification/optimize.py)."""
import casadi as ca
import numpy as np


def test_limited_memory_search_above_the_exact_hessian_size():
    """Above EXACT_HESSIAN_MAX variables the search still finds the maximum of a concave function."""
    from ncskit.verification import optimize

    n = optimize.EXACT_HESSIAN_MAX + 50
    z = ca.SX.sym("z", n)
    c = np.linspace(-1, 1, n)
    best, at = optimize.maximize(z, -ca.sumsqr(z - c), -2 * np.ones(n), 2 * np.ones(n), np.zeros((2, n)))
    assert best > -1e-8
    assert np.allclose(at, c, atol=1e-4)
