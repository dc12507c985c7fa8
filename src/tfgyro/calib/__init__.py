"""Calibration: identify the error model's coefficients from lab data (PHYSICS §6–§7), and remove them.

from tfgyro.calib import calibrate, Calibration
"""

from .calfile import CalibrationFileError
from .calibration import Calibration, Coefficient
from .compensation import CompensationError, CompensationReport, compensate_file, compensate_triad_file
from .fit import EXCITED_BY, Fit, FitError, Unidentifiable, fit_error_model, identifiability
from .logs import CalibrationLogError
from .procedure import calibrate, resolve_logs

__all__ = ["calibrate", "resolve_logs", "Calibration", "Coefficient", "CalibrationFileError", "CalibrationLogError",
           "CompensationError", "CompensationReport", "compensate_file", "compensate_triad_file", "fit_error_model",
           "identifiability", "Fit", "FitError", "Unidentifiable", "EXCITED_BY"]
