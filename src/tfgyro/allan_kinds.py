"""The names of the Allan-family statistics: what the command line offers before numba loads."""

__all__ = ["DEVIATIONS"]

DEVIATIONS = ("oadev", "adev", "mdev", "tdev", "hdev", "ohdev", "totdev")
"""The deviations `tfgyro.allan.allan_deviation` computes."""
