"""``radius_curve``: the certified radii as a function of the projection radius rho (the prior-knowledge curve)."""
from __future__ import annotations

__all__ = ["radius_curve", "radius_curve_table"]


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

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> [row] = radius_curve(pendulum_design(), [0.005])  # the shipped rho
    >>> row["passed"], bool(row["tracking"] < 0.5)
    (True, True)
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


def radius_curve_table(rows) -> str:
    """The rows of ``radius_curve`` as a fixed-width table: rho, delta_bar, the three error radii, the verdict.

    Parameters
    ----------
    rows : list of dict
        As ``radius_curve`` returns them.

    Returns
    -------
    str

    Examples
    --------
    >>> row = {"rho": 0.01, "delta_bar": 1.05, "observer": 0.03, "prediction": 0.188, "tracking": 0.591,
    ...        "passed": False, "failed": ["saturation_inactive"]}
    >>> print(radius_curve_table([row]))
         rho  delta_bar   observer  prediction   tracking  verdict
        0.01       1.05       0.03       0.188      0.591  fails saturation_inactive
    """
    lines = [f"{'rho':>8s} {'delta_bar':>10s} {'observer':>10s} {'prediction':>11s} {'tracking':>10s}  verdict"]
    for row in rows:
        verdict = "pass" if row["passed"] else "fails " + ", ".join(row["failed"])
        lines.append(f"{row['rho']:8.4g} {row['delta_bar']:10.4g} {row['observer']:10.4g} {row['prediction']:11.4g} "
                     f"{row['tracking']:10.4g}  {verdict}")
    return "\n".join(lines)
