"""The calibration round trip over 20 seeds: coverage of the stated 3σ, and compensation of a held-out log.

    .venv/bin/python benchmarks/bench_calibration.py [SEEDS]     (or: make bench)

For each seed: `run_campaign` (the full campaign, noise on) → `calibrate` (generalised least squares
with the device's noise covariance) → compensation of the held-out log. Prints the share of
coefficient estimates within 1, 2, 3 of their σ of the truth, per term and overall, and the
held-out RMS error against rate_true_dps before and after compensation (samples, and 1 s means).
"""

import sys
import time

import numpy as np

from tfgyro import calibrate, load_device, run_campaign


def steady_rms(t, truth, error, average):
    changes = t[1:][np.diff(truth) != 0]
    last = np.concatenate([[-np.inf], changes])[np.searchsorted(changes, t, side="right")]
    keep = np.flatnonzero(t - last >= 1.0)
    if average:  # 1 s means (100 samples) of steady stretches
        keep = keep[: (keep.size // 100) * 100].reshape(-1, 100)
        keep = keep[np.all(np.diff(keep, axis=1) == 1, axis=1)]
        return float(np.sqrt(np.mean(error[keep].mean(axis=1) ** 2)))
    return float(np.sqrt(np.mean(error[keep] ** 2)))


def main(seeds: int) -> None:
    device = load_device("default")
    z, gains, start = {}, [], time.perf_counter()
    for seed in range(seeds):
        campaign = run_campaign(device, seed)
        cal = calibrate(campaign.fit_logs)
        truth = campaign.truth.coefficients
        for name, c in cal.coefficients.items():
            z.setdefault(name, []).append((c.value - (truth[name].value if name in truth else 0.0)) / c.sigma)
        after = cal.compensate(campaign.heldout)
        t, truth_rate = after["time_s"], after["rate_true_dps"]
        gains.append([steady_rms(t, truth_rate, after["gyro_dps"] - truth_rate, avg) /
                      steady_rms(t, truth_rate, after["gyro_comp_dps"] - truth_rate, avg) for avg in (False, True)])
    allz = np.abs(np.concatenate([np.array(v) for v in z.values()]))
    print(f"{seeds} seeds ({time.perf_counter() - start:.0f} s): {allz.size} estimates, within 1σ "
          f"{np.mean(allz <= 1):.1%}, 2σ {np.mean(allz <= 2):.1%}, 3σ {np.mean(allz <= 3):.1%} "
          "(Gaussian: 68.3 %, 95.4 %, 99.7 %)")
    for name, values in z.items():
        v = np.abs(np.array(values))
        print(f"  {name:15s} within 3σ in {np.mean(v <= 3):.0%} of seeds, largest |z| {v.max():.2f}")
    g = np.array(gains)
    print(f"held-out compensation, RMS error before/after: samples {g[:, 0].min():.1f}–{g[:, 0].max():.1f}×, "
          f"1 s means {g[:, 1].min():.1f}–{g[:, 1].max():.1f}×")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
