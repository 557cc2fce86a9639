"""Rig identification from an in-air sweep (`vivrig calibrate`)."""

from vivrig.identify.calibrate import Estimate, Identification, calibrate, fit_sweep, run_sweep

__all__ = ["Estimate", "Identification", "calibrate", "fit_sweep", "run_sweep"]
