"""Coverage of the Ferraris uncertainties on simulated triads (docs/triad-ferraris.md).

    .venv/bin/python scripts/triad_round_trip_coverage.py [SEEDS] [--no-bias-instability]

For each seed: a session of three TFGs of the simulator (`tfgyro.triad.simulate`), the Ferraris
fit, and the errors against the truth in the fit's own sigmas. Prints, per parameter group, the rms
of those normalised errors (1 for honest sigmas) and the fraction beyond 3σ.
"""

import sys

import numpy as np

from tfgyro.device import load_device
from tfgyro.triad.ferraris import ferraris
from tfgyro.triad.simulate import ferraris_session


def main(seeds: int, bias_instability: float | None) -> None:
    device = load_device("default")
    groups = ("gyro_scale", "gyro_bias", "g_sensitivity", "acc_scale", "acc_bias")
    z = {k: [] for k in groups}
    for seed in range(seeds):
        cols, truth = ferraris_session(device, seed=seed)
        parts = {n: np.flatnonzero(cols["part"] == n) for n in np.unique(cols["part"]) if n != "settle"}
        acc = np.column_stack([cols[f"acc_{a}"] for a in "xyz"])
        gyro = np.column_stack([cols[f"gyr_{a}"] for a in "xyz"])
        cal = ferraris(acc, gyro, 100.0, parts, bias_instability_dph=bias_instability)
        for k in groups:
            z[k] += list(((getattr(cal, k) - getattr(truth, k)) / cal.sigmas[k]).ravel())
    print(f"{seeds} seeds, bias instability {bias_instability} deg/h given to the fit")
    for k, values in z.items():
        values = np.abs(values)
        print(f"  {k:14s} {values.size:4d} entries: rms {np.sqrt(np.mean(values ** 2)):.2f}, "
              f"beyond 3 sigma {100 * np.mean(values > 3):.1f} %")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(int(args[0]) if args else 40, None if "--no-bias-instability" in sys.argv else 5.0)
