"""Optimizer-computed maxima: CasADi nlpsol/IPOPT multistart, always compared with a dense sample.

Every supremum the certificate uses is ``max(sample maximum, best IPOPT local maximum)``. IPOPT
finds local maxima, so the result is a lower estimate of the true supremum that is sharp when
the landscape is smooth; bounds that must be rigorous add a Lipschitz margin on top
(see ``assumptions.py``).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["maximize", "IPOPT_OPTS"]

IPOPT_OPTS = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 150,
              "ipopt.tol": 1e-9}

_SOLVERS: dict = {}
FEAS_TOL = 1e-7
"""Constraint violation accepted in an IPOPT answer (its own tolerance is 1e-8)."""


def maximize(key, z: ca.SX, objective: ca.SX, lbz, ubz, starts, constraints: ca.SX | None = None,
             ubg=None, params: ca.SX | None = None, pvalue=None):
    """Maximize ``objective(z)`` over ``lbz <= z <= ubz`` (and ``constraints <= ubg``) from each start.

    Parameters
    ----------
    key : hashable
        Cache key for the built solver (problems with the same structure reuse it).
    starts : (k, dim z) array
        Start points (clipped into the box).

    Returns
    -------
    best : float
        The largest objective value found among feasible IPOPT answers and the starts themselves.
    z_best : ndarray
        Where it was found.
    """
    if key not in _SOLVERS:
        nlp = {"x": z, "f": -objective}
        if constraints is not None:
            nlp["g"] = constraints
        if params is not None:
            nlp["p"] = params
        solver = ca.nlpsol(f"max_{len(_SOLVERS)}", "ipopt", nlp, IPOPT_OPTS)
        fobj = ca.Function("obj", [z] + ([params] if params is not None else []), [objective])
        fcon = ca.Function("con", [z] + ([params] if params is not None else []), [constraints]) \
            if constraints is not None else None
        _SOLVERS[key] = (solver, fobj, fcon)
    solver, fobj, fcon = _SOLVERS[key]
    lbz = np.asarray(lbz, float)
    ubz = np.asarray(ubz, float)
    pargs = [] if params is None else [pvalue]
    best, zbest = -np.inf, None

    def feasible(zz):
        if fcon is None:
            return True
        return bool(np.all(np.array(fcon(zz, *pargs)).ravel() <= np.asarray(ubg, float).ravel() + FEAS_TOL))

    for z0 in np.atleast_2d(starts):
        z0 = np.clip(z0, lbz, ubz)
        if feasible(z0):
            val = float(fobj(z0, *pargs))
            if val > best:
                best, zbest = val, z0
        kw = dict(x0=z0, lbx=lbz, ubx=ubz)
        if constraints is not None:
            kw["ubg"] = ubg
            kw["lbg"] = -np.inf
        if params is not None:
            kw["p"] = pvalue
        sol = solver(**kw)
        zs = np.clip(np.array(sol["x"]).ravel(), lbz, ubz)
        if feasible(zs):
            val = float(fobj(zs, *pargs))
            if val > best:
                best, zbest = val, zs
    return best, zbest
