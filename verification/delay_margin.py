"""``certified_delay_margin``: the largest T = m h (bisection on m) at which every check passes."""
from __future__ import annotations

__all__ = ["certified_delay_margin", "bisect_largest"]


def bisect_largest(ok, lo: int, hi: int) -> int:
    """Largest integer j in [lo, hi) with ``ok(j)``, by bisection, given that ``ok(lo)`` holds (or lo is a
    sentinel below every candidate), ``ok(hi)`` fails and ``ok`` is monotone (true, then false).

    Parameters
    ----------
    ok : callable int -> bool
    lo, hi : int

    Returns
    -------
    int

    Examples
    --------
    >>> bisect_largest(lambda j: j <= 7, 1, 40)
    7
    """
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


def certified_delay_margin(design, T_max: float | None = None, starts: int = 4) -> float:
    """Largest certified one-way delay T (seconds) in [h, T_max] found by bisection on m = T/h.

    Assumes the checks are monotone in T (the prediction horizon 2T enters through e^{2 nu T}); each probe is a
    full ``certify`` at that T with the rollout sub-steps set to 2m (one sample each) when the design's value no
    longer divides 2m.

    Parameters
    ----------
    design : ncskit.design.Design
    T_max : float, optional
        Upper end of the search (default 4 max(T, h)).
    starts : int
        IPOPT starts per counterexample search of each probe.

    Returns
    -------
    float
        The delay margin in seconds; 0.0 when even T = h fails.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> round(certified_delay_margin(pendulum_design()), 3)  # doctest: +SKIP
    0.058
    """
    from .certifier import certify

    h = design.timing.h
    m_hi = int(round((T_max if T_max is not None else 4 * max(design.timing.T, h)) / h))

    def ok(m: int) -> bool:
        sub = design.predictor.blocks
        if (2 * m) % sub:
            sub = 2 * m
        d = design.with_(timing={"T": m * h}, predictor={"blocks": sub})
        return certify(d, starts=starts).passed

    if not ok(1):
        return 0.0
    if ok(m_hi):
        return m_hi * h
    return bisect_largest(ok, 1, m_hi) * h
