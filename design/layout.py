"""The one state layout of the controller and of the whole loop, documented once.

Controller state (``ControllerLayout``), in this order:

============  =====================  ==================================================
name          length                 meaning at the start of step k
============  =====================  ==================================================
``xi_hat``    n                      observer estimate of xi(t_k) = x(t_k - T)
``zeta``      (n-1) p                filter states of N(s)^-1 [psi]; column j (length
                                     n-1, column-major) belongs to regressor entry j
``W``         p                      NN weights W_hat
``ubuf``      2m                     past controls [u_{k-1}, u_{k-2}, ..., u_{k-2m}]
``zbuf``      (2m+1) n (Smith only)  delay-free model states [z_k, z_{k-1}, ..., z_{k-2m}]
============  =====================  ==================================================

Loop state (``LoopLayout``): ``x`` (plant, n), ``ctrl`` (the controller state above),
``yline`` (m, sensor-to-controller line [y_{k-1}, ..., y_{k-m}]) and ``uline`` (m,
controller-to-actuator line [u_{k-1}, ..., u_{k-m}]).

Diagnostics of one loop step (``DIAG_FIELDS``): what ``loop_step`` reports besides the state.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Layout", "ControllerLayout", "LoopLayout", "diag_layout", "aux_layout"]


@dataclass(frozen=True)
class Layout:
    """Named, contiguous slices of one flat vector."""

    names: tuple[str, ...]
    sizes: tuple[int, ...]

    @property
    def size(self) -> int:
        return int(sum(self.sizes))

    def slice(self, name: str) -> slice:
        if name not in self.names:
            raise KeyError(f"layout has no field {name!r}; fields: {self.names!r}")
        i = self.names.index(name)
        start = int(sum(self.sizes[:i]))
        return slice(start, start + self.sizes[i])

    def get(self, vec, name: str):
        """Field ``name`` of a vector (numpy: last axis; CasADi: rows)."""
        sl = self.slice(name)
        if isinstance(vec, np.ndarray):
            return vec[..., sl]
        return vec[sl.start:sl.stop]

    def unpack(self, vec) -> dict:
        return {name: self.get(vec, name) for name in self.names}

    def pack(self, **values) -> np.ndarray:
        missing = set(self.names) - set(values)
        if missing:
            raise ValueError(f"pack: missing field(s) {sorted(missing)!r}")
        parts = []
        for name, size in zip(self.names, self.sizes):
            v = np.ravel(np.asarray(values[name], dtype=float))
            if v.size != size:
                raise ValueError(f"pack: field {name!r} needs {size} values, got {v.size}")
            parts.append(v)
        return np.concatenate(parts) if parts else np.zeros(0)


def ControllerLayout(n: int, p: int, m: int, smith: bool) -> Layout:
    names = ["xi_hat", "zeta", "W", "ubuf"]
    sizes = [n, (n - 1) * p, p, 2 * m]
    if smith:
        names.append("zbuf")
        sizes.append((2 * m + 1) * n)
    return Layout(tuple(names), tuple(sizes))


def LoopLayout(n: int, controller: Layout, m: int) -> Layout:
    return Layout(("x", "ctrl", "yline", "uline"), (n, controller.size, m, m))


def aux_layout(n: int) -> Layout:
    """Extra output of ``controller_step``: prediction, innovation and the control law's pieces."""
    return Layout(("x_p", "y_tilde", "u_raw", "g_hat", "f_hat", "s"), (n, 1, 1, 1, 1, 1))


def diag_layout(n: int) -> Layout:
    """Second output of ``loop_step``, one column per step (state before the step)."""
    return Layout(
        ("u", "u_applied", "y_m", "x", "xi_hat", "x_p", "y_tilde", "u_raw", "g_hat", "s", "W_norm"),
        (1, 1, 1, n, n, n, 1, 1, 1, 1, 1),
    )
