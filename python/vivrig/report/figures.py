"""Figures equivalent to the paper's Figs. 6–15, drawn from a demo folder's results JSON.
Where the paper states a value, it is drawn beside ours as a black star (`vivrig.paper_values`),
at the place the paper's text puts it, with a bar over the range of that place.
Free-vibration series are points (with their per-cycle standard deviation) and one fitted curve
per ζ_s (`vivrig.report.curves`), never lines joining runs in V_rm order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vivrig import paper_values
from vivrig.design.fidelity import omega_mod
from vivrig.report.canvas import figure, save
from vivrig.report.curves import fitted_path

PAPER_STYLE = {"marker": "*", "color": "black", "markersize": 13, "linestyle": "none", "label": "paper"}
# the results' keys as a reader reads them on an axis
AXIS_LABELS = {"C_l": "C_l", "phi_deg": "φ [deg]", "C_lv": "C_lv", "C_la": "C_la"}
ZETA_COLORS = {0.01: "tab:blue", 0.02: "tab:orange", 0.05: "tab:green", 0.018: "tab:purple"}


def _label(ax, xlabel: str, ylabel: str, title: str, legend: int = 8) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=legend)
    ax.grid(True, alpha=0.3)
    ax.set_title(title)


def fig6_bode(points: list[dict]) -> Figure:
    """Fig. 6: magnitude and phase of the achieved response for ω_n = 5, ζ_c = 0.01, against the
    desired second-order system."""
    ps = [p for p in points if p["omega_n"] == 5.0 and p["zeta_c"] == 0.01]
    w = np.linspace(1.5, 8.5, 300)
    r = w / 5.0
    desired = 1.0 / (1 - r**2 + 2j * 0.01 * r)
    fig, (a1, a2) = figure(2, 1, figsize=(6, 5.5), sharex=True)
    a1.semilogy(w, np.abs(desired), "k-", lw=0.8, label="desired")
    a2.plot(w, np.degrees(np.angle(desired)), "k-", lw=0.8)
    if ps:
        wo = np.array([p["omega"] for p in ps])
        ro = wo / 5.0
        mag = np.array([p["magnitude_ratio"] for p in ps]) / np.abs(1 - ro**2 + 2j * 0.01 * ro)
        a1.semilogy(wo, mag, "o", color="tab:red", label="twin")
        # motion lags the force by φ; drawn on the model's branch, (−360°, 0°], so that a lag
        # just past 180° reads −181°, not +179°
        lag = -np.array([p["phase_deg"] for p in ps])
        a2.plot(wo, np.where(lag > 0.0, lag - 360.0, lag), "o", color="tab:red")
    a1.set_ylabel("|y/y_static|")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("ω [rad/s]")
    a1.legend()
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.suptitle("Fig. 6: frequency response, ω_n = 5 rad/s, ζ_c = 0.01")
    return fig


def fig7_freqresp(results: dict) -> Figure:
    """Fig. 7: ζ_s against ω (left) and δζ against ω_mod (right), the paper's controller and auto."""
    fig, (a1, a2) = figure(1, 2, figsize=(11, 4.2))
    for comp, mk in (("none", "o"), ("auto", "s")):
        pts = results[comp]["points"]
        for wn, zc in sorted({(p["omega_n"], p["zeta_c"]) for p in pts}):
            ps = [p for p in pts if (p["omega_n"], p["zeta_c"]) == (wn, zc)]
            (ln,) = a1.plot(
                [p["omega"] for p in ps],
                [p["zeta_s"] for p in ps],
                mk,
                mfc="none" if comp == "auto" else None,
                label=f"{comp}: ω_n={wn:g}, ζ_c={zc:g}",
            )
            a1.plot(
                [p["omega"] for p in ps], [p["zeta_s_model"] for p in ps], "-", color=ln.get_color(), lw=0.7
            )
            a2.plot(
                [float(omega_mod(p["omega"], wn)) for p in ps],
                [p["zeta_s"] - zc for p in ps],
                mk,
                color=ln.get_color(),
                mfc="none" if comp == "auto" else None,
            )
    lo, hi = a2.get_xlim()
    x = np.linspace(lo, hi, 10)
    for comp, style in (("none", "k-"), ("auto", "k--")):
        f = results[comp]["fit"]
        a2.plot(
            x,
            f["slope_s_per_rad"] * x + f["intercept"],
            style,
            lw=0.8,
            label=f"{comp} fit: {f['slope_s_per_rad'] * 1e3:.2f} ms/rad",
        )
    a2.plot(x, -x / (2 * 180.0), ":", color="gray", label="paper: −τ/2 ω_mod, τ = 1/180 s")
    a1.set_xlabel("forcing ω [rad/s]")
    a1.set_ylabel("ζ_s (points: twin, lines: model)")
    a2.set_xlabel("ω_mod [rad/s]")
    a2.set_ylabel("δζ = ζ_s − ζ_c")
    a1.legend(fontsize=8, ncol=2)
    a2.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.suptitle(
        "Fig. 7: system damping from frequency-response runs in air (filled: paper's controller; open: auto)"
    )
    return fig


