"""Post-processing: force coefficients per oscillation cycle (paper Eqs. 1–7)."""

from vivrig.analysis.coefficients import CYCLE_COLUMNS, SUMMARY_KEYS, Analysis, Options, analyze
from vivrig.analysis.record import Constants, Record, load_csv, load_h5, load_record

__all__ = [
    "CYCLE_COLUMNS",
    "SUMMARY_KEYS",
    "Analysis",
    "Constants",
    "Options",
    "Record",
    "analyze",
    "load_csv",
    "load_h5",
    "load_record",
]
