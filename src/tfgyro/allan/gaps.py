"""The gap-resistant Allan deviation (``gradev``): the overlapping Allan deviation of data with gaps.

A gap is a NaN sample (a dropped frame, a log interrupted). Every difference that would read one
is left out and the rest are averaged (Sesia and Tavella, "Estimating the Allan variance in the
presence of long periods of missing data and outliers", Metrologia 45, 2008):
- phase samples: the terms x_{i+2m} − 2x_{i+m} + x_i whose three points are present;
- rate samples: the terms ȳ_{i+m} − ȳ_i whose 2m samples are all present (the angle across a
  gap is unknown, so a rate gap breaks every average that spans it).
Without gaps it is the overlapping Allan deviation.
"""

from __future__ import annotations

import numpy as np

__all__ = ["gap_resistant_variance"]


def gap_resistant_variance(data: np.ndarray, m: int, phase: bool, tau0: float) -> tuple[float, int]:
    """Return the overlapping Allan variance at factor m over the terms that read no NaN, and their count.

    Parameters
    ----------
    data : numpy.ndarray
        (N,) phase or rate samples, float64, NaN where missing.
    m : int
        Averaging factor.
    phase : bool
        Phase rather than rate samples.
    tau0 : float
        Sample interval, s.

    Returns
    -------
    variance : float
        In the rate unit squared (NaN when no term is complete).
    terms : int
        The complete terms averaged.
    """
    if phase:
        d = data[2 * m:] - 2.0 * data[m:-m] + data[:-2 * m]
        kept = d[~np.isnan(d)]
        return (float(np.dot(kept, kept)) / (2.0 * (m * tau0) ** 2 * kept.size) if kept.size else np.nan), kept.size
    missing = np.isnan(data)
    centre = float(np.mean(data[~missing])) if not missing.all() else 0.0
    sums = np.concatenate([[0.0], np.cumsum(np.where(missing, 0.0, data - centre))])
    holes = np.concatenate([[0], np.cumsum(missing)])
    complete = holes[2 * m:] == holes[:-2 * m]
    first = sums[m:-m] - sums[:-2 * m]
    second = sums[2 * m:] - sums[m:-m]
    d = (second - first)[complete] / m
    return (float(np.dot(d, d)) / (2.0 * d.size) if d.size else np.nan), d.size
