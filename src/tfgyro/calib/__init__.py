"""Calibration: identify the error model's coefficients from lab data (PHYSICS §6–§7)."""

from .fit import EXCITED_BY, Fit, Unidentifiable, fit_error_model, identifiability

__all__ = ["fit_error_model", "identifiability", "Fit", "Unidentifiable", "EXCITED_BY"]
