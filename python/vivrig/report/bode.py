"""Bode diagrams equivalent to the paper's Figs. 3, 4, 5 and the δζ line of Fig. 7 (right)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vivrig.config import Rig
from vivrig.design import (
    Compensation,
    build_controller,
    closed_loop_freq,
    desired_freq,
    from_nondimensional,
    predict,
)
from vivrig.model.plant import VARIANT_LABELS, Variant, plant_freq
from vivrig.report.canvas import figure, save

COLORS = {"a": "tab:blue", "b": "tab:orange", "c": "tab:green", "d": "tab:red", "s": "black"}


def _bode(ax_mag, ax_ph, w, H, key, style="-"):
    ax_mag.semilogx(w, 20 * np.log10(np.abs(H)), style, color=COLORS[key], label=VARIANT_LABELS[key])
    ax_ph.semilogx(w, np.degrees(np.unwrap(np.angle(H))), style, color=COLORS[key])


def _finish(fig: Figure, ax_mag, ax_ph, title: str) -> Figure:
    ax_mag.set_ylabel("magnitude [dB]")
    ax_ph.set_ylabel("phase [deg]")
    ax_ph.set_xlabel("ω [rad/s]")
    for ax in (ax_mag, ax_ph):
        ax.grid(True, which="both", alpha=0.3)
    ax_mag.legend(fontsize=8)
    ax_mag.set_title(title)
    return fig


def fig3_plant(rig: Rig) -> Figure:
    """Fig. 3: plant F_fi/v_c (Eq. 24), variants a–d."""
    w = np.geomspace(1.0, 1e5, 1500)
    fig, (am, ap) = figure(2, 1, figsize=(7, 6), sharex=True)
    for v in Variant:
        _bode(am, ap, w, plant_freq(rig, v, w), v.value)
    return _finish(fig, am, ap, "Fig. 3: plant F_fi / v_c [N s/m]")


def _closed_loops(
    rig: Rig,
    m_star: float,
    zeta: float,
    omega_n: float,
    w: np.ndarray,
    title: str,
) -> Figure:
    st = from_nondimensional(rig, m_star, zeta, omega_n)
    ctrl = build_controller(rig, st, Compensation.none)
    fig, (am, ap) = figure(2, 1, figsize=(7, 6), sharex=True)
    for v in Variant:
        H = closed_loop_freq(rig, ctrl, w, variant=v, sampled=False, forcing="fluid")
        _bode(am, ap, w, H, v.value)
    _bode(am, ap, w, desired_freq(st, w), "s", "--")
    return _finish(fig, am, ap, title)


def fig4_closed_loop(rig: Rig) -> Figure:
    """Fig. 4: closed loop y/F_w (Eq. 22), m* = 4, ω_n = 5 rad/s, ζ = 0.05."""
    w = np.geomspace(0.5, 1e4, 1500)
    return _closed_loops(rig, 4, 0.05, 5, w, "Fig. 4: closed loop y / F_w [m/N]")


def fig5_detail(rig: Rig) -> Figure:
    """Fig. 5: detail of the closed loop below the natural frequency."""
    w = np.linspace(0.5, 5.0, 400)
    return _closed_loops(rig, 4, 0.05, 5, w, "Fig. 5: closed loop below ω_n")


def fig7_delta_zeta(rig: Rig) -> Figure:
    """Fig. 7 (right): predicted δζ against ω_mod for the paper's five systems, per compensation."""
    systems = [(5, 0.05), (5, 0.01), (5, 0.0), (3, 0.01), (7, 0.01)]
    w = np.linspace(2, 8, 49)
    fig, ax = figure(figsize=(7, 4.5))
    markers = {
        Compensation.none: "o",
        Compensation.lead: "s",
        Compensation.filter_cutoff: "^",
        Compensation.auto: "D",
    }
    colors = {
        Compensation.none: "tab:red",
        Compensation.lead: "tab:blue",
        Compensation.filter_cutoff: "tab:green",
        Compensation.auto: "black",
    }
    for comp in Compensation:
        for i, (wn, z) in enumerate(systems):
            ctrl = build_controller(rig, from_nondimensional(rig, 4, z, wn), comp)
            p = predict(rig, ctrl, w)
            ax.plot(
                p.omega_mod,
                p.delta_zeta,
                markers[comp],
                color=colors[comp],
                ms=3,
                alpha=0.7,
                label=f"{comp.value} (slope {p.slope * 1e3:.2f} ms/rad)" if i == 0 else None,
            )
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("ω_mod = ω_n (ω²/ω_n² − 1) [rad/s]")
    ax.set_ylabel("δζ = ζ_s − ζ_c")
    ax.set_title("Fig. 7 (right): predicted δζ, the paper's five systems, m* = 4")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def write_bode_figures(rig: Rig, out: Path) -> list[Path]:
    """Draw Figs. 3, 4, 5 and the predicted δζ of Fig. 7 for `rig` into `out`; returns the PNGs."""
    out.mkdir(parents=True, exist_ok=True)
    figs = {
        "fig3_plant.png": fig3_plant(rig),
        "fig4_closed_loop.png": fig4_closed_loop(rig),
        "fig5_detail.png": fig5_detail(rig),
        "fig7_delta_zeta.png": fig7_delta_zeta(rig),
    }
    return [save(fig, out / name, dpi=120) for name, fig in figs.items()]
