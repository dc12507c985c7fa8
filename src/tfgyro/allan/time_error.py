"""Time-interval errors of phase data: MTIE and TIE rms (ITU-T G.810; NIST SP 1065 §5.2.16–17).

For gyro data the phase is the integrated angle: MTIE(τ) is the largest angle excursion (maximum
minus minimum) within any window of τ, TIE rms(τ) the rms of the angle change over τ. They bound
what an integrating user sees (a heading error over a manoeuvre) without a noise model.
- ``mtie``:   MTIE(m) = max over i of [max − min of x_i … x_{i+m}], N − m windows;
- ``tierms``: TIE rms(m) = √(mean over i of (x_{i+m} − x_i)²), N − m differences.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TIME_ERRORS", "time_error"]

TIME_ERRORS = ("mtie", "tierms")


def time_error(kind: str, x: np.ndarray, m: int) -> tuple[float, int]:
    """Return MTIE or TIE rms of phase ``x`` at factor m, and the number of windows or differences.

    Parameters
    ----------
    kind : {"mtie", "tierms"}
    x : numpy.ndarray
        (N,) phase samples (angle, or time error), float64.
    m : int
        Window length in sample intervals, 1 ≤ m < N.

    Returns
    -------
    value : float
        In the phase unit.
    count : int
        N − m.
    """
    count = x.size - m
    if kind == "tierms":
        d = x[m:] - x[:-m]
        return float(np.sqrt(np.dot(d, d) / count)), count
    from scipy.ndimage import maximum_filter1d, minimum_filter1d

    # scipy's filter of size w at output j covers x[j − w//2 … j − w//2 + w − 1]: the window of
    # m + 1 points starting at i is its output at i + (m + 1)//2, never reaching an edge
    size = m + 1
    high = maximum_filter1d(x, size, mode="nearest")
    low = minimum_filter1d(x, size, mode="nearest")
    start = size // 2
    spread = high[start:start + count] - low[start:start + count]
    return float(spread.max()), count
