"""Name -> plant builder, so that a design file can say ``[plant] name = "pendulum"``."""
from __future__ import annotations

from typing import Callable

from .plant import Box, Plant

__all__ = ["register_plant", "build_plant", "registered_plants"]

# builder(params) -> dict(f=..., g=..., g_d=..., g_sign=..., g0=...)
_BUILDERS: dict[str, tuple[Callable[[dict], dict], dict]] = {}


def register_plant(name: str, defaults: dict | None = None):
    """Decorator registering ``builder(params) -> dict(f, g, g_d, g_sign, g0)`` under ``name``.

    Parameters
    ----------
    name : str
        The value of ``plant.name`` in a design.
    defaults : dict, optional
        Every parameter the builder reads, with its default; a design may override any of them.

    Returns
    -------
    callable
        The decorator (it returns the builder unchanged).

    Examples
    --------
    >>> import casadi as ca
    >>> @register_plant("damped", defaults={"c": 0.5})
    ... def damped(p):
    ...     return dict(f=lambda x: -p["c"] * x[1] - ca.sin(x[0]), g=lambda x: 1 + 0 * x[0],
    ...                 g_d=lambda x: 1.0 + 0 * x[0], g_sign=1, g0=1.0)
    >>> "damped" in registered_plants()
    True
    """

    def wrap(builder):
        _BUILDERS[name] = (builder, dict(defaults or {}))
        return builder

    return wrap


def registered_plants() -> list[str]:
    """The registered plant names, sorted.

    Returns
    -------
    list of str

    Examples
    --------
    >>> "pendulum" in registered_plants()
    True
    """
    return sorted(_BUILDERS)


def build_plant(name: str, params: dict, u_max: float, b_d: float, omega_lo, omega_hi) -> Plant:
    """Instantiate a registered plant; unknown parameters or names raise ``ValueError``.

    Parameters
    ----------
    name : str
        A registered plant.
    params : dict
        Physical parameters (missing ones take the registered defaults).
    u_max : float
        Actuator saturation.
    b_d : float
        Disturbance bound.
    omega_lo, omega_hi : sequence of float
        The region Omega (its length is the plant order).

    Returns
    -------
    Plant

    Examples
    --------
    >>> build_plant("pendulum", {}, 15.0, 0.1, [-0.6, -1.5], [0.6, 1.5]).params["m_c"]
    1.0
    """
    if name not in _BUILDERS:
        raise ValueError(f"plant.name = {name!r}: not a registered plant; known: {registered_plants()!r}")
    builder, defaults = _BUILDERS[name]
    unknown = set(params) - set(defaults)
    if unknown:
        raise ValueError(f"plant.params: unknown parameter(s) {sorted(unknown)!r} for plant {name!r}; known: {sorted(defaults)!r}")
    full = {**defaults, **params}
    parts = builder(full)
    return Plant(name=name, n=len(omega_lo), omega=Box(tuple(omega_lo), tuple(omega_hi)), u_max=u_max, b_d=b_d,
                 params=full, **parts)
