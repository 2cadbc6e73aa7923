"""Time signals of a scenario: the disturbance profiles, and the sine every sinusoidal signal uses.

A ``Disturbance`` gives d at the sample times (held over each period h by the zero-order hold). Every
random choice is drawn from a ``numpy`` generator seeded by the caller, so a profile reproduces its
samples exactly.

Profiles (``Disturbance.kind``):

- ``sine``: ``d(t) = a sin(omega t + phase)``;
- ``step``: ``d(t) = a`` for ``t >= t_step``, else 0;
- ``random``: bounded band-limited random, a random-phase multisine
  ``d(t) = sum_i a_i sin(omega_i t + phi_i)`` with ``omega_i`` uniform in ``(0, omega_c]``,
  ``a_i >= 0`` and ``sum_i a_i = a``, so ``|d(t)| <= a`` holds for every t (not only in
  probability) and the spectrum is exactly limited to ``omega_c``;
- ``none``: d = 0.

``sine(x, libm=True)`` evaluates the C library's sin (``math.sin``) element by element instead of
numpy's vectorised one, which may differ in the last bit: the exported C code uses the C library, so
inputs computed that way reproduce it bit for bit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Disturbance", "DISTURBANCE_KINDS", "sine"]

DISTURBANCE_KINDS = ("sine", "step", "random", "none")

_LIBM_SIN = np.vectorize(math.sin, otypes=[float])


def sine(x, libm: bool = False) -> np.ndarray:
    """sin(x) element by element.

    Parameters
    ----------
    x : array_like
        Arguments in radians.
    libm : bool
        Use the C library's sin (``math.sin``, as compiled C code does) instead of ``numpy.sin``.

    Returns
    -------
    numpy.ndarray
        sin(x), the shape of x.

    Examples
    --------
    >>> float(sine(np.pi / 2, libm=True))
    1.0
    """
    x = np.asarray(x, dtype=float)
    return _LIBM_SIN(x) if libm else np.sin(x)


@dataclass(frozen=True)
class Disturbance:
    """A disturbance profile (see the module docstring); ``samples(t, seed)`` gives d at the sample times.

    Parameters
    ----------
    kind : {"sine", "step", "random", "none"}
        The profile.
    amplitude : float
        ``a >= 0``; ``max |d| <= a`` for every kind.
    omega : float
        Angular frequency of ``sine``; cut-off ``omega_c`` of ``random``.
    phase : float
        Phase of ``sine``.
    t_step : float
        Switch-on time of ``step``.
    components : int
        Number of sinusoids in ``random``.

    Examples
    --------
    >>> Disturbance("sine", 0.1, 2.0).samples([0.0, np.pi / 4]).round(12).tolist()
    [0.0, 0.1]
    """

    kind: str = "sine"
    amplitude: float = 0.0
    omega: float = 1.0
    phase: float = 0.0
    t_step: float = 0.0
    components: int = 16

    def __post_init__(self):
        if self.kind not in DISTURBANCE_KINDS:
            raise ValueError(f"disturbance kind = {self.kind!r}: must be one of {DISTURBANCE_KINDS}")
        for name in ("amplitude", "omega", "phase", "t_step"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"disturbance {name} = {v!r}: must be finite")
        if self.amplitude < 0:
            raise ValueError(f"disturbance amplitude = {self.amplitude!r}: must be >= 0")
        if self.kind == "random" and (self.omega <= 0 or self.components < 1):
            raise ValueError(f"random disturbance: need omega (cut-off) > 0 and components >= 1, got "
                             f"omega = {self.omega!r}, components = {self.components!r}")

    def samples(self, t, seed: int = 0, libm: bool = False) -> np.ndarray:
        """d at the times ``t``, reproducible from ``seed``.

        Parameters
        ----------
        t : array_like
            Sample times (1-D).
        seed : int
            Seed of the random draws (``random`` only).
        libm : bool
            Evaluate the sines with the C library's sin (see ``sine``).

        Returns
        -------
        numpy.ndarray
            The samples, the shape of ``t``.

        Examples
        --------
        >>> Disturbance("step", 0.5, t_step=1.0).samples([0.0, 1.0, 2.0]).tolist()
        [0.0, 0.5, 0.5]
        """
        t = np.asarray(t, dtype=float)
        a = self.amplitude
        if self.kind == "none" or a == 0:
            return np.zeros_like(t)
        if self.kind == "sine":
            return a * sine(self.omega * t + self.phase, libm)
        if self.kind == "step":
            return np.where(t >= self.t_step, a, 0.0)
        rng = np.random.default_rng(seed)
        k = self.components
        omegas = rng.uniform(0.0, self.omega, k)
        omegas[omegas == 0] = self.omega  # uniform on (0, omega_c]
        weights = rng.uniform(0.0, 1.0, k)
        amps = a * weights / weights.sum()
        phases = rng.uniform(0.0, 2 * np.pi, k)
        return (amps[:, None] * sine(omegas[:, None] * t[None, :] + phases[:, None], libm)).sum(axis=0)

    def to_dict(self) -> dict:
        """The profile's parameters by name (``Disturbance(**d.to_dict())`` rebuilds it).

        Returns
        -------
        dict

        Examples
        --------
        >>> Disturbance("none").to_dict()["kind"]
        'none'
        """
        return {"kind": self.kind, "amplitude": self.amplitude, "omega": self.omega, "phase": self.phase,
                "t_step": self.t_step, "components": self.components}
