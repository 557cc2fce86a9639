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

# Where the paper puts the free-vibration extremes. No figure survives, so each is derived from
# the text, with the sentence it rests on:
# - A/D: "The amplitude ratio reaches maximum a little above V_rm = 5" (free-vibration results)
#   and "The peak oscillation amplitudes in free vibrations occur for reduced velocities V_r
#   between 5.75 and 6" (forced-vibration results). A forced test's V_r is the V_rm of the
#   free motion it stands for (2πU/(ωD), ω the motion's frequency), so the two sentences
#   together put the peak at 5 < V_rm ≤ 6.
PEAK_A_D_V_RM = (5.0, 6.0)
# - C_lv: "reaching maximum at V_rm ≈ 5 … shifted a little up in V_rm with increasing damping
#   ratio". The paper quotes reduced velocities in quarter steps (5.5, 5.75, 6.0, 6.25), so
#   "≈ 5" is read as within a quarter step of 5.
PEAK_C_LV_V_RM = (4.75, 5.25)
# - C_la: "reaching a minimum of −3 for V_rm just below 5": within a half step below 5.
MIN_C_LA = -3.0
MIN_C_LA_V_RM = (4.5, 5.0)
# - φ: "a shift at approximately V_rm ≈ 6. This corresponds to a natural frequency of 3.4 rad/s"
PHASE_SHIFT_V_RM = 6.0
# - F_c: "exactly 1 for V_rm from 3.7 to 5.5"
F_C_ONE_V_RM = (3.7, 5.5)
