"""Matplotlib figures of simulated runs (PNG and PDF)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ncskit.verification.certificate import ERROR_RADII  # noqa: E402

__all__ = ["plot_comparison", "plot_run", "plot_mc_envelope", "decimated"]

PLOT_POINTS = 20_000
"""Points drawn per line at most: a longer line is drawn as its min/max envelope (``decimated``)."""


def decimated(t, y, points: int = PLOT_POINTS):
    """``(t, y)`` with at most ``points`` points: each of ``points / 2`` bins of samples is drawn as its
    minimum and its maximum, so that no peak disappears from the figure (a streamed run of 10^6 samples
    would otherwise hold every point in matplotlib's memory, in every figure format).

    Parameters
    ----------
    t, y : (N,) array_like
        The line's abscissae and ordinates (NaN stays NaN where a whole bin is undefined).
    points : int
        The most points returned (>= 2).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)

    Examples
    --------
    >>> t = np.arange(10.0)
    >>> decimated(t, t**2, points=4)[1].tolist()
    [0.0, 16.0, 25.0, 81.0]
    >>> decimated(t, t, points=100)[0].size
    10
    """
    t, y = np.asarray(t), np.asarray(y)
    N = t.size
    if N <= points:
        return t, y
    bins = max(1, points // 2)
    edges = np.linspace(0, N, bins + 1).astype(int)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins that are all NaN (undefined errors)
        low = np.array([np.nanmin(y[a:b]) for a, b in zip(edges[:-1], edges[1:])])
        high = np.array([np.nanmax(y[a:b]) for a, b in zip(edges[:-1], edges[1:])])
    tt = np.column_stack([t[edges[:-1]], t[edges[1:] - 1]]).ravel()
    return tt, np.column_stack([low, high]).ravel()


def _line(ax, t, y, *args, log=False, **kwargs):
    """``ax.plot`` (``semilogy`` with ``log``) of the decimated line."""
    return (ax.semilogy if log else ax.plot)(*decimated(t, y), *args, **kwargs)


def plot_comparison(trajectories: dict, out, stem: str = "demo", formats=("png",)) -> list:
    """Output vs y_d(t-T), tracking error, observer error and u for several runs of one scenario.

    Parameters
    ----------
    trajectories : dict
        Label -> Trajectory.
    out : OutputDir
        Where to write (``ncskit.export.OutputDir``: refuses files it did not write).
    stem : str
        File name stem.
    formats : sequence of str
        One file per format (``"png"``, ``"pdf"``).

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    >>> import tempfile
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.export import OutputDir
    >>> from ncskit.simulation.networked import simulate
    >>> out = OutputDir(tempfile.mkdtemp())
    >>> [p.name for p in plot_comparison({"NN": simulate(pendulum_design(), t_final=0.2)}, out)]
    ['demo.png']
    """
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    first = next(iter(trajectories.values()))
    _line(axes[0], first.t, first.x_delayed_ref[:, 0], "k--", lw=1.2, label="$y_d(t-T)$")
    for label, tr in trajectories.items():
        _line(axes[0], tr.t, np.clip(tr.x[:, 0], -2, 2), lw=0.9, label=label)
        _line(axes[1], tr.t, np.abs(tr.tracking_error) + 1e-12, log=True, lw=0.8, label=label)
        _line(axes[2], tr.t, tr.observer_error + 1e-12, log=True, lw=0.8, label=label)
        _line(axes[3], tr.t, tr.u, lw=0.6, label=label)
    axes[0].set_ylabel("y (clipped to ±2)")
    axes[1].set_ylabel("|y - y_d(t-T)|")
    axes[2].set_ylabel("observer error")
    axes[3].set_ylabel("u")
    axes[3].set_xlabel("t [s]")
    axes[0].legend(fontsize=8, ncol=3)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(fig, out, stem, formats)


def write_output(out, name: str, writer) -> Path:
    """Write the file ``name`` of ``out`` with ``writer(path)``: through ``out.write_with`` (an ``OutputDir``
    writes a temporary file, renames it and only then records it), else at ``out.claim(name)``.

    Parameters
    ----------
    out : OutputDir or object with ``claim(name)``
    name : str
    writer : callable
        Writes the whole file at the path it is given.

    Returns
    -------
    Path

    Examples
    --------
    >>> import tempfile
    >>> from ncskit.export import OutputDir
    >>> write_output(OutputDir(tempfile.mkdtemp()), "a.txt", lambda p: p.write_text("a")).name
    'a.txt'
    """
    if hasattr(out, "write_with"):
        return out.write_with(name, writer)
    path = out.claim(name)
    writer(path)
    return path


def _save(fig, out, stem, formats):
    written = []
    for fmt in formats:
        written.append(write_output(out, f"{stem}.{fmt}", lambda p, fmt=fmt: fig.savefig(p, dpi=120, format=fmt)))
    plt.close(fig)
    return written


def plot_run(traj, out, stem: str = "run", validation=None, formats=("png", "pdf")) -> list:
    """One run: y vs y_d(t-T), observer error (and its certified radius), ||W||, u, V(t) vs its bound.

    Parameters
    ----------
    traj : Trajectory
    out : OutputDir
        Where to write.
    stem : str
        File name stem; one file per format.
    validation : Validation, optional
        Adds the certified radii and the Lyapunov panel (V(t) against the comparison bound,
        violations marked in red).
    formats : sequence of str
        The formats written.

    Returns
    -------
    list of Path

    Examples
    --------
    >>> import tempfile
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.export import OutputDir
    >>> from ncskit.simulation.networked import simulate
    >>> written = plot_run(simulate(pendulum_design(), t_final=0.2), OutputDir(tempfile.mkdtemp()))
    >>> sorted(p.suffix for p in written)
    ['.pdf', '.png']
    """
    fig, axes = plt.subplots(5, 1, figsize=(9, 12), sharex=True)
    _line(axes[0], traj.t, traj.x_delayed_ref[:, 0], "k--", lw=1.2, label="$y_d(t-T)$")
    _line(axes[0], traj.t, np.clip(traj.x[:, 0], -2, 2), lw=0.9, label="y")
    axes[0].set_ylabel("y (clipped to ±2)")
    axes[0].legend(fontsize=8)
    _line(axes[1], traj.t, traj.observer_error + 1e-12, log=True, lw=0.8, label=r"$\|x(t-T)-\hat\xi(t)\|$")
    _line(axes[1], traj.t, traj.tracking_norm + 1e-12, log=True, lw=0.8, label=r"$\|x(t)-x_d(t-T)\|$")
    if validation is not None:
        for name, style in (("observer", "C0"), ("tracking", "C1")):
            r = validation.radii[name].radius
            if np.isfinite(r):
                axes[1].axhline(r, color=style, ls=":", lw=1.2, label=f"certified {name} radius")
                axes[1].set_ylim(top=max(axes[1].get_ylim()[1], 2 * r))
    axes[1].set_ylabel("errors")
    axes[1].legend(fontsize=7)
    _line(axes[2], traj.t, traj.W_norm, lw=0.9)
    axes[2].set_ylabel(r"$\|\hat W\|$")
    _line(axes[3], traj.t, traj.u, lw=0.6, label="u (controller)")
    _line(axes[3], traj.t, traj.u_applied, lw=0.6, alpha=0.7, label="u(t-T) (applied)")
    axes[3].set_ylabel("u")
    axes[3].legend(fontsize=8)
    lyap = None if validation is None else validation.lyapunov
    if lyap is not None and lyap.V.size:
        _line(axes[4], lyap.t, np.maximum(lyap.V, 1e-16), log=True, lw=0.9, label="V(t)")
        if lyap.applicable:
            _line(axes[4], lyap.t, np.maximum(lyap.bound, 1e-16), "k--", log=True, lw=1.0,
                             label=r"bound: $\dot W=-\alpha W+\beta$, $W(t_0)=V(t_0)$")
        else:
            axes[4].set_title(f"no certified bound: {lyap.reason}", fontsize=8)
        if lyap.step_violations:
            tv = np.array([v[0] for v in lyap.step_violations])
            idx = np.clip(np.searchsorted(lyap.t, tv), 0, lyap.t.size - 1)
            axes[4].plot(tv, np.maximum(lyap.V[idx], 1e-16), "r.", ms=2,
                         label=f"{len(lyap.step_violations)} per-sample violations")
        axes[4].legend(fontsize=7)
    else:
        reason = "no certificate" if lyap is None else lyap.reason
        axes[4].text(0.5, 0.5, f"V(t) not available: {reason}", ha="center", va="center",
                     transform=axes[4].transAxes, fontsize=8)
    axes[4].set_ylabel("V(t)")
    axes[4].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(fig, out, stem, formats)


def plot_mc_envelope(mc, out, radii=None, stem: str = "mc_envelope", formats=("png", "pdf")) -> list:
    """Monte Carlo envelopes (max and median over runs) of the three errors against the certified tube.

    Parameters
    ----------
    mc : MonteCarloResult
    out : OutputDir
        Where to write.
    radii : dict, optional
        Observer/prediction/tracking -> the certified radius (the tube half-width in error
        coordinates); inf or missing radii are not drawn.
    stem : str
        File name stem.
    formats : sequence of str
        The formats written.

    Returns
    -------
    list of Path

    Examples
    --------
    >>> import tempfile
    >>> from ncskit.design import pendulum_design
    >>> from ncskit.export import OutputDir
    >>> from ncskit.simulation.monte_carlo import monte_carlo
    >>> mc = monte_carlo(pendulum_design(), 2, t_final=0.2, backend="vm", progress=False)
    >>> len(plot_mc_envelope(mc, OutputDir(tempfile.mkdtemp()), {"tracking": 0.4}))
    2
    """
    fig, axes = plt.subplots(len(ERROR_RADII), 1, figsize=(9, 9), sharex=True)
    for ax, name in zip(axes, ERROR_RADII):
        env = mc.envelopes[name]
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN windows (undefined errors)
            med = np.nanmedian(env, axis=0)
        pos = med[np.isfinite(med) & (med > 0)]
        floor = max(1e-12, 0.3 * float(np.min(pos))) if pos.size else 1e-12
        top = np.clip(mc.envelope(name), floor, 1e6)
        ax.fill_between(mc.t, floor, top, where=np.isfinite(top), alpha=0.3, label=f"max over {mc.runs} runs")
        ax.semilogy(mc.t, np.clip(med, floor, 1e6), lw=0.9, label="median")
        ax.set_ylim(bottom=floor)
        r = None if radii is None else radii.get(name)
        if r is not None and np.isfinite(r):
            ax.axhline(r, color="r", ls="--", lw=1.2, label=f"certified radius {r:.3g}")
        ax.set_ylabel(f"{name} error")
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return _save(fig, out, stem, formats)


def plot_synthesis(result, out, stem: str = "synthesis", formats=("png", "pdf")) -> list:
    """The candidates of a ``synthesize`` search: simulated tracking error against the certified tracking radius.

    Certified candidates are dots coloured by the controller step's instructions, the Pareto front is joined,
    the chosen design is a star; candidates that fail a check have no simulated error and are counted in the
    title.

    Parameters
    ----------
    result : Synthesis
    out : OutputDir
        Where to write.
    stem : str
        File name stem.
    formats : sequence of str
        The formats written.

    Returns
    -------
    list of Path

    Examples
    --------
    >>> import tempfile
    >>> from ncskit.export import OutputDir
    >>> from ncskit.simulation.synthesis import Candidate, Synthesis
    >>> c = Candidate(0, {}, True, (), -0.5, 0.3, 0.004, 7000)
    >>> len(plot_synthesis(Synthesis("tracking", (c,), (c,), c, None, None, 0, 1.0), OutputDir(tempfile.mkdtemp())))
    2
    """
    certified = [c for c in result.candidates if c.certified]
    fig, ax = plt.subplots(figsize=(7, 5))
    if certified:
        dots = ax.scatter([c.tracking_radius for c in certified], [c.tracking_error for c in certified],
                          c=[c.instructions for c in certified], s=18, cmap="viridis", label="certified")
        fig.colorbar(dots, ax=ax, label="controller step instructions")
    front = sorted(result.front, key=lambda c: c.tracking_radius)
    if front:
        ax.plot([c.tracking_radius for c in front], [c.tracking_error for c in front], "k-", lw=1,
                label="Pareto front")
    if result.best is not None:
        ax.plot([result.best.tracking_radius], [result.best.tracking_error], "r*", ms=14, label="chosen")
    ax.set_xlabel("certified tracking radius")
    ax.set_ylabel("simulated steady-state max |y - y_d|")
    ax.set_title(f"synthesize ({result.objective}): {len(certified)} certified of {len(result.candidates)} "
                 "candidates")
    ax.grid(True, alpha=0.3)
    if certified:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out, stem, formats)
