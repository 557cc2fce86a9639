"""Figures drawn without pyplot: a `matplotlib.figure.Figure` of its own, so drawing one never
selects or changes the process's backend (a notebook's inline backend stays as it was), and
the caller decides whether to show it, save it or both."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure


def figure(rows: int = 1, cols: int = 1, *, figsize: tuple[float, float], **subplots) -> tuple[Figure, Any]:
    """A new figure and its axes, as `pyplot.subplots` gives them (one, or an array of them)."""
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(rows, cols, **subplots)


def save(fig: Figure, path: Path, dpi: int = 110) -> Path:
    """Write `fig` as PNG (Agg renders it, whatever backend is active) and return the path."""
    fig.savefig(path, dpi=dpi)
    return path
