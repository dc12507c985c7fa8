"""The time base of a log: one check for every reader, and the sample rate it implies.

A log's time column must be finite and strictly increasing, without gaps: every step within a factor
`GAP_FACTOR` of the nominal (median) step. Timestamp jitter inside that band is accepted (a host
clock stamps samples that the sensor took evenly); a step outside it is a gap, or a sample too
many, and is refused with its row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import TfgyroError

__all__ = ["TIME_COLUMNS", "GAP_FACTOR", "TimeBase", "TimeBaseError", "time_column", "check_time_base",
           "sample_rate"]

TIME_COLUMNS = ("time_s", "time", "t", "timestamp")
"""Names a time column (seconds) goes by, in the order they are looked for."""

GAP_FACTOR = 1.5
"""A step longer than this many nominal steps is a gap; one shorter than its inverse is irregular."""

CHUNK = 1 << 22
"""Rows checked at a time: the column may be a memory-mapped log of 1e9 samples."""

FS_TOLERANCE = 1e-3
"""A given sample rate may differ from the timestamps' by this relative amount (clock accuracy)."""


class TimeBaseError(TfgyroError):
    """A time column that is not a usable time base; names the file, column and row."""


@dataclass(frozen=True)
class TimeBase:
    """A checked time base.

    Attributes
    ----------
    step : float
        Nominal (median) sample interval, s.
    rows : int
        Number of samples.
    jitter : float
        Largest relative deviation of a step from ``step`` (0 for exact timestamps).
    """

    step: float
    rows: int
    jitter: float

    @property
    def fs(self) -> float:
        """Sample rate, Hz."""
        return 1.0 / self.step


def time_column(names) -> str | None:
    """Return the first name of `TIME_COLUMNS` among ``names``, or None.

    Parameters
    ----------
    names : iterable of str
        A log's column names.

    Returns
    -------
    str or None
        The time column's name.

    Examples
    --------
    >>> time_column(["gyro", "t"])
    't'
    """
    present = set(names)
    return next((name for name in TIME_COLUMNS if name in present), None)


def check_time_base(t, file=None, column: str = "time_s") -> TimeBase:
    """Check a time column and return its nominal step.

    Parameters
    ----------
    t : array_like
        (n,) times, s; a memory-mapped column is read in chunks.
    file : str or pathlib.Path, optional
        The log, for the message.
    column : str
        The column's name, for the message.

    Returns
    -------
    TimeBase
        The nominal step, the row count and the largest jitter.

    Raises
    ------
    TimeBaseError
        Fewer than 2 samples, a non-finite time, a time that repeats or goes back, or a gap; the
        message names the first such row (1-based) and how many there are.

    Examples
    --------
    >>> check_time_base([0.0, 0.01, 0.02, 0.03]).fs
    100.0
    """
    n = len(t)
    if n < 2:
        raise TimeBaseError(f"column '{column}' has {n} samples; a time base needs at least 2", file=file,
                            column=column)
    first = np.asarray(t[:CHUNK + 1], dtype=float)
    steps = np.diff(first)
    finite = steps[np.isfinite(steps)]
    nominal = float(np.median(finite)) if finite.size else float("nan")
    jitter = 0.0
    for start in range(0, n - 1, CHUNK):
        block = np.asarray(t[start:start + CHUNK + 1], dtype=float)
        step = np.diff(block)
        bad_time = np.flatnonzero(~np.isfinite(block))
        if bad_time.size:
            row = start + int(bad_time[0]) + 1
            raise TimeBaseError(f"column '{column}' row {row} is {block[bad_time[0]]}: every time must be a finite "
                                "number of seconds", file=file, row=row, column=column)
        back = np.flatnonzero(step <= 0)
        if back.size:
            k = int(back[0])
            row = start + k + 2
            what = "repeats" if step[k] == 0 else "goes back"
            raise TimeBaseError(f"time {what} at row {row} (t = {block[k + 1]:g} s in column '{column}'); rows must "
                                f"be in time order, each once ({np.count_nonzero(step <= 0)} such rows)",
                                file=file, row=row, column=column)
        off = np.flatnonzero((step > GAP_FACTOR * nominal) | (step < nominal / GAP_FACTOR))
        if off.size:
            k = int(off[0])
            row = start + k + 2
            kind = "a gap of" if step[k] > nominal else "a step of only"
            raise TimeBaseError(f"column '{column}' is not regular: {kind} {step[k]:g} s before row {row} (the "
                                f"sample interval is {nominal:g} s; {off.size} such steps); split the log at its gaps",
                                file=file, row=row, column=column)
        jitter = max(jitter, float(np.max(np.abs(step / nominal - 1.0))))
    return TimeBase(nominal, n, jitter)


def sample_rate(columns: dict, fs: float | None = None, file=None) -> float:
    """Return a log's sample rate from its time column, or the one given.

    Parameters
    ----------
    columns : dict
        {name: (n,) array}; the time column is found by `time_column`.
    fs : float, optional
        The sample rate, Hz: required without a time column, checked against one.
    file : str or pathlib.Path, optional
        The log, for messages.

    Returns
    -------
    float
        Sample rate, Hz.

    Raises
    ------
    TimeBaseError
        No time column and no ``fs``; ``fs`` not positive and finite; ``fs`` disagreeing with the
        timestamps by more than `FS_TOLERANCE`; or a time column `check_time_base` refuses.

    Examples
    --------
    >>> sample_rate({"gyro": [1.0, 2.0]}, fs=100.0)
    100.0
    """
    if fs is not None and not (np.isfinite(fs) and fs > 0):
        raise TimeBaseError(f"the sample rate must be a positive number of Hz, not {fs!r}", file=file,
                            parameter="fs")
    name = time_column(columns)
    if name is None:
        if fs is None:
            raise TimeBaseError(f"the log has no time column ({', '.join(TIME_COLUMNS)}); give its sample rate",
                                file=file, parameter="fs")
        return float(fs)
    base = check_time_base(columns[name], file, name)
    if fs is not None and abs(fs * base.step - 1.0) > FS_TOLERANCE:
        raise TimeBaseError(f"the sample rate {fs:g} Hz disagrees with the timestamps ({base.fs:g} Hz)", file=file,
                            parameter="fs")
    return base.fs
