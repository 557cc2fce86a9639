"""A design's summary as (quantity, value with units) rows: what `vivrig design` prints and
what a notebook shows for a `Design`."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from vivrig.design import Design


def design_rows(d: Design) -> list[tuple[str, str]]:
    """(quantity, value with units) rows of a design's summary."""
    c, st, m, p = d.controller, d.controller.structure, d.margins, d.prediction
    return [
        ("simulated M, B, K", f"{st.M:.4g} kg, {st.B:.4g} N s/m, {st.K:.4g} N/m"),
        ("m*, ζ_c, ω_n", f"{st.m_star:.4g}, {st.zeta_c:.4g}, {st.omega_n:.4g} rad/s"),
        ("loop rate, delay τ", f"{c.sample_rate_hz:g} Hz, {d.rig.loop.delay_s * 1e3:.3g} ms"),
        ("Tustin pre-warp", f"{c.prewarp:.4g} rad/s"),
        ("sections", f"{len(c.sos)}"),
        ("controller max |z|", f"{d.controller_radius:.8f}"),
        ("closed loop max |z|", f"{d.closed_loop_radius:.8f}"),
        (
            "gain margin",
            "none"
            if m.gain_margin_db is None
            else f"{m.gain_margin_db:.2f} dB at {m.gain_margin_at_rad_s:.4g} rad/s",
        ),
        ("modulus margin", f"{m.modulus_margin:.3f} at {m.modulus_rad_s:.4g} rad/s"),
        ("50–300 rad/s: max |L|", f"{m.structural_max_loop_gain:.3f}"),
        ("δζ slope vs ω_mod", f"{p.slope * 1e3:.4f} ms/rad (intercept {p.intercept:.5f})"),
        ("δζ over 2–8 rad/s", f"{p.delta_zeta.min():+.5f} … {p.delta_zeta.max():+.5f}"),
        (
            "achieved natural frequency",
            "n/a" if p.natural_frequency is None else f"{p.natural_frequency:.5g} rad/s",
        ),
        ("stable", "yes" if d.stable else "no"),
    ]


def design_title(d: Design) -> str:
    """The title of a design's summary: the rig and the compensation."""
    return f"vivrig design: {d.rig.name}, compensation '{d.controller.compensation.value}'"
