"""Solving the SDPs: Clarabel first, SCS as fallback, and numpy re-checks of every answer."""
from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np

__all__ = ["solve", "sym", "max_eig", "min_eig"]


def solve(problem: cp.Problem, fallback: bool = True) -> str:
    """Solve with Clarabel, fall back to SCS; return the status (never trusted alone: callers re-check).

    Parameters
    ----------
    problem : cvxpy.Problem
    fallback : bool
        Whether to try SCS when Clarabel returns no optimum. A search over a grid of one parameter turns it off
        for its first pass (a point Clarabel cannot solve is skipped) and on only when no point was solved.

    Returns
    -------
    str
        The cvxpy status of the last attempt.

    Examples
    --------
    >>> import cvxpy as cp
    >>> x = cp.Variable()
    >>> status = solve(cp.Problem(cp.Minimize(x), [x >= 1]))
    >>> status, round(float(x.value), 6)
    ('optimal', 1.0)
    """
    solvers = (("CLARABEL", {}), ("SCS", {"eps": 1e-9, "max_iters": 20000}))
    for solver, kw in solvers if fallback else solvers[:1]:
        try:
            with warnings.catch_warnings():
                # "solution may be inaccurate": every answer is re-checked with numpy by the caller
                warnings.simplefilter("ignore")
                problem.solve(solver=solver, warm_start=False, **kw)  # the same answer whatever was solved before
        except Exception:  # noqa: BLE001 - any solver failure means: try the next solver
            continue
        if problem.status in ("optimal", "optimal_inaccurate"):
            return problem.status
    return problem.status or "solver_error"


def sym(M) -> np.ndarray:
    """The symmetric part (M + M^T) / 2.

    Parameters
    ----------
    M : (n, n) array_like

    Returns
    -------
    ndarray

    Examples
    --------
    >>> sym([[0.0, 2.0], [0.0, 0.0]]).tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    M = np.asarray(M, dtype=float)
    return 0.5 * (M + M.T)


def max_eig(M) -> float:
    """Largest eigenvalue of the symmetric part (numpy re-check).

    Parameters
    ----------
    M : (n, n) array_like

    Returns
    -------
    float

    Examples
    --------
    >>> max_eig([[1.0, 0.0], [0.0, 3.0]])
    3.0
    """
    return float(np.max(np.linalg.eigvalsh(sym(M))))


def min_eig(M) -> float:
    """Smallest eigenvalue of the symmetric part (numpy re-check).

    Parameters
    ----------
    M : (n, n) array_like

    Returns
    -------
    float

    Examples
    --------
    >>> min_eig([[1.0, 0.0], [0.0, 3.0]])
    1.0
    """
    return float(np.min(np.linalg.eigvalsh(sym(M))))
