"""Validation of a certificate's claims on simulated trajectories.

A ``Certificate`` (made by ``ncskit.verification.certify``) claims, for its design,

- ultimate bounds ("radii"): ``||x(t-T) - xi_hat(t)|| <= r_observer``,
  ``||x(t+T) - x_p(t)|| <= r_prediction`` and ``||x(t) - x_d(t-T)|| <= r_tracking`` after some
  finite time;
- a Lyapunov decay ``dV/dt <= -alpha V + beta`` along trajectories on the certified set, for
  ``V = certificate.lyapunov(xi, ctrl_states)``.

For every radius r and error signal e(t) of one run ``check_radius`` reports

- ``entry_time``: the first sample time with e <= r (``None`` if e never gets there);
- ``stays_inside``: e <= r at every later sample (``exit_time`` is the first one that is not);
- ``ultimate_bound``: the empirical ultimate bound, max e(t) over the tail t >= t_ultimate
  (default: the second half of the run);
- ``conservatism``: certified over empirical, r / ultimate_bound (>= 1 when the claim holds);
- ``violated``: r is finite and the run either never entered the ball or left it again.
  An infinite radius is reported as vacuous, never as a pass.

``check_lyapunov`` compares V sample to sample with the exact solution of the comparison
equation over one period,

    V_{k+1} <= V_k exp(-alpha h) + (beta / alpha) (1 - exp(-alpha h)),

and also V(t) with the bound integrated from the first sample. Every sample that exceeds a bound
(beyond a relative rounding tolerance of 1e-9) is kept in ``violations`` as (time, size); the
summary counts them and names the first and the largest. Nothing is dropped or clipped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ncskit.verification.certificate import ERROR_RADII  # the certified radii a run can check

__all__ = ["RadiusCheck", "LyapunovCheck", "Validation", "check_radius", "check_lyapunov",
           "validate", "error_signals", "comparison_bound"]

REL_TOL = 1e-9


@dataclass(frozen=True)
class RadiusCheck:
    """One certified radius against one error signal (see the module docstring; made by ``check_radius``).

    Parameters
    ----------
    name : str
        The radius.
    radius : float
        Its certified value (may be inf).
    entry_time : float or None
        First time with e <= radius (None: never).
    stays_inside : bool
        e <= radius at every sample after the entry.
    exit_time : float or None
        First time after the entry with e > radius.
    ultimate_bound : float
        max e over the tail t >= t_ultimate.
    conservatism : float
        radius / ultimate_bound.
    max_excess : float
        The largest e - radius after the entry (or its distance when never entered).
    t_ultimate : float
        Start of the tail.

    Examples
    --------
    >>> check_radius("observer", [0.0, 1.0, 2.0], [1.0, 0.1, 0.05], 0.2).status
    'holds'
    """

    name: str
    radius: float
    entry_time: float | None
    stays_inside: bool
    exit_time: float | None
    ultimate_bound: float
    conservatism: float
    max_excess: float
    t_ultimate: float

    @property
    def certified(self) -> bool:
        """The radius is finite (an infinite one claims nothing)."""
        return math.isfinite(self.radius)

    @property
    def violated(self) -> bool:
        """A finite radius that the run never entered or left again."""
        return self.certified and (self.entry_time is None or not self.stays_inside)

    @property
    def status(self) -> str:
        """The verdict in words."""
        if not self.certified:
            return "vacuous (radius inf)"
        if self.entry_time is None:
            return "VIOLATED (never entered)"
        if not self.stays_inside:
            return f"VIOLATED (left at t = {self.exit_time:.4g} s)"
        if self.entry_time > self.t_ultimate:
            return (f"holds, but entered only at t = {self.entry_time:.4g} s, inside the ultimate window "
                    f"t >= {self.t_ultimate:.4g} s: run longer to judge")
        return "holds"

    def line(self) -> str:
        """One line with the figures and the verdict.

        Returns
        -------
        str
        """
        entry = "never" if self.entry_time is None else f"{self.entry_time:.4g} s"
        ratio = "n/a" if not self.certified else f"{self.conservatism:.4g}"
        return (f"{self.name:10s} radius {self.radius:.4g}, empirical ultimate bound {self.ultimate_bound:.4g} "
                f"(t >= {self.t_ultimate:.4g} s), conservatism ratio certified/empirical = {ratio}, "
                f"entry {entry}, stays inside: {'yes' if self.stays_inside else 'no'}: {self.status}")

    def to_dict(self) -> dict:
        """The fields and the verdict by name, for JSON.

        Returns
        -------
        dict
        """
        return {"name": self.name, "radius": self.radius, "entry_time": self.entry_time,
                "stays_inside": self.stays_inside, "exit_time": self.exit_time,
                "ultimate_bound": self.ultimate_bound, "conservatism": self.conservatism,
                "max_excess": self.max_excess, "t_ultimate": self.t_ultimate, "violated": self.violated,
                "status": self.status}


@dataclass(frozen=True)
class LyapunovCheck:
    """V(t) along one run against dV/dt <= -alpha V + beta (made by ``check_lyapunov``).

    Parameters
    ----------
    alpha, beta : float
        The certified decay rate and offset.
    t, V : arrays
        Sample times and V at them.
    bound : array
        The comparison solution from the first sample.
    step_violations, bound_violations : list of (float, float)
        (time, excess) of every sample over the per-sample bound and over ``bound``.
    applicable : bool
        False when the check could not be made (``reason`` says why).
    reason : str
        Why it is not applicable.

    Examples
    --------
    >>> check_lyapunov([0.0, 1.0], [1.0, 2.0], alpha=1.0, beta=0.0).violated
    True
    """

    alpha: float
    beta: float
    t: np.ndarray
    V: np.ndarray
    bound: np.ndarray  # comparison solution from the first sample
    step_violations: list = field(default_factory=list)  # (t_{k+1}, excess) of the per-sample test
    bound_violations: list = field(default_factory=list)  # (t, excess) of V(t) > bound(t)
    applicable: bool = True
    reason: str = ""

    @property
    def violated(self) -> bool:
        """Some sample exceeds a bound."""
        return bool(self.step_violations or self.bound_violations)

    def line(self) -> str:
        """One line: no violation, or how many, the first and the largest.

        Returns
        -------
        str
        """
        if not self.applicable:
            return f"lyapunov   not checked: {self.reason}"
        head = f"lyapunov   dV/dt <= -{self.alpha:.4g} V + {self.beta:.4g} over {self.t.size} samples: "
        if not self.violated:
            return head + "no violation"
        parts = []
        for name, viol in (("per-sample", self.step_violations), ("against V(0)-bound", self.bound_violations)):
            if viol:
                first = viol[0]
                worst = max(viol, key=lambda v: v[1])
                parts.append(f"{len(viol)} {name} violations (first at t = {first[0]:.4g} s by {first[1]:.3g}, "
                             f"largest at t = {worst[0]:.4g} s by {worst[1]:.3g})")
        return head + "VIOLATED: " + "; ".join(parts)

    def to_dict(self) -> dict:
        """The figures and the violations by name, for JSON.

        Returns
        -------
        dict
        """
        return {"alpha": self.alpha, "beta": self.beta, "applicable": self.applicable, "reason": self.reason,
                "violated": self.violated, "n_step_violations": len(self.step_violations),
                "n_bound_violations": len(self.bound_violations),
                "step_violations": [list(v) for v in self.step_violations],
                "bound_violations": [list(v) for v in self.bound_violations]}


@dataclass(frozen=True)
class Validation:
    """Every radius check and the Lyapunov check of one run against one certificate (made by ``validate``).

    Parameters
    ----------
    design_hash : str
        The run's design.
    certificate_passed : bool
        Whether the certificate passed all its checks.
    radii : dict
        Radius name -> RadiusCheck.
    lyapunov : LyapunovCheck or None
        The decay check.

    Examples
    --------
    >>> v = Validation("abc", True, {"observer": check_radius("observer", [0.0, 1.0], [0.5, 0.1], 0.2)}, None)
    >>> v.violated, len(v.lines())
    (False, 1)
    """

    design_hash: str
    certificate_passed: bool
    radii: dict  # name -> RadiusCheck
    lyapunov: LyapunovCheck | None

    @property
    def violated(self) -> bool:
        """Some radius or the Lyapunov decay is violated."""
        return any(r.violated for r in self.radii.values()) or bool(self.lyapunov and self.lyapunov.violated)

    def lines(self) -> list:
        """One line per radius, then the Lyapunov line.

        Returns
        -------
        list of str
        """
        out = [r.line() for r in self.radii.values()]
        if self.lyapunov is not None:
            out.append(self.lyapunov.line())
        return out

    def to_dict(self) -> dict:
        """Everything by name, for JSON.

        Returns
        -------
        dict
        """
        return {"design_hash": self.design_hash, "certificate_passed": self.certificate_passed,
                "violated": self.violated, "radii": {k: v.to_dict() for k, v in self.radii.items()},
                "lyapunov": None if self.lyapunov is None else self.lyapunov.to_dict()}


def check_radius(name: str, t, e, radius: float, t_ultimate: float | None = None) -> RadiusCheck:
    """Entry time, stays-inside flag, empirical ultimate bound and conservatism of one signal.

    Parameters
    ----------
    name : str
        The radius.
    t, e : 1-D arrays
        Sample times and error norms; NaN samples (undefined errors) are ignored, a non-finite
        error (a diverged run) counts as outside every ball.
    radius : float
        The certified radius (may be inf).
    t_ultimate : float, optional
        Start of the tail that defines the empirical ultimate bound (default: mid-run).

    Returns
    -------
    RadiusCheck

    Examples
    --------
    >>> check_radius("tracking", [0.0, 1.0, 2.0], [0.5, 0.1, 0.3], 0.2).exit_time
    2.0
    """
    t = np.asarray(t, float)
    e = np.asarray(e, float)
    keep = ~np.isnan(e)
    t, e = t[keep], e[keep]
    if t.size == 0:
        raise ValueError(f"radius {name!r}: no defined samples to check")
    e = np.where(np.isfinite(e), e, np.inf)
    t_ultimate = float(t[0] + (t[-1] - t[0]) / 2) if t_ultimate is None else float(t_ultimate)
    tail = t >= t_ultimate
    if not np.any(tail):
        raise ValueError(f"radius {name!r}: t_ultimate = {t_ultimate:g} is after the last sample {t[-1]:g}")
    ult = float(np.max(e[tail]))
    radius = float(radius)
    inside = e <= radius
    if np.any(inside):
        k0 = int(np.argmax(inside))
        entry = float(t[k0])
        after = inside[k0:]
        stays = bool(np.all(after))
        exit_time = None if stays else float(t[k0 + int(np.argmin(after))])
        excess = float(max(0.0, np.max(e[k0:]) - radius)) if math.isfinite(radius) else 0.0
    else:
        entry, stays, exit_time = None, False, None
        excess = float(np.min(e) - radius)
    if not math.isfinite(radius):
        ratio = math.inf
    elif ult == 0:
        ratio = math.inf
    else:
        ratio = radius / ult
    return RadiusCheck(name=name, radius=radius, entry_time=entry, stays_inside=stays, exit_time=exit_time,
                       ultimate_bound=ult, conservatism=ratio, max_excess=excess, t_ultimate=t_ultimate)


def comparison_bound(t, V0: float, alpha: float, beta: float) -> np.ndarray:
    """Solution of dW/dt = -alpha W + beta, W(t[0]) = V0 (the bound V(t) <= W(t)).

    Parameters
    ----------
    t : array_like
        Times (the first is the start).
    V0 : float
        W at the first time.
    alpha, beta : float
        Decay rate and offset.

    Returns
    -------
    numpy.ndarray
        W at the times.

    Examples
    --------
    >>> comparison_bound([0.0, 1.0], 2.0, 0.0, 0.5).tolist()
    [2.0, 2.5]
    """
    s = np.asarray(t, float) - float(np.asarray(t, float)[0])
    if alpha == 0:
        return V0 + beta * s
    decay = np.exp(-alpha * s)
    return V0 * decay + beta / alpha * (1 - decay)


def check_lyapunov(t, V, alpha: float, beta: float) -> LyapunovCheck:
    """V samples against dV/dt <= -alpha V + beta (per sample and from the first sample).

    Parameters
    ----------
    t : array_like
        Sample times.
    V : array_like
        V at them.
    alpha, beta : float
        The certified decay rate and offset.

    Returns
    -------
    LyapunovCheck

    Examples
    --------
    >>> check_lyapunov([0.0, 1.0], [1.0, 0.3], alpha=1.0, beta=0.0).violated
    False
    """
    t = np.asarray(t, float)
    V = np.asarray(V, float)
    if not (math.isfinite(alpha) and math.isfinite(beta)):
        return LyapunovCheck(alpha, beta, t, V, np.full_like(V, np.nan), applicable=False,
                             reason=f"alpha = {alpha}, beta = {beta} are not finite (the decay is not certified)")
    if V.size < 2:
        return LyapunovCheck(alpha, beta, t, V, V.copy(), applicable=False, reason="fewer than two samples")
    dt = np.diff(t)
    if alpha != 0:
        decay = np.exp(-alpha * dt)
        step_bound = V[:-1] * decay + beta / alpha * (1 - decay)
    else:
        step_bound = V[:-1] + beta * dt
    excess = V[1:] - step_bound
    tol = REL_TOL * np.maximum(1.0, np.abs(step_bound))
    bad = ~(excess <= tol)  # NaN (diverged) counts as a violation
    step_viol = [(float(tk), float(x)) for tk, x in zip(t[1:][bad], excess[bad])]
    bound = comparison_bound(t, float(V[0]), alpha, beta)
    gexcess = V - bound
    gbad = ~(gexcess <= REL_TOL * np.maximum(1.0, np.abs(bound)))
    bound_viol = [(float(tk), float(x)) for tk, x in zip(t[gbad], gexcess[gbad])]
    return LyapunovCheck(alpha, beta, t, V, bound, step_viol, bound_viol)


def error_signals(traj) -> dict:
    """The three certified error norms of a run.

    Parameters
    ----------
    traj : Trajectory

    Returns
    -------
    dict
        Radius name (``ERROR_RADII``) -> (N,) array, NaN where undefined.

    Examples
    --------
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.networked import simulate
    >>> sorted(error_signals(simulate(pendulum_design(), t_final=0.1)))
    ['observer', 'prediction', 'tracking']
    """
    return {"observer": traj.observer_error, "prediction": traj.prediction_error, "tracking": traj.tracking_norm}


def validate(traj, certificate, t_ultimate: float | None = None, check_hash: bool = True) -> Validation:
    """Check a run against every certified radius and the Lyapunov decay.

    Parameters
    ----------
    traj : Trajectory
        Run with ``return_states=True`` for the Lyapunov check, or a streamed run whose ``V`` is this
        certificate's ``lyapunov`` along it (without either the Lyapunov check is reported as not
        applicable, never silently skipped).
    certificate : Certificate
        Anything with ``design_hash``, ``passed``, ``radii``, ``alpha``, ``beta`` and ``lyapunov`` (as
        ``ncskit.verification.Certificate``).
    t_ultimate : float, optional
        Start of the tail for the empirical ultimate bounds.
    check_hash : bool
        Refuse (ValueError) a certificate for another design than the run's.

    Returns
    -------
    Validation

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.simulation.networked import simulate
    >>> d = pendulum_design()
    >>> cert = SimpleNamespace(design_hash=d.hash, passed=True, alpha=1.0, beta=1.0, lyapunov=None,
    ...                        radii={"observer": 1.0, "prediction": 1.0, "tracking": 1.0})
    >>> validate(simulate(d, t_final=0.2), cert).lyapunov.applicable
    False
    """
    if check_hash and certificate.design_hash != traj.design_hash:
        raise ValueError(f"validate: certificate is for design {certificate.design_hash[:12]}, the run is of design "
                         f"{traj.design_hash[:12]}")
    signals = error_signals(traj)
    if t_ultimate is None:  # the second half of the horizon [t_0, t_0 + N h)
        h = float(traj.t[1] - traj.t[0]) if traj.t.size > 1 else 0.0
        t_ultimate = float(traj.t[0] + traj.t.size * h / 2)
    radii = {}
    for name in ERROR_RADII:
        if name not in certificate.radii:
            raise ValueError(f"validate: certificate has no radius {name!r} (has {sorted(certificate.radii)})")
        radii[name] = check_radius(name, traj.t, signals[name], certificate.radii[name], t_ultimate)
    if traj.ctrl is None and traj.V is None:
        lyap = LyapunovCheck(float(certificate.alpha), float(certificate.beta), traj.t, np.zeros(0), np.zeros(0),
                             applicable=False, reason="the run has no controller states (simulate(..., "
                             "return_states=True))")
    else:
        m = traj.first_estimate
        if traj.ctrl is not None:
            V = np.asarray(certificate.lyapunov(traj.xi[m:], traj.ctrl[m:]), float)
        else:  # a streamed run: simulate(..., lyapunov=certificate.lyapunov) evaluated it chunk by chunk
            V = np.asarray(traj.V[m:], float)
        lyap = check_lyapunov(traj.t[m:], V, float(certificate.alpha), float(certificate.beta))
    return Validation(design_hash=traj.design_hash, certificate_passed=bool(certificate.passed), radii=radii,
                      lyapunov=lyap)