def fig8_detail(results: dict) -> Figure:
    """Fig. 8: ζ_c = 0.01 below ω_n: experiments against the model and the desired system."""
    fig, ax = figure(figsize=(6, 4))
    for comp, mk in (("none", "o"), ("auto", "s")):
        ps = [p for p in results[comp]["points"] if p["zeta_c"] == 0.01 and p["omega"] < p["omega_n"]]
        (pts,) = ax.plot(
            [p["omega"] / p["omega_n"] for p in ps], [p["zeta_s"] for p in ps], mk, label=f"twin, {comp}"
        )
        # the model as one line per system: points of three ω_n joined would read as scatter
        for k, wn in enumerate(sorted({p["omega_n"] for p in ps})):
            line = sorted((p for p in ps if p["omega_n"] == wn), key=lambda p: p["omega"])
            ax.plot(
                [p["omega"] / wn for p in line],
                [p["zeta_s_model"] for p in line],
                "-",
                lw=0.8,
                color=pts.get_color(),
                label=f"model, {comp}" if k == 0 else None,
            )
    ax.axhline(0.01, color="k", lw=0.8, label="desired ζ = 0.01")
    _label(ax, "ω/ω_n", "ζ_s", "Fig. 8: ζ_c = 0.01 below ω_n", legend=8)
    return fig


def _ok(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r.get("status") == "ok"]


def _series(ax, rows, x: str, y: str) -> None:
    """Per ζ_s: the runs as points with their per-cycle standard deviation, and the fitted
    path through them (fitted against the series' V_rn, `vivrig.report.curves`)."""
    for z in sorted({r["zeta_target"] for r in rows}):
        rs = [r for r in _ok(rows) if r["zeta_target"] == z]
        if not rs:
            continue
        color = ZETA_COLORS.get(z)
        xs, ys = [r[x] for r in rs], [r[y] for r in rs]
        ax.errorbar(xs, ys, yerr=[r.get(f"{y}_std", 0) for r in rs], fmt="o", ms=3, elinewidth=0.5,
                    capsize=1.5, alpha=0.7, color=color, label=f"ζ_s = {z:g}")  # fmt: skip
        gx, gy = fitted_path([r["V_rn"] for r in rs], xs, ys)
        ax.plot(gx, gy, "-", lw=1.2, color=color)
    ax.grid(True, alpha=0.3)


def _paper_at(ax, where: tuple[float, float], values: list[float], label: str | None = "paper") -> None:
    """The paper's `values`, drawn as stars at the middle of the V_rm range `where` its text
    puts them, with a bar over that range."""
    mid, half = (where[0] + where[1]) / 2, (where[1] - where[0]) / 2
    ax.errorbar([mid] * len(values), values, xerr=half, capsize=3, elinewidth=0.8,
                **(PAPER_STYLE | {"label": label}))  # fmt: skip


