"""The extended observer: its gains place the poles of [[A_J - L c^T, b], [-l_d c^T, 0]] as asked."""
import numpy as np
import pytest

from ncskit.design.extended_observer import (
    design_extended_observer_from,
    extended_error_matrix,
    model_jacobian,
    place_extended_observer,
)

POLES = [
    [-140.0, -161.0, -182.0],
    [-5.0, complex(-8.0, 3.0), complex(-8.0, -3.0)],
    [-40.0, -55.0, -70.0, -85.0],
    [complex(-20.0, 15.0), complex(-20.0, -15.0), -30.0, -31.0],
    [-2.0, -3.0],
]


def _exact_eigenvalues(A):
    """The eigenvalues of the float matrix A, enclosed in arb balls at 300 bits (python-flint), as midpoints."""
    import flint

    old = flint.ctx.prec
    flint.ctx.prec = 300
    try:
        eigs = flint.acb_mat([[flint.acb(float(v)) for v in row] for row in A]).eig()
        for e in eigs:
            assert e.rad() < 1e-40, e  # the enclosure is tight
        return [complex(float(e.real.mid()), float(e.imag.mid())) for e in eigs]
    finally:
        flint.ctx.prec = old


def _matched(got, wanted):
    left = list(got)
    worst = 0.0
    for w in wanted:
        i = int(np.argmin([abs(g - w) for g in left]))
        worst = max(worst, abs(left.pop(i) - w) / abs(w))
    return worst


@pytest.mark.parametrize("poles", POLES, ids=[f"n{len(p) - 1}-{i}" for i, p in enumerate(POLES)])
@pytest.mark.parametrize("j0_scale", [0.0, 1.0, 20.0])
def test_the_error_matrix_has_the_requested_poles(poles, j0_scale):
    n = len(poles) - 1
    j0 = j0_scale * np.linspace(-1.0, 1.5, n)
    g = design_extended_observer_from(j0, poles)
    # the matrix, built again here: [[S + b j0^T - L c^T, b], [-l_d c^T, 0]]
    A = np.zeros((n + 1, n + 1))
    A[:n - 1, 1:n] = np.eye(n - 1)
    A[n - 1, :n] = j0
    A[:n, 0] -= g.L
    A[n - 1, n] = 1.0
    A[n, 0] = -g.l_d
    np.testing.assert_array_equal(A, g.A_e)
    assert _matched(_exact_eigenvalues(A), np.asarray(poles, dtype=complex)) <= 1e-8


def test_pendulum_gains(pendulum):
    """The linearisation is the prior model's gradient at the centre of Omega."""
    d = pendulum.with_(observer={"disturbance": "estimate", "poles": [-140.0, -161.0, -182.0]})
    j0 = model_jacobian(d)
    eps = 1e-6
    from ncskit.design import NNModel
    import casadi as ca
    model = NNModel(d, ca.DM(d.prior))
    fd = [(float(model.f_hat(ca.DM(eps * e))) - float(model.f_hat(ca.DM(-eps * e)))) / (2 * eps) for e in np.eye(2)]
    np.testing.assert_allclose(j0, fd, rtol=1e-7)
    np.testing.assert_array_equal(d.eso.j0, j0)
    np.testing.assert_array_equal(d.output_injection, d.eso.L)
    assert _matched(_exact_eigenvalues(d.eso.A_e), [-140.0, -161.0, -182.0]) <= 1e-8


def test_placement_failure_is_a_clear_error():
    A_J = np.array([[0.0, 1.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match=r"observer.poles = \[-1.0, -1.0, -2.0\]: pole placement failed"):
        place_extended_observer(A_J, [-1.0, -1.0, -2.0])
    with pytest.raises(ValueError, match="n \\+ 1 = 3 poles"):
        place_extended_observer(A_J, [-1.0, -2.0])


def test_error_matrix_layout():
    A = extended_error_matrix(np.array([[0.0, 1.0], [2.0, 3.0]]), [4.0, 5.0], 6.0)
    assert A.tolist() == [[-4.0, 1.0, 0.0], [-3.0, 3.0, 1.0], [-6.0, 0.0, 0.0]]


def test_clustered_poles_are_placed_to_scipy_accuracy():
    """place_poles' gains for clustered poles carry relative errors near 1e-9, which the eigenvalues' condition
    amplifies: the placed matrix's exact eigenvalues are within 1e-7 here (the production check is 1e-6)."""
    g = design_extended_observer_from(np.zeros(3), [-40.0, -46.0, -52.0, -58.0])
    assert _matched(_exact_eigenvalues(g.A_e), [-40.0, -46.0, -52.0, -58.0]) <= 1e-7
