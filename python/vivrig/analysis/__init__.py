"""Post-processing: force coefficients per oscillation cycle (paper Eqs. 1–7), and free decays."""

from vivrig.analysis.coefficients import CYCLE_COLUMNS, SUMMARY_KEYS, Analysis, Options, analyze
from vivrig.analysis.decay import Decay, analyze_decay, log_decrement
from vivrig.analysis.record import Constants, Record, load_csv, load_h5, load_record

__all__ = [
    "CYCLE_COLUMNS",
    "SUMMARY_KEYS",
    "Analysis",
    "Constants",
    "Decay",
    "Options",
    "Record",
    "analyze",
    "analyze_decay",
    "load_csv",
    "load_h5",
    "load_record",
    "log_decrement",
]
