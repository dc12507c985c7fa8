"""tfgyro: the non-stochastic error model of comb-drive tuning-fork MEMS gyroscopes.

A library first: predict the error coefficients from a device's physics, simulate the gyro and its
electronics, calibrate from lab logs, compensate, analyse the noise, report. The ``tfgyro`` command
is its thin face.

Examples
--------
>>> import tfgyro
>>> device = tfgyro.load_device("default")
>>> prediction = tfgyro.predict(device)
>>> prediction.coefficients["sf_fz"] > 0
True
"""

__version__ = "0.3.0"

from .allan import AllanError, AllanResult, NoiseFit, allan_deviation, fit_noise  # noqa: E402
from .allan_analysis import AllanAnalysis, analyse  # noqa: E402
from .calib import (  # noqa: E402
    Calibration,
    CalibrationFileError,
    CalibrationLogError,
    Coefficient,
    CompensationError,
    calibrate,
    compensate_file,
)
from .device import Device, DeviceError, load_device, shipped_devices  # noqa: E402
from .errormodel import TERMS  # noqa: E402
from .errors import TfgyroError, TfgyroWarning  # noqa: E402
from .io import LogError  # noqa: E402
from .log import Log, read_log  # noqa: E402
from .physics import PhysicsError, Prediction, predict  # noqa: E402
from .report.build import build_report  # noqa: E402
from .sim import Profile, ProfileError, Segment, SimulationError, build_profile, labtests, load_profile, simulate  # noqa: E402
from .timebase import TimeBaseError  # noqa: E402
from .triad import TriadCalibration, TriadError, ferraris, multi_position  # noqa: E402
from .units import UnitError  # noqa: E402
from .workflows import Campaign, run_campaign, run_demo  # noqa: E402

__all__ = [
    "__version__",
    # devices and physics
    "load_device", "shipped_devices", "Device", "predict", "Prediction", "TERMS",
    # simulation
    "simulate", "Profile", "Segment", "build_profile", "load_profile", "labtests",
    # logs
    "Log", "read_log",
    # calibration and compensation
    "calibrate", "Calibration", "Coefficient", "compensate_file", "run_campaign", "Campaign",
    # noise
    "allan_deviation", "AllanResult", "fit_noise", "NoiseFit", "analyse", "AllanAnalysis",
    # triads
    "ferraris", "multi_position", "TriadCalibration",
    # report
    "build_report", "run_demo",
    # errors
    "TfgyroError", "DeviceError", "UnitError", "ProfileError", "SimulationError", "LogError", "TimeBaseError",
    "CalibrationLogError", "CalibrationFileError", "CompensationError", "AllanError", "TriadError", "PhysicsError",
    "TfgyroWarning",
]