def figs9_10_frequencies(rows: list[dict]) -> tuple[Figure, Figure]:
    """Fig. 9: ω_f/ω_n and ω/ω_n against ω_n; Fig. 10: ω_a/ω_f and ω/ω_f (lock-in at 1)."""
    ok = _ok(rows)
    wn = [r["omega_n"] for r in ok]
    fig, ax = figure(figsize=(6, 4))
    ax.plot(wn, [r["omega_f"] / r["omega_n"] for r in ok], "o", label="ω_f/ω_n")
    ax.plot(wn, [r["omega"] / r["omega_n"] for r in ok], "x", label="ω/ω_n")
    ax.axhline(1.0, color="k", lw=0.6)
    _label(ax, "ω_n [rad/s]", "frequency ratio", "Fig. 9: forcing and motion frequency over ω_n", legend=10)
    fig9 = fig
    fig, ax = figure(figsize=(6, 4))
    ax.plot(wn, [r["omega_a"] / r["omega_f"] for r in ok], "o", label="ω_a/ω_f")
    ax.plot(wn, [r["omega"] / r["omega_f"] for r in ok], "x", label="ω/ω_f")
    ax.axhline(1.0, color="k", lw=0.6, label="lock-in")
    title = "Fig. 10: ω_a/ω_f and ω/ω_f (ω_a with added mass)"
    _label(ax, "ω_n [rad/s]", "ratio", title, legend=10)
    return fig9, fig


def figs11_12_low_damping(rows: list[dict]) -> tuple[Figure, Figure]:
    """Figs. 11 and 12 at the lowest damping: C_l and φ, C_lv and C_la against V_rm."""
    low = [r for r in rows if r["zeta_target"] == min(r["zeta_target"] for r in rows)]
    figs = []
    for keys, title in (
        (("C_l", "phi_deg"), "Fig. 11: C_l and φ"),
        (("C_lv", "C_la"), "Fig. 12: C_lv and C_la"),
    ):
        fig, axes = figure(1, 2, figsize=(10, 3.8))
        z, pv = low[0]["zeta_target"], paper_values
        for ax, k in zip(axes, keys, strict=True):
            _series(ax, low, "V_rm", k)
            if k == "C_lv" and z in pv.PEAK_C_LV:
                _paper_at(ax, pv.PEAK_C_LV_V_RM, [pv.PEAK_C_LV[z]], "paper: peak, V_rm ≈ 5")
            if k == "C_la":
                _paper_at(ax, pv.MIN_C_LA_V_RM, [pv.MIN_C_LA], "paper: minimum, just below 5")
            if k == "phi_deg":
                ax.axvline(pv.PHASE_SHIFT_V_RM, color="k", ls=":", lw=0.8, label="paper: phase shift")
            ax.set_xlabel("V_rm")
            ax.set_ylabel(AXIS_LABELS[k])
            ax.legend(fontsize=7)
        fig.suptitle(f"{title} with per-cycle standard deviation, ζ_s = {low[0]['zeta_target']:g}")
        figs.append(fig)
    return figs[0], figs[1]


def figs13_14_free(rows: list[dict], x: str, title: str) -> Figure:
    """Figs. 13 and 14: the free-vibration coefficients against `x` (V_rm or V_f); against
    V_rm, the paper's values where its text puts them (`vivrig.paper_values`)."""
    fig, axes = figure(3, 2, figsize=(11, 10))
    panels = (("A_D", "A/D"), ("C_d", "C_d"), ("C_lv", "C_lv"), ("C_la", "C_la"), ("phi_deg", "φ [deg]"),
              ("F_c", "F_c"))  # fmt: skip
    for ax, (k, label) in zip(axes.flat, panels, strict=True):
        _series(ax, rows, x, k)
        ax.set_ylabel(label)
        ax.set_xlabel(x)
    if x == "V_rm":
        pv = paper_values
        _paper_at(axes.flat[0], pv.PEAK_A_D_V_RM, list(pv.PEAK_A_D.values()), "paper: peaks, 5 < V_rm ≤ 6")
        _paper_at(axes.flat[2], pv.PEAK_C_LV_V_RM, list(pv.PEAK_C_LV.values()), "paper: peaks, V_rm ≈ 5")
        _paper_at(axes.flat[3], pv.MIN_C_LA_V_RM, [pv.MIN_C_LA], "paper: minimum, just below 5")
        axes.flat[4].axvline(pv.PHASE_SHIFT_V_RM, color="k", ls=":", lw=0.8, label="paper: phase shift")
        axes.flat[5].axvspan(*pv.F_C_ONE_V_RM, color="gray", alpha=0.15, label="paper: F_c = 1")
    for ax in axes.flat:
        ax.legend(fontsize=7)
    fig.suptitle(f"{title} (points: runs ± per-cycle std; lines: fitted per ζ_s)")
    return fig


