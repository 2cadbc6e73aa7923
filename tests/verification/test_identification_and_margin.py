"""The shipped prior is reproducible from the shipped data; the data from the experiment; delay-margin bisection."""
import numpy as np
import pytest


def test_prior_reproduces_from_shipped_data(pendulum):
    from ncskit.design.benchmarks import PENDULUM_PRIOR
    from ncskit.verification.identification import identify_prior

    W = identify_prior(pendulum)
    assert np.allclose(W, PENDULUM_PRIOR, rtol=0, atol=1e-9)
    assert np.allclose(pendulum.prior, PENDULUM_PRIOR)


def test_shipped_data_is_the_recorded_experiment(pendulum):
    from ncskit.verification.identification import load_experiment, record_experiment

    shipped = load_experiment("pendulum")
    fresh = record_experiment(pendulum, t_final=2.0)
    k = fresh.shape[0]
    assert np.allclose(shipped[:k, 1], fresh[:, 1], atol=1e-9)
    assert np.allclose(shipped[:k, 2], fresh[:, 2], rtol=1e-7, atol=1e-7)


def test_delay_margin_bisection(monkeypatch, pendulum):
    """The bisection finds the largest m h that passes, with a stand-in certify (the real one is in bench/)."""
    from types import SimpleNamespace

    import ncskit.verification.certifier as certifier
    from ncskit.verification import certified_delay_margin

    calls = []

    def fake(design, starts=2):
        calls.append(design.timing.T)
        return SimpleNamespace(passed=design.timing.T <= 0.0374)

    monkeypatch.setattr(certifier, "certify", fake)
    assert certified_delay_margin(pendulum, T_max=0.2) == pytest.approx(0.037)
    assert len(calls) <= 12
    monkeypatch.setattr(certifier, "certify", lambda d, starts=2: SimpleNamespace(passed=False))
    assert certified_delay_margin(pendulum, T_max=0.2) == 0.0


def test_bisect_largest_finds_the_last_passing_integer():
    from ncskit.verification.delay_margin import bisect_largest

    for edge in range(1, 40):
        calls = []

        def ok(j, edge=edge):
            calls.append(j)
            return j <= edge

        assert bisect_largest(ok, 1, 40) == edge
        assert len(calls) <= 6 and all(1 < j < 40 for j in calls)
    assert bisect_largest(lambda j: False, 0, 5) == 0
