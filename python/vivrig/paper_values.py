"""The paper's reported values that vivrig's results are compared with, in one place: the
experiments aim at them and the report prints them beside ours (docs/experiments.md)."""

from __future__ import annotations

# Fig. 12: peak amplitude A/D and peak C_lv of free vibration in water, by target ζ_s
PEAK_A_D = {0.01: 1.15, 0.02: 1.1, 0.05: 0.85}
PEAK_C_LV = {0.01: 0.21, 0.02: 0.38, 0.05: 0.75}
# −τ/2 with the lag τ ≈ 1/W that the paper's lead W = 180 rad/s cancels (Eqs. 31–32)
DELTA_ZETA_SLOPE_MS_PER_RAD = -1e3 / (2 * 180.0)
# ζ_s varies by up to about 0.02 over 2–8 rad/s at ω_n = 5 rad/s (Fig. 7)
MAX_ABS_DELTA_ZETA = 0.02
# damping correction: ζ_s = 0.018 ± 0.003 after correcting ζ_c
CORRECTION_TARGET = 0.018
CORRECTION_SPREAD = 0.003
# the pluck at ζ_c = 0 (its frequency response suggested 0.003)
PLUCK_ZETA_AT_ZERO = 0.002
# Fig. 15: A/D where C_lv of forced motion crosses zero, by V_r (5.75, 6.0: 1.1–1.15)
FORCED_ZERO_CROSSING = {5.5: 0.1, 5.75: 1.125, 6.0: 1.125, 6.25: 0.9}
