"""tfgyro's noise terms beside allan_variance_ros's method on the same real record (docs/robotics.md).

    .venv/bin/python scripts/robotics_comparison.py [LOG.csv.gz]   (default: the ADIS16405 log in ../shared)

allan_variance_ros (ori-drs; its C++ computer and scripts/analysis.py, read to learn the method, none
of its code used) does, in words:
- the non-overlapping Allan deviation at τ = 0.1·k s, k = 1 … 9999, each τ's bins of
  int(τ·rate) samples laid from the first sample;
- the white noise: a line of slope −1/2 fitted in log-log (unweighted) to the points with τ < 10 s,
  read at τ = 1 s; the random walk: a line of slope +1/2 fitted to *all* points, read at τ = 3 s;
  the bias instability: the smallest deviation (not divided by 0.664);
- Kalibr's file: the largest of the three axes of each.
This script implements that description and prints both methods' figures on the gyro and
accelerometer axes of a record, as a Markdown table.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from tfgyro import analyse
from tfgyro.io.readers import read_table

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "adis16405" / "adis_16405_imu1.csv.gz"
DEG, G = math.pi / 180, 9.80665


def nonoverlapping_deviation(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """τ = 0.1·k s (k = 1 … 9999) and the non-overlapping Allan deviation there, bins of int(τ·fs) samples."""
    total = np.concatenate([[0.0], np.cumsum(x)])
    taus, devs = [], []
    for k in range(1, 10000):
        tau = k * 0.1
        m = int(tau * fs)
        bins = len(x) // m
        if m < 1 or bins < 3:
            continue
        means = np.diff(total[::m][:bins + 1]) / m
        taus.append(tau)
        devs.append(math.sqrt(0.5 * np.mean(np.diff(means) ** 2)))
    return np.array(taus), np.array(devs)


def line_at(tau: np.ndarray, dev: np.ndarray, slope: float, at: float) -> float:
    """The deviation at ``at`` of the line of fixed ``slope`` fitted (unweighted) in log-log."""
    offset = float(np.mean(np.log(dev) - slope * np.log(tau)))
    return math.exp(slope * math.log(at) + offset)


def avr_method(x: np.ndarray, fs: float) -> dict:
    tau, dev = nonoverlapping_deviation(x, fs)
    white = tau < 10.0
    return {"white": line_at(tau[white], dev[white], -0.5, 1.0), "walk": line_at(tau, dev, 0.5, 3.0),
            "instability": float(dev.min()), "points": int(tau.size)}


def main() -> int:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else SHARED
    if not path.is_file():
        print(f"{path}: absent (the ADIS16405 log is CC BY-NC-SA and not vendored)")
        return 1
    table = read_table(path)
    fs = 100.0
    rows = []
    timings = {"tfgyro": 0.0, "avr": 0.0}
    for column, unit, to_si in (("gyro_x", "deg/s", DEG), ("gyro_y", "deg/s", DEG), ("gyro_z", "deg/s", DEG),
                                ("acc_x", "g", G), ("acc_y", "g", G), ("acc_z", "g", G)):
        x = np.asarray(table[column], dtype=float)
        start = time.perf_counter()
        ours = analyse(x, fs=fs, unit=unit)
        timings["tfgyro"] += time.perf_counter() - start
        start = time.perf_counter()
        theirs = avr_method(x, fs)
        timings["avr"] += time.perf_counter() - start
        fit = ours.fit
        assert fit is not None
        n, k = fit.values["angle_random_walk"] * to_si, fit.values["rate_random_walk"] * to_si
        sn, sk = fit.sigmas["angle_random_walk"] * to_si, fit.sigmas["rate_random_walk"] * to_si
        b = ours.noise["bias_instability"]
        floor = ours.minimum["deviation"]["value"]
        rows.append((column, f"{n:.4g} ± {sn:.1g}", f"{theirs['white'] * to_si:.4g}", f"{k:.3g} ± {sk:.1g}",
                     f"{theirs['walk'] * to_si:.3g}", f"{b['value']:.3g} ± {b['sigma']:.1g} {b['unit']}",
                     f"{floor:.3g} {b['unit']}"))
    print(f"{path.name}: {len(x)} samples at {fs:g} Hz")
    print("| axis | noise density, tfgyro (SI/√Hz) | allan_variance_ros | random walk, tfgyro (SI/√Hz·s⁻¹) | "
          "allan_variance_ros | bias instability B, tfgyro | allan_variance_ros (the minimum) |")
    print("|---|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print(f"analysis time over the six columns: tfgyro {timings['tfgyro']:.2f} s, the method above "
          f"{timings['avr']:.2f} s (Python, numpy)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
