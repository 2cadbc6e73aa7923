"""Matplotlib figures of simulated runs (PNG and PDF)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["plot_comparison"]


def plot_comparison(trajectories: dict, out, stem: str = "demo", formats=("png",)) -> list:
    """Output vs y_d(t-T), tracking error, observer error and u for several runs of one scenario.

    ``trajectories`` maps a label to a ``Trajectory``; ``out`` is an ``OutputDir``.
    """
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    first = next(iter(trajectories.values()))
    axes[0].plot(first.t, first.x_delayed_ref[:, 0], "k--", lw=1.2, label="$y_d(t-T)$")
    for label, tr in trajectories.items():
        axes[0].plot(tr.t, np.clip(tr.x[:, 0], -2, 2), lw=0.9, label=label)
        axes[1].semilogy(tr.t, np.abs(tr.tracking_error) + 1e-12, lw=0.8, label=label)
        axes[2].semilogy(tr.t, tr.observer_error + 1e-12, lw=0.8, label=label)
        axes[3].plot(tr.t, tr.u, lw=0.6, label=label)
    axes[0].set_ylabel("y (clipped to ±2)")
    axes[1].set_ylabel("|y - y_d(t-T)|")
    axes[2].set_ylabel("observer error")
    axes[3].set_ylabel("u")
    axes[3].set_xlabel("t [s]")
    axes[0].legend(fontsize=8, ncol=3)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    written = []
    for fmt in formats:
        path = out.claim(f"{stem}.{fmt}")
        fig.savefig(path, dpi=120)
        written.append(path)
    plt.close(fig)
    return written
