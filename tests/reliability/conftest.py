"""Fixtures of the bad-input sweep: one real certificate per session, a scratch directory per case."""
import pytest

from .cases import PENDULUM


@pytest.fixture(scope="session")
def cert_text():
    """The JSON of the shipped pendulum's certificate (certified once per session)."""
    from ncskit.design import load_design
    from ncskit.verification import certify

    return certify(load_design(PENDULUM), starts=2).to_json()


@pytest.fixture(autouse=True)
def private_cache(tmp_path_factory, monkeypatch):
    """Each test of the sweep compiles into a cache of its own session (never the user's)."""
    monkeypatch.setenv("NCSKIT_CACHE", str(tmp_path_factory.getbasetemp() / "ncskit-cache"))
