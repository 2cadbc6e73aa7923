"""``radius_curve``: the certified radii as a function of the projection radius rho (the prior-knowledge curve)."""
from __future__ import annotations

__all__ = ["radius_curve"]


def radius_curve(design, rhos, starts: int = 2) -> list[dict]:
    """For each rho: certify the design with ``adaptation.rho`` (a ball around the same prior).

    Parameters
    ----------
    design : ncskit.design.Design
    rhos : iterable of float
        The ball radii rho.
    starts : int
        IPOPT starts per counterexample search.

    Returns
    -------
    list of dict
        One ``{"rho", "passed", "failed", "eps_bar", "delta_bar", **radii}`` per rho (``failed``: the names of the
        failed checks).
    """
    from .certifier import certify

    out = []
    for rho in rhos:
        d = design.with_(adaptation={"projection": "ball", "rho": float(rho)})
        cert = certify(d, starts=starts)
        c = cert.constants["assumptions"]
        out.append({"rho": float(rho), "passed": cert.passed, "failed": [x.name for x in cert.failed()],
                    "eps_bar": c["eps_bar"], "delta_bar": cert.constants["delta_bar"], **cert.radii})
    return out
