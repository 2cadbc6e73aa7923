"""A third-order plant the package does not ship (bench/synthesis_unstable3.toml): its start design fails only
`containment_initial` (observer peaking), and the design `ncskit synthesize` chose for it (bench/RESULTS.md,
Synthesis) passes every check."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def start():
    from ncskit.design import load_design

    return load_design(ROOT / "bench/synthesis_unstable3.toml")


def test_start_design_fails_containment_initial_only(start):
    from ncskit.verification import certify

    cert = certify(start)
    assert [c.name for c in cert.checks if not c.passed] == ["containment_initial"]


def test_synthesized_design_certifies(start):
    from ncskit.verification import certify

    from ncskit.design import Design

    data = start.to_dict()
    data["plant"]["u_max"] = 17.5
    data["observer"].update(alpha0=76.87, filter_roots=[-43.4, -49.77])
    data["controller"].update(lam=[6.932, 9.225], k=3.193)
    data["adaptation"].update(gamma=593.8, sigma=0.005353, rho=0.003991)
    chosen = Design.from_dict(data, base_dir=ROOT / "bench")
    cert = certify(chosen)
    assert cert.passed, [c.name for c in cert.checks if not c.passed]
    assert cert.radii["tracking"] < 1.0
