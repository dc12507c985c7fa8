"""Calibration logs: columns to SI, checks, and averaging into windows for the fit.

A log has the columns of the simulator (``time_s, gyro_dps, rate_true_dps, fx_g, fy_g, fz_g,
temp_c``) or others mapped onto them (``mapping``: canonical name → the log's column). `load_log`
checks it: required columns, finite values, strictly increasing time without gaps; each problem is
a `CalibrationLogError` naming the file, the column or row, and the fix. `windows` averages a log
over fixed windows, leaving out windows in which the true inputs change and a settle time after each
change.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..io import read_table
from ..units import G, celsius_to_kelvin

SIGMA_FLOOR = 1e-12
"""rad/s (2e-7 deg/h): the least standard error a window is given, so that the windows of a noise-free
log, whose scatter is rounding (1e-16), still weigh alike instead of over 20 decades."""
REQUIRED = ("time_s", "gyro_dps", "rate_true_dps", "fx_g", "fz_g", "temp_c")
GYRO_UNITS = {"deg/s": np.pi / 180.0, "rad/s": 1.0, "deg/h": np.pi / 180.0 / 3600.0}


class CalibrationLogError(ValueError):
    """A log that cannot be calibrated from; the message names the file, column or row, and the fix."""


@dataclass
class Log:
    """One log in SI: time (s), measured and true rate (rad/s), f_x, f_z (m/s²), temperature (K)."""

    name: str
    time: np.ndarray
    output: np.ndarray
    rate: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    temperature: np.ndarray


def parse_units(text: str | None) -> tuple[float, float, str]:
    """``gyro=deg/s|rad/s|deg/h|counts:SCALE,f=g|m/s2`` → (gyro factor to rad/s, f factor to m/s², gyro name).

    SCALE is counts per deg/s. Defaults: deg/s and g, the simulator's columns.
    """
    gyro, force, name = GYRO_UNITS["deg/s"], G, "deg/s"
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, _, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if key == "gyro" and value in GYRO_UNITS:
            gyro, name = GYRO_UNITS[value], value
        elif key == "gyro" and value.startswith("counts:"):
            try:
                scale = float(value[7:])
            except ValueError:
                scale = 0.0
            if not scale > 0:
                raise CalibrationLogError(f"--units: '{value}' needs a positive counts per deg/s, e.g. counts:16.4")
            gyro, name = GYRO_UNITS["deg/s"] / scale, value
        elif key == "f" and value in ("g", "m/s2", "m/s^2"):
            force = G if value == "g" else 1.0
        else:
            raise CalibrationLogError(f"--units: cannot read '{item}'; use gyro=deg/s|rad/s|deg/h|counts:SCALE,f=g|m/s2")
    return gyro, force, name


def tumble_truth(columns: dict, position_column: str, axis: str, latitude_deg: float, heading_deg: float) -> dict:
    """True rate (deg/s) and specific force (g) of a tumble log from its position angles (deg).

    The geometry of `sim.labtests.tumble`: Z up and Y at ``heading`` at 0°, rotated about the gyro's
    own ``axis`` by the position angle; Earth rate and +1 g up expressed in the gyro frame.
    """
    from ..sim.labtests import earth_rate_enu, tumble_orientations

    angles = np.asarray(columns[position_column], dtype=float)
    unique = np.unique(angles)
    rotations = dict(zip(unique, tumble_orientations(len(unique), axis, heading_deg, angles_deg=unique)))
    rate, fx, fz = (np.empty(angles.size) for _ in range(3))
    earth = earth_rate_enu(latitude_deg)
    for angle, rot in rotations.items():
        sel = angles == angle
        rate[sel] = (rot.T @ earth)[1]
        force = rot.T @ np.array([0.0, 0.0, 1.0])
        fx[sel], fz[sel] = force[0], force[2]
    return {"rate_true_dps": rate, "fx_g": fx, "fz_g": fz}


def load_log(path: str | Path, mapping: dict | None = None, units: str | None = None, tumble: dict | None = None) -> Log:
    """Read and check a calibration log (see the module docstring).

    tumble : {"column", "axis", "latitude_deg", "heading_deg"} to compute the true rate and specific
        force of a tumble log from its position column (`tumble_truth`) instead of reading them.
    """
    path = Path(path)
    table = read_table(path)
    if tumble:
        if tumble["column"] not in table:
            raise CalibrationLogError(f"{path}: no position column '{tumble['column']}'; the log has {', '.join(table)}")
        table = dict(table, **tumble_truth(table, tumble["column"], tumble["axis"], tumble["latitude_deg"],
                                            tumble["heading_deg"]))
    k, force_unit, gyro_unit = parse_units(units)
    mapping = dict(mapping or {})
    rows = len(next(iter(table.values()))) if table else 0
    if rows < 2:
        raise CalibrationLogError(f"{path}: the log has {rows} rows; a calibration needs data")
    columns = {}
    for name in REQUIRED:
        source = mapping.get(name, name)
        if source not in table:
            raise CalibrationLogError(f"{path}: missing column '{source}' ({name}); the log has "
                                      f"{', '.join(table)}; map it with --map {name}=COLUMN")
        values = np.asarray(table[source])
        if not np.issubdtype(values.dtype, np.number):
            raise CalibrationLogError(f"{path}: column '{source}' is not numeric")
        values = values.astype(float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise CalibrationLogError(f"{path}: column '{source}' row {bad[0] + 1} is {values[bad[0]]}; "
                                      f"{bad.size} rows are NaN or infinite; remove or fill them")
        columns[name] = values
    n = columns["time_s"].size
    if n < 2:
        raise CalibrationLogError(f"{path}: the log has {n} rows; a calibration needs data")
    step = np.diff(columns["time_s"])
    if np.any(step <= 0):
        row = int(np.flatnonzero(step <= 0)[0]) + 2
        what = "repeats" if step[row - 2] == 0 else "goes back"
        raise CalibrationLogError(f"{path}: time {what} at row {row} (t = {columns['time_s'][row - 1]:g} s); "
                                  "rows must be in time order, each once")
    nominal = float(np.median(step))
    gaps = np.flatnonzero(step > 1.5 * nominal)
    if gaps.size:
        row = int(gaps[0]) + 2
        raise CalibrationLogError(f"{path}: a gap of {step[gaps[0]]:g} s before row {row} (the sample interval is "
                                  f"{nominal:g} s); {gaps.size} gaps; split the log at gaps")
    _check_saturation(path, columns["gyro_dps"])
    _check_units(path, columns["gyro_dps"], columns["rate_true_dps"], gyro_unit, k)
    truth = GYRO_UNITS["deg/s"]
    return Log(path.name, columns["time_s"], columns["gyro_dps"] * k, columns["rate_true_dps"] * truth,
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


def windows(log: Log, seconds: float = 1.0, settle: float = 1.0) -> Windows:
    """Average ``log`` over windows of ``seconds``, leaving out windows where the true rate or
    specific force change, and those within ``settle`` s after a change (the sense mode rings)."""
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


SATURATION_RUN = 10
"""This many consecutive samples at the log's extreme gyro value mark it as clipped (saturated)."""


