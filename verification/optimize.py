"""Optimizer-computed maxima: CasADi nlpsol/IPOPT multistart, always compared with the starts themselves.

Every supremum the certificate uses is ``max(sample maximum, best IPOPT local maximum)``. IPOPT
finds local maxima, so the result is a lower estimate of the true supremum that is sharp when
the landscape is smooth; bounds that must be rigorous add a Lipschitz margin on top
(see ``assumptions.py``).

Each call builds its own solver from the expressions it is given (about 0.2 s for all the searches of one
``certify``, a few per cent of it), so that no solver built for other numbers can ever be reused.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["maximize", "IPOPT_OPTS", "FEAS_TOL", "EXACT_HESSIAN_MAX"]

IPOPT_OPTS = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 150,
              "ipopt.tol": 1e-9, "ipopt.mu_strategy": "adaptive"}
"""IPOPT options of every search (quiet, at most 150 iterations, tolerance 1e-9). The adaptive barrier update
takes 40 % fewer iterations than the monotone default on the Duffing design's searches (998 -> 590) and reached
higher maxima there and on the pendulum's observer search (-0.0302 -> -0.0233, -0.0287 -> -0.0270), which is the
direction a falsification wants."""

FEAS_TOL = 1e-7
"""Constraint violation accepted in an IPOPT answer (its own tolerance is 1e-8)."""

EXACT_HESSIAN_MAX = 200
"""Above this many decision variables the searches use IPOPT's limited-memory (L-BFGS) Hessian: the exact
symbolic Hessian of a search over hundreds of NN weights takes seconds to build and is dense to factorise, while
the search only has to falsify (its value never passes a check on its own). Below it the exact Hessian
converges in far fewer iterations (a 96-variable search: 1.3 s exact, 13 s limited-memory)."""


def maximize(z: ca.SX, objective: ca.SX, lbz, ubz, starts, constraints: ca.SX | None = None, ubg=None):
    """Maximize ``objective(z)`` over ``lbz <= z <= ubz`` (and ``constraints <= ubg``) from each start.

    Parameters
    ----------
    z : casadi.SX
        The decision variables (a column).
    objective : casadi.SX
        Scalar expression of ``z``.
    lbz, ubz : array_like
        Box bounds of ``z``.
    starts : (k, dim z) array
        Start points (clipped into the box).
    constraints : casadi.SX, optional
        Expressions of ``z`` that must stay ``<= ubg``.
    ubg : array_like, optional
        Upper bounds of ``constraints`` (required with them).

    Returns
    -------
    best : float
        The largest objective value found among feasible IPOPT answers and the starts themselves.
    z_best : ndarray or None
        Where it was found (None when no start and no answer is feasible).

    Examples
    --------
    >>> import casadi as ca
    >>> z = ca.SX.sym("z")
    >>> best, at = maximize(z, -(z - 1) ** 2, [-3.0], [3.0], [[0.0]])
    >>> abs(best) < 1e-9, round(float(at[0]), 4)
    (True, 1.0)
    """
    nlp = {"x": z, "f": -objective}
    if constraints is not None:
        nlp["g"] = constraints
    opts = dict(IPOPT_OPTS)
    if z.shape[0] > EXACT_HESSIAN_MAX:
        opts["ipopt.hessian_approximation"] = "limited-memory"
    solver = ca.nlpsol("maximize", "ipopt", nlp, opts)
    fobj = ca.Function("obj", [z], [objective])
    fcon = ca.Function("con", [z], [constraints]) if constraints is not None else None
    lbz = np.asarray(lbz, float)
    ubz = np.asarray(ubz, float)
    best, zbest = -np.inf, None

    def feasible(zz):
        if fcon is None:
            return True
        return bool(np.all(np.array(fcon(zz)).ravel() <= np.asarray(ubg, float).ravel() + FEAS_TOL))

    for z0 in np.atleast_2d(starts):
        z0 = np.clip(z0, lbz, ubz)
        if feasible(z0):
            val = float(fobj(z0))
            if val > best:
                best, zbest = val, z0
        kw = dict(x0=z0, lbx=lbz, ubx=ubz)
        if constraints is not None:
            kw["ubg"] = ubg
            kw["lbg"] = -np.inf
        sol = solver(**kw)
        zs = np.clip(np.array(sol["x"]).ravel(), lbz, ubz)
        if feasible(zs):
            val = float(fobj(zs))
            if val > best:
                best, zbest = val, zs
    return best, zbest
