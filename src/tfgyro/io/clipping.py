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
    n = values.size
    if n < min_run:
        return None
    high, low = float(values.max()), float(values.min())
    if high == low:
        return None
    if rest_level is None:
        # a noise-free column: most runs of min_run samples do not change (the median of their spans is 0)
        usable = (n // min_run) * min_run
        still = sum(int(np.count_nonzero(np.ptp(values[a:b].reshape(-1, min_run), axis=1) == 0))
                    for a, b in _spans(usable, min_run))
        if still > (usable // min_run) / 2:
            return None
    best = None
    for value in (high, low):
        if rest_level is not None and abs(value - rest_level) <= REST_SIGMAS * (rest_noise or 0.0):
            continue
        first, length = _longest_run(values, value)
        if length >= min_run and (best is None or length > best.length):
            best = Clipping(first, first + length - 1, value)
    return best


CHUNK = 1 << 22
"""Samples scanned at a time: the column may be a memory-mapped log of 1e9 samples."""


def _spans(n: int, multiple: int = 1):
    step = max(multiple, (CHUNK // multiple) * multiple)
    for start in range(0, n, step):
        yield start, min(n, start + step)


def _longest_run(values: np.ndarray, value: float) -> tuple[int, int]:
    """(first index, length) of the first longest run of ``value`` in ``values``, chunk by chunk."""
    best_first, best_length = 0, 0
    run_first, run_length = 0, 0   # a run still open at the end of the chunks seen so far
    for start, stop in _spans(values.size):
        hit = values[start:stop] == value
        edges = np.flatnonzero(np.diff(np.concatenate([[0], hit.astype(np.int8), [0]])))
        firsts, lengths = start + edges[::2], edges[1::2] - edges[::2]
        if run_length and (not firsts.size or firsts[0] != start):   # the open run ended at the boundary
            if run_length > best_length:
                best_first, best_length = run_first, run_length
            run_length = 0
        if not firsts.size:
            continue
        if run_length:   # the open run goes on into this chunk
            firsts[0], lengths[0] = run_first, lengths[0] + run_length
        open_at_end = bool(hit[-1])
        closed = lengths[:-1] if open_at_end else lengths
        if closed.size and closed.max() > best_length:
            k = int(np.argmax(closed))
            best_first, best_length = int(firsts[k]), int(closed[k])
        run_first, run_length = (int(firsts[-1]), int(lengths[-1])) if open_at_end else (0, 0)
    if run_length > best_length:
        best_first, best_length = run_first, run_length
    return best_first, best_length
