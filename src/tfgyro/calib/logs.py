"""Calibration logs: columns to SI, checks, and averaging into windows for the fit.

A log has the columns of the simulator (``time_s, gyro_dps, rate_true_dps, fx_g, fy_g, fz_g,
temp_c``) or others mapped onto them (``mapping``: canonical name → the log's column). `to_si`
checks it: required columns, finite values, the time base (`timebase.check_time_base`), clipping
(`clipping.find_clipping`) and mixed units; each problem is a `CalibrationLogError` naming the file,
the column or row, and the fix. `windows` averages a log over fixed windows, leaving out windows in
which the true inputs change and a settle time after each change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..clipping import find_clipping
from ..errors import TfgyroError
from ..geometry import tumble_inputs, tumble_orientations
from ..log import Log
from ..timebase import check_time_base
from ..units import DEG, HOUR, RATE_UNITS, G, celsius_to_kelvin

SIGMA_FLOOR = 1e-12
"""rad/s (2e-7 deg/h): the least standard error a window is given, so that the windows of a noise-free
log, whose scatter is rounding (1e-16), still weigh alike instead of over 20 decades."""
REQUIRED = ("time_s", "gyro_dps", "rate_true_dps", "fx_g", "fz_g", "temp_c")


class CalibrationLogError(TfgyroError):
    """A log that cannot be calibrated from; the message names the file, column or row, and the fix."""


@dataclass
class SILog:
    """One log in SI: time (s), measured and true rate (rad/s), f_x, f_z (m/s²), temperature (K)."""

    name: str
    time: np.ndarray
    output: np.ndarray
    rate: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    temperature: np.ndarray


def parse_units(text: str | None) -> tuple[float, float, str]:
    """Read a log's units, ``gyro=deg/s|rad/s|deg/h|counts:SCALE,f=g|m/s2``.

    Parameters
    ----------
    text : str or None
        The units; SCALE is counts per deg/s. Defaults: deg/s and g, the simulator's columns.

    Returns
    -------
    tuple of (float, float, str)
        The gyro column's factor to rad/s, the specific force's factor to m/s², the gyro unit's name.

    Raises
    ------
    CalibrationLogError
        A text that cannot be read.

    Examples
    --------
    >>> parse_units("gyro=counts:16.4,f=m/s2")[1:]
    (1.0, 'counts:16.4')
    """
    gyro, force, name = RATE_UNITS["deg/s"], G, "deg/s"
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, _, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if key == "gyro" and value in RATE_UNITS:
            gyro, name = RATE_UNITS[value], value
        elif key == "gyro" and value.startswith("counts:"):
            try:
                scale = float(value[7:])
            except ValueError:
                scale = 0.0
            if not scale > 0:
                raise CalibrationLogError(f"units: '{value}' needs a positive counts per deg/s, e.g. counts:16.4",
                                          parameter="units")
            gyro, name = RATE_UNITS["deg/s"] / scale, value
        elif key == "f" and value in ("g", "m/s2", "m/s^2"):
            force = G if value == "g" else 1.0
        else:
            raise CalibrationLogError(f"units: cannot read '{item}'; use gyro=deg/s|rad/s|deg/h|rad/h|counts:SCALE,"
                                      "f=g|m/s2", parameter="units")
    return gyro, force, name


def tumble_truth(columns: dict, position_column: str, axis: str, latitude_deg: float, heading_deg: float) -> dict:
    """Return the true rate and specific force of a tumble log from its position angles.

    The geometry of `geometry.tumble_orientations`: Z up and Y at ``heading`` at 0°, rotated about the
    gyro's own ``axis`` by the position angle; Earth rate and +1 g up expressed in the gyro frame.

    Parameters
    ----------
    columns : dict
        The log's columns.
    position_column : str
        The column of position angles, deg.
    axis : {"x", "y", "z"}
        The gyro axis the tumble turns about.
    latitude_deg, heading_deg : float
        Latitude and the heading of Y at 0°, deg.

    Returns
    -------
    dict
        ``rate_true_dps`` (deg/s), ``fx_g``, ``fz_g`` (g): (n,) arrays.
    """
    angles = np.asarray(columns[position_column], dtype=float)
    unique = np.unique(angles)
    rotations = dict(zip(unique, tumble_orientations(len(unique), axis, heading_deg, angles_deg=unique), strict=True))
    rate, fx, fz = (np.empty(angles.size) for _ in range(3))
    for angle, rot in rotations.items():
        sel = angles == angle
        rate[sel], force = tumble_inputs(rot, latitude_deg)
        fx[sel], fz[sel] = force[0], force[2]
    return {"rate_true_dps": rate, "fx_g": fx, "fz_g": fz}


def to_si(log: Log, mapping: dict | None = None, units: str | None = None, tumble: dict | None = None) -> SILog:
    """Check a calibration log and return it in SI (see the module docstring).

    Parameters
    ----------
    log : Log
        The log; its columns are `REQUIRED` or mapped onto them.
    mapping : dict, optional
        {canonical name: the log's column}.
    units : str, optional
        The log's units (`parse_units`); by default deg/s and g.
    tumble : dict, optional
        {"column", "axis", "latitude_deg", "heading_deg"} to compute the true rate and specific force
        of a tumble log from its position column (`tumble_truth`) instead of reading them.

    Returns
    -------
    SILog
        Time (s), output and true rate (rad/s), f_x, f_z (m/s²), temperature (K): (n,) arrays each.

    Raises
    ------
    CalibrationLogError
        A missing, non-numeric or non-finite column, too few rows, clipping, mixed units.
    tfgyro.timebase.TimeBaseError
        A time column that repeats, goes back or has gaps.
    """
    path = log.where
    table = log.columns
    if tumble:
        if tumble["column"] not in table:
            raise CalibrationLogError(f"no position column '{tumble['column']}'; the log has {', '.join(table)}",
                                      file=path, column=tumble["column"])
        table = dict(table, **tumble_truth(table, tumble["column"], tumble["axis"], tumble["latitude_deg"],
                                            tumble["heading_deg"]))
    k, force_unit, gyro_unit = parse_units(units)
    mapping = dict(mapping or {})
    rows = len(next(iter(table.values()))) if table else 0
    if rows < 2:
        raise CalibrationLogError(f"the log has {rows} rows; a calibration needs data", file=path)
    columns = {}
    for name in REQUIRED:
        source = mapping.get(name, name)
        if source not in table:
            raise CalibrationLogError(f"missing column '{source}' ({name}); the log has {', '.join(table)}; map "
                                      f"{name} onto one of them", file=path, column=source, parameter="mapping",
                                      suggestion=f"{name}=COLUMN")
        values = np.asarray(table[source])
        if not np.issubdtype(values.dtype, np.number):
            raise CalibrationLogError(f"column '{source}' is not numeric", file=path, column=source)
        values = values.astype(float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise CalibrationLogError(f"column '{source}' row {bad[0] + 1} is {values[bad[0]]}; {bad.size} rows are "
                                      "NaN or infinite; remove or fill them", file=path, column=source,
                                      row=int(bad[0]) + 1)
        columns[name] = values
    check_time_base(columns["time_s"], path, mapping.get("time_s", "time_s"))
    clip = find_clipping(columns["gyro_dps"])
    if clip is not None:
        raise CalibrationLogError(f"column 'gyro_dps' is clipped at {clip.value:g} from row {clip.first + 1} "
                                  f"({clip.length} samples): the gyro's range was exceeded; remove those segments or "
                                  "lower the test's rate", file=path, column="gyro_dps", row=clip.first + 1)
    _check_units(path, columns["gyro_dps"], columns["rate_true_dps"], gyro_unit, k)
    return SILog(path, columns["time_s"], columns["gyro_dps"] * k, columns["rate_true_dps"] * DEG,
                 columns["fx_g"] * force_unit, columns["fz_g"] * force_unit, celsius_to_kelvin(columns["temp_c"]))


@dataclass
class Windows:
    """Window means of a log (SI), the standard error of each window's mean output, and dT/dt (K/s)."""

    output: np.ndarray
    rate: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    temperature: np.ndarray
    dtdt: np.ndarray
    sigma: np.ndarray
    source: list
    time: np.ndarray
    duration: float


def windows(log: SILog, seconds: float = 1.0, settle: float = 1.0) -> Windows:
    """Average a log over windows, leaving out those in which the inputs change or just changed.

    Parameters
    ----------
    log : SILog
        The log in SI.
    seconds : float
        Window length, s.
    settle : float
        Windows starting within this many seconds of a change of true rate or specific force are
        left out (the sense mode rings).

    Returns
    -------
    Windows
        The steady windows' means (SI), standard errors and times.
    """
    dt = float(np.median(np.diff(log.time)))
    per = max(2, int(round(seconds / dt)))
    count = log.time.size // per
    shape = (count, per)

    def view(a):
        return a[: count * per].reshape(shape)

    rate, fx, fz = view(log.rate), view(log.fx), view(log.fz)
    steady = (np.ptp(rate, axis=1) <= 1e-12) & (np.ptp(fx, axis=1) <= 1e-9) & (np.ptp(fz, axis=1) <= 1e-9)
    change_times = log.time[1:][(np.diff(log.rate) != 0) | (np.diff(log.fx) != 0) | (np.diff(log.fz) != 0)]
    starts = view(log.time)[:, 0]
    if change_times.size:
        last_change = np.concatenate([[-np.inf], change_times])[np.searchsorted(change_times, starts, side="right")]
        steady &= starts - last_change >= settle
    temperature = view(log.temperature).mean(axis=1)
    dtdt = np.gradient(temperature, per * dt) if count > 1 else np.zeros(count)
    out = view(log.output)
    keep = np.flatnonzero(steady)
    sigma = out[keep].std(axis=1, ddof=1) / np.sqrt(per)
    return Windows(out[keep].mean(axis=1), rate[keep].mean(axis=1), fx[keep].mean(axis=1), fz[keep].mean(axis=1),
                   temperature[keep], dtdt[keep], np.maximum(sigma, SIGMA_FLOOR), [log.name] * keep.size,
                   view(log.time).mean(axis=1)[keep] - log.time[0], float(log.time[-1] - log.time[0]))


def _check_units(path: str, gyro: np.ndarray, truth: np.ndarray, gyro_unit: str, factor: float) -> None:
    """Check that measured and true rate agree to a scale near 1 in the declared units.

    With the gyro read as rad/s (``gyro·factor``) and the truth as deg/s, a ratio near π/180 means the
    gyro holds rad/s, 3600 that it holds deg/h; 180/π that the truth holds rad/s, 1/3600 deg/h.
    """
    moving = np.abs(truth) > 1e-3 * max(np.abs(truth).max(), 1e-300)
    if moving.sum() < 3:
        return
    ratio = float(np.median(gyro[moving] * factor / (truth[moving] * DEG)))
    for expected, column, unit in ((DEG, "gyro", "rad/s"), (HOUR, "gyro", "deg/h"),
                                   (1 / DEG, "truth", "rad/s"), (1 / HOUR, "truth", "deg/h")):
        if abs(ratio / expected - 1) < 0.05:
            if column == "gyro":
                raise CalibrationLogError(f"'gyro_dps' ({gyro_unit}) is {ratio:.4g} times 'rate_true_dps' (deg/s): "
                                          f"the gyro column looks like {unit}: declare its units as gyro={unit}",
                                          file=path, column="gyro_dps", parameter="units", suggestion=f"gyro={unit}")
            raise CalibrationLogError(f"'gyro_dps' ({gyro_unit}) is {ratio:.4g} times 'rate_true_dps' (deg/s): the "
                                      f"truth column looks like {unit}: convert it to deg/s", file=path,
                                      column="rate_true_dps")
