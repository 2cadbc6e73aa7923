"""(T19a): the discrete observer's error map is the code's RK4 step of x' = A_s x minus h L c^T."""
import numpy as np
import pytest


def _rk4_polynomial(A, h, q):
    """R(hA/q)^q with R(X) = I + X + X^2/2 + X^3/6 + X^4/24, written out here independently of the package."""
    X = A * h / q
    R = np.eye(A.shape[0]) + X + X @ X / 2 + X @ X @ X / 6 + X @ X @ X @ X / 24
    return np.linalg.matrix_power(R, q)


@pytest.mark.parametrize("q", [1, 3])
def test_observer_error_map_is_the_rk4_polynomial(pendulum, q):
    from ncskit.verification.discrete import observer_error_map

    d = pendulum.with_(timing={"rk4_substeps": q})
    g, h = d.gains, d.timing.h
    E = observer_error_map(d)
    assert np.allclose(E, _rk4_polynomial(g.A_s, h, q) - h * np.outer(g.L, g.c), rtol=0, atol=1e-14)
    # not the Euler map: the RK4 terms are there
    assert np.max(np.abs(E - (np.eye(2) + h * g.A_s - h * np.outer(g.L, g.c)))) > 1e-9
