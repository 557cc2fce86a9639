"""The figures a notebook asks a run or an analysis for (`RunData.plot`, `Analysis.plot`,
`Analysis.plot_cycles`, `Decay.plot`): matplotlib Figures of their own (`vivrig.report.canvas`),
so drawing one leaves the notebook's backend alone; each axis says its quantity and unit."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from vivrig.report.canvas import figure

# what a quantity of the per-cycle table is called on an axis
LABELS = {"A_D": "A/D", "phi_deg": "φ", "omega": "ω", "V_rm": "V_rm", "C_lv": "C_lv", "C_la": "C_la"}


def _label(key: str, unit: str) -> str:
    name = LABELS.get(key, key)
    return f"{name} [{unit}]" if unit and unit not in ("-", "–") else name


def run_figure(channels: Mapping[str, np.ndarray], units: Mapping[str, str], names: Sequence[str],
               title: str) -> Figure:  # fmt: skip
    """Channels `names` of a run against its time, one axis each, sharing t [s]."""
    t = channels["channels/t"]
    fig, axes = figure(len(names), 1, figsize=(8, 1.9 * len(names) + 0.6), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names, strict=True):
        key = name if "/" in name else f"channels/{name}"
        ax.plot(t, channels[key], lw=0.8)
        ax.set_ylabel(_label(name, units.get(key, "")))
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title)
    return fig


def coefficients_figure(cycles: Mapping[str, np.ndarray], summary: Mapping[str, tuple[float, float]],
                        units: Mapping[str, str], keys: Sequence[str], title: str) -> Figure:  # fmt: skip
    """Per-cycle quantities `keys` against each cycle's middle time, with the steady mean and
    ± one standard deviation the summary gives."""
    t = (np.asarray(cycles["t_start"]) + np.asarray(cycles["t_end"])) / 2
    fig, axes = figure(len(keys), 1, figsize=(8, 1.8 * len(keys) + 0.6), sharex=True, squeeze=False)
    for ax, k in zip(axes[:, 0], keys, strict=True):
        ax.plot(t, cycles[k], "o-", ms=3, lw=0.6, label="per cycle")
        if k in summary:
            m, sd = summary[k]
            ax.axhline(m, color="k", lw=0.8, label=f"mean {m:.4g}")
            ax.axhspan(m - sd, m + sd, color="gray", alpha=0.2, label=f"± std {sd:.3g}")
        ax.set_ylabel(_label(k, units.get(k, "")))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("cycle's middle time [s]")
    fig.suptitle(title)
    return fig


def cycles_map_figure(cycles: Mapping[str, np.ndarray], units: Mapping[str, str], title: str) -> Figure:
    """Each steady cycle in the plane of Fig. 15, C_lv against A/D, and C_la against A/D,
    coloured by time: where a run's cycles sit beside the energy balance's zero (C_lv = 0)."""
    t = (np.asarray(cycles["t_start"]) + np.asarray(cycles["t_end"])) / 2
    fig, (a1, a2) = figure(1, 2, figsize=(10, 4))
    for ax, k in ((a1, "C_lv"), (a2, "C_la")):
        dots = ax.scatter(cycles["A_D"], cycles[k], c=t, s=14, cmap="viridis")
        ax.set_xlabel("A/D")
        ax.set_ylabel(_label(k, units.get(k, "")))
        ax.grid(True, alpha=0.3)
    a1.axhline(0.0, color="k", lw=0.6)
    fig.colorbar(dots, ax=a2, label="cycle's middle time [s]")
    fig.suptitle(title)
    return fig


def decay_figure(t: np.ndarray, y: np.ndarray, amplitude: np.ndarray, omega: np.ndarray, peaks_t: np.ndarray,
                 peaks: np.ndarray, zeta: float, title: str) -> Figure:  # fmt: skip
    """A pluck: the decay with the peaks the decrement used, and the backbone ω against A."""
    fig, (a1, a2) = figure(1, 2, figsize=(11, 4))
    a1.plot(t, y, lw=0.7, label="y")
    a1.plot(peaks_t, peaks, "o", ms=4, color="tab:red", label=f"peaks: ζ = {zeta:.4g}")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("y [m]")
    a1.legend(fontsize=8)
    a2.plot(amplitude, omega, "o-", ms=3, lw=0.6)
    a2.set_xlabel("amplitude A [m]")
    a2.set_ylabel("ω [rad/s]")
    a2.set_title("backbone: each cycle's frequency against its amplitude", fontsize=9)
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    return fig
