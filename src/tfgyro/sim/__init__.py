"""The time-domain simulator: profiles, lab tests, carrier-rate and envelope integration, noise.

    from tfgyro.sim import simulate, load_profile, labtests
"""

from . import labtests
from .noise import NoiseConfig
from .profile import Profile, ProfileError, Segment, build_profile, load_profile
from .simulator import COLUMNS, METHODS, SimResult, SimulationError, simulate

__all__ = ["simulate", "SimResult", "SimulationError", "NoiseConfig", "Profile", "ProfileError", "Segment",
           "build_profile", "load_profile", "labtests", "COLUMNS", "METHODS"]