def _check_saturation(path: Path, gyro: np.ndarray) -> None:
    """A gyro stuck at its extreme value for SATURATION_RUN samples or more, while it is noisy
    elsewhere, has clipped. (A noise-free log is flat everywhere: no clipping can be told.)"""
    chunks = gyro[: (gyro.size // SATURATION_RUN) * SATURATION_RUN].reshape(-1, SATURATION_RUN)
    if chunks.size == 0 or np.median(np.ptp(chunks, axis=1)) == 0:
        return
    for extreme in (gyro.max(), gyro.min()):
        at = gyro == extreme
        if at.sum() < SATURATION_RUN or np.ptp(gyro) == 0:
            continue
        edges = np.flatnonzero(np.diff(np.concatenate([[0], at.astype(np.int8), [0]])))
        runs = edges[1::2] - edges[::2]
        if runs.max() >= SATURATION_RUN:
            first = int(edges[::2][np.argmax(runs)]) + 1
            raise CalibrationLogError(f"{path}: column 'gyro_dps' is clipped at {extreme:g} from row {first} "
                                      f"({int(runs.max())} samples): the gyro's range was exceeded; remove those "
                                      "segments or lower the test's rate")


def _check_units(path: Path, gyro: np.ndarray, truth: np.ndarray, gyro_unit: str, factor: float) -> None:
    """Measured and true rate in the declared units must agree to a scale near 1; a ratio near 57.3
    or 3600 means a column is in other units than declared."""
    moving = np.abs(truth) > 1e-3 * max(np.abs(truth).max(), 1e-300)
    if moving.sum() < 3:
        return
    ratio = float(np.median(gyro[moving] * factor / np.radians(truth[moving])))
    for expected, hint in ((np.pi / 180, "the gyro column looks like rad/s: give --units gyro=rad/s"),
                         (1 / 3600.0, "the gyro column looks like deg/h: give --units gyro=deg/h"),
                         (180 / np.pi, "the truth column looks like rad/s: convert it to deg/s"),
                         (3600.0, "the truth column looks like deg/h: convert it to deg/s")):
        if abs(ratio / expected - 1) < 0.05:
            raise CalibrationLogError(f"{path}: 'gyro_dps' ({gyro_unit}) is {ratio:.4g} times 'rate_true_dps' "
                                      f"(deg/s): the columns are in different units; {hint}")