def fig15_forced(forced: dict, free_rows: list[dict]) -> Figure:
    """Fig. 15: C_lv against A/D of the forced map, with the free series and the paper's zero
    crossings."""
    fig, ax = figure(figsize=(7, 4.6))
    rows = [r for r in forced["rows"] if r["status"] == "done"]
    for v in sorted({r["V_r"] for r in rows}):
        rs = sorted((r for r in rows if r["V_r"] == v), key=lambda r: r["A_D"])
        (ln,) = ax.plot(
            [r["A_D"] for r in rs], [r["C_lv"] for r in rs], "o-", ms=4, label=f"forced V_r = {v:g}"
        )
        ax.plot([paper_values.FORCED_ZERO_CROSSING[v]], [0.0], "*", color=ln.get_color(), ms=13, mec="k")
    low = [r for r in free_rows if r["zeta_target"] == min(r["zeta_target"] for r in free_rows)]
    ok = _ok(low)
    ax.plot(
        [r["A_D"] for r in ok],
        [r["C_lv"] for r in ok],
        "k^",
        ms=5,
        label=f"free, ζ_s = {low[0]['zeta_target']:g}",
    )
    ax.axhline(0, color="k", lw=0.6)
    _label(
        ax,
        "A/D",
        "C_lv",
        "Fig. 15: C_lv against A/D, forced and free (stars: paper's zero crossings)",
        legend=8,
    )
    return fig


def all_figures(res: dict) -> dict[str, Figure]:
    """Every figure the results support, by the file name the report gives it."""
    figs: dict[str, Figure] = {}
    if res.get("freqresp"):
        figs["fig6_bode.png"] = fig6_bode(res["freqresp"]["none"]["points"])
        figs["fig7_freqresp.png"] = fig7_freqresp(res["freqresp"])
        figs["fig8_detail.png"] = fig8_detail(res["freqresp"])
    if res.get("free"):
        rows = res["free"]
        figs["fig9_frequency_ratio.png"], figs["fig10_lock_in.png"] = figs9_10_frequencies(rows)
        figs["fig11_Cl_phi.png"], figs["fig12_Clv_Cla.png"] = figs11_12_low_damping(rows)
        figs["fig13_free_vs_Vrm.png"] = figs13_14_free(rows, "V_rm", "Fig. 13: free vibration against V_rm")
        figs["fig14_free_vs_Vf.png"] = figs13_14_free(rows, "V_f", "Fig. 14: free vibration against V_f")
        if res.get("forced"):
            figs["fig15_forced_free.png"] = fig15_forced(res["forced"], rows)
    if res.get("structures"):
        figs["structures_backbone.png"] = structures_backbone(res["structures"])
        figs["structures_lock_in.png"] = structures_lock_in(res["structures"])
        if res["structures"].get("two_axis"):
            figs["structures_orbit.png"] = structures_orbit(res["structures"]["two_axis"])
    return figs


def structures_orbit(ta: dict) -> Figure:
    """Two-axis orbits, y/D against (x − x̄)/D: forced at (2ω, ω) with θ = 0 and 90°, and free
    vibration in water with f_x = 2 f_y (the in-line scale magnified where it is small)."""
    fig, (a1, a2) = figure(1, 2, figsize=(11, 4.2))
    for key, color in (("figure_eight", "tab:red"), ("crescent", "tab:blue")):
        o = ta[key]
        label = f"θ = {o['set_phase_deg']:g}°: {o['shape']}, θ measured {o['phase_deg']:.1f}°"
        a1.plot(o["path"]["x_D"], o["path"]["y_D"], "-", color=color, lw=1.0, label=label)
    for o, color in zip(ta["water"], ("tab:green", "tab:purple"), strict=False):
        label = (
            f"m* = {o['m_star']:g}: A_y/D {o['A_y_D']:.2f}, A_x/D {o['A_x_D']:.3f}, θ {o['phase_deg']:.0f}°"
        )
        a2.plot(o["path"]["x_D"], o["path"]["y_D"], "-", color=color, lw=1.0, label=label)
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
    _label(a1, "(x − x̄)/D", "y/D", "forced in air: y = A sin ωt, x = A_x sin(2ωt + θ)")
    _label(a2, "(x − x̄)/D", "y/D", "free in water, f_x = 2 f_y, V_rn ≈ 6 (upper branch)")
    return fig


