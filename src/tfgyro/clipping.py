"""Clipping (saturation): a sensor beyond its range repeats its full-scale value; one detector for all.

A noisy signal does not sit at its extreme value for `CLIP_RUN` consecutive samples; a clipped one
does so at every sample beyond its range. Two cases cannot be told and are not flagged: a signal
without noise (a noise-free simulation repeats every value), and an extreme within 10 noise sigmas
of the sensor's rest level (a quiet static signal repeats its values without being clipped).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CLIP_RUN", "Clipping", "find_clipping"]

CLIP_RUN = 5
"""This many consecutive samples at a column's extreme value mark it as clipped."""

REST_SIGMAS = 10.0
"""Extremes within this many rest-noise sigmas of the rest level are not taken for clipping."""


@dataclass(frozen=True)
class Clipping:
    """The longest clipped run of a column.

    Attributes
    ----------
    first, last : int
        0-based indices of the run's first and last sample.
    value : float
        The full-scale value it sits at.
    """

    first: int
    last: int
    value: float

    @property
    def length(self) -> int:
        """Number of samples in the run."""
        return self.last - self.first + 1


def find_clipping(values, rest_level: float | None = None, rest_noise: float | None = None,
                  min_run: int = CLIP_RUN) -> Clipping | None:
    """Return the longest run of ``min_run`` or more samples at the column's extreme, or None.

    Parameters
    ----------
    values : array_like
        (n,) one column, any unit.
    rest_level, rest_noise : float, optional
        The column's level and standard deviation at rest; extremes within `REST_SIGMAS` of it are
        not counted. Without them, a column that does not change within runs of ``min_run`` samples
        anywhere (no noise) is never called clipped.
    min_run : int
        Least run length.

    Returns
    -------
    Clipping or None
        The run, or None when the column is not clipped.

    Examples
    --------
    >>> x = np.sin(np.linspace(0, 6, 200)) + 1e-3 * np.cos(np.arange(200) * 1.3)
    >>> find_clipping(np.minimum(x, 0.9)).value
    0.9
    """
    values = np.asarray(values, dtype=float)
    if values.size < min_run or np.ptp(values) == 0:
        return None
    if rest_level is None:
        chunks = values[: (values.size // min_run) * min_run].reshape(-1, min_run)
        if np.median(np.ptp(chunks, axis=1)) == 0:
            return None
    best = None
    for value in (float(values.max()), float(values.min())):
        if rest_level is not None and abs(value - rest_level) <= REST_SIGMAS * (rest_noise or 0.0):
            continue
        at = np.concatenate([[0], (values == value).astype(np.int8), [0]])
        edges = np.flatnonzero(np.diff(at))
        lengths = edges[1::2] - edges[::2]
        k = int(np.argmax(lengths))
        if lengths[k] >= min_run and (best is None or lengths[k] > best.length):
            best = Clipping(int(edges[2 * k]), int(edges[2 * k + 1] - 1), value)
    return best