def structures_backbone(st: dict) -> Figure:
    """The Duffing plucks' backbones, ω/ω₀ against A, beside the first-order law."""
    fig, ax = figure(1, 1, figsize=(6.5, 4.2))
    for key, color in (("duffing_hardening", "tab:red"), ("duffing_softening", "tab:blue")):
        b = st[key]
        a, w = np.array(b["amplitude_m"]), np.array(b["omega_rad_s"])
        ax.plot(a, w / b["omega_0"], "o", ms=3, color=color, label=f"pluck, α = {b['alpha_per_m2']:g} 1/m²")
        grid = np.linspace(0, a.max(), 100)
        ax.plot(grid, np.sqrt(1 + 0.75 * b["alpha_per_m2"] * grid**2), "-", lw=0.8, color=color)
    ax.grid(True, alpha=0.3)
    _label(ax, "amplitude A [m]", "ω / ω_n", "Duffing backbones (lines: ω_n √(1 + ¾ α A²))")
    return fig


def structures_lock_in(st: dict) -> Figure:
    """Free vibration in water through lock-in with hardening and softening springs beside the
    linear ones: A/D against V_rn, and against V_r,eq of the amplitude-dependent frequency."""
    fig, (a1, a2) = figure(1, 2, figsize=(11, 4.2))
    for kind, color in (("hardening", "tab:red"), ("softening", "tab:blue")):
        sweep = st["lock_in"][kind]
        lin, nl = sweep["linear"], sweep["nonlinear"]
        for ax, x in ((a1, "V_rn"), (a2, "V_r_eq")):
            ax.plot([r["V_rn"] for r in lin], [r["A_D"] for r in lin], "-", color=color, lw=0.8, alpha=0.5)
            ax.plot([r[x] for r in nl], [r["A_D"] for r in nl], "o", ms=3, color=color,
                    label=f"{kind}, α = {sweep['alpha_per_m2']:g} 1/m²")  # fmt: skip
    a1.grid(True, alpha=0.3)
    a2.grid(True, alpha=0.3)
    _label(a1, "V_rn = 2πU/(ω_n D)", "A/D", "against the linear ω_n (lines: linear springs)")
    _label(a2, "V_r,eq = 2πU/(ω_eq(A) D)", "A/D", "against the frequency at amplitude: the collapse")
    return fig


def write_all(res: dict, out: Path) -> list[Path]:
    """Draw every figure the results support into `out` as PNG; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    return [save(fig, out / name) for name, fig in all_figures(res).items()]


def freqresp_series_figure(points: list[dict], fit: dict) -> Figure:
    """Fig. 7 of one frequency-response series: ζ_s against ω (points: the twin; lines: the
    model), and δζ against ω_mod with its fitted line."""
    fig, (a1, a2) = figure(1, 2, figsize=(11, 4.2))
    systems = sorted({(p["omega_n"], p["zeta_c"]) for p in points})
    for wn, zc in systems:
        ps = [p for p in points if (p["omega_n"], p["zeta_c"]) == (wn, zc)]
        w = [p["omega"] for p in ps]
        a1.plot(w, [p["zeta_s"] for p in ps], "o", label=f"ω_n={wn:g}, ζ_c={zc:g}")
        a1.plot(w, [p["zeta_s_model"] for p in ps], "-", color=a1.lines[-1].get_color(), lw=0.8)
        a2.plot([float(omega_mod(p["omega"], wn)) for p in ps], [p["zeta_s"] - zc for p in ps], "o")
    lo, hi = a2.get_xlim()
    x = np.linspace(lo, hi, 10)
    a2.plot(x, fit["slope_s_per_rad"] * x + fit["intercept"], "k-", lw=0.8,
            label=f"fit: {fit['slope_s_per_rad'] * 1e3:.2f} ms/rad")  # fmt: skip
    a1.set_xlabel("forcing ω [rad/s]")
    a1.set_ylabel("ζ_s (points: twin; lines: model)")
    a2.set_xlabel("ω_mod [rad/s]")
    a2.set_ylabel("δζ = ζ_s − ζ_c")
    a1.legend(fontsize=7)
    a2.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.suptitle("Fig. 7: system damping ratio from frequency-response runs in air")
    return fig
