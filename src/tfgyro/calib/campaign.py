"""A complete simulated lab campaign: the logs a lab would record, and the truth they embody.

`run_campaign(device, folder, seed)` simulates, with noise, on the envelope method at 100 Hz:
- rate-table sweeps (CW and CCW, Z up and Z down) at three soak temperatures;
- an 8-position tumble about Y (45° steps, so f_x·f_z ≠ 0), Earth rate at the given latitude;
- a thermal ramp from the coldest to the hottest soak;
- a centrifuge run (centripetal f along X, so |f| > 1 g and f_x·f_z grows);
- a held-out rate-table and tumble log at another temperature, for checking compensation.
It writes each log as Parquet, and ``truth.json``: the coefficients the simulation embodies
(`physics.predict` at T_ref, f = 0, Ω = 0), in the calibration file's format.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import physics
from ..device import Device
from ..io import write_log
from ..sim import labtests, simulate
from ..sim.profile import concatenate
from .calfile import calibration_document

SOAKS_C = (-40.0, 25.0, 85.0)
RATES_DPS = (5.0, 20.0, 50.0, 100.0, 200.0, 300.0)


def campaign_profiles(latitude_deg: float = 45.0, quick: bool = False) -> dict:
    """The campaign's profiles by log name (durations shortened with ``quick``)."""
    dwell = 4.0 if quick else 20.0
    out = {}
    for t in SOAKS_C:
        up = labtests.rate_table(RATES_DPS, dwell=dwell, settle=1.0, temperature_c=t)
        down = labtests.rate_table(RATES_DPS, dwell=dwell, settle=1.0, temperature_c=t, specific_force=(0, 0, -1))
        out[f"rate_table_{t:+.0f}C"] = concatenate([up, down])
    out["tumble"] = labtests.tumble(8, "y", latitude_deg, dwell=3 * dwell, settle=1.0)
    out["thermal_ramp"] = labtests.thermal_ramp(SOAKS_C[0], SOAKS_C[-1], 20.0 if quick else 5.0, hold=2 * dwell)
    out["centrifuge"] = labtests.centrifuge((2.0, 4.0, 6.0), "x", dwell=2 * dwell, settle=1.0)
    held_rates = labtests.rate_table((10.0, 150.0), dwell=dwell, settle=1.0, temperature_c=50.0)
    held_tumble = labtests.tumble(8, "y", latitude_deg, dwell=dwell, settle=1.0, temperature_c=50.0)
    out["heldout"] = concatenate([held_rates, held_tumble])
    return out


def true_coefficients(device: Device, drive: str = "pll") -> dict:
    """{term: SI value} that the simulation embodies at T_ref, f = 0, Ω = 0 (the analytic model)."""
    return physics.predict(device, drive, device.reference_temperature, 0.0, 0.0, 0.0).coefficients


def run_campaign(device: Device, folder: str | Path, seed: int = 0, quick: bool = False,
                 latitude_deg: float = 45.0, progress=None, noise: bool = True) -> dict:
    """Simulate the campaign into ``folder``; return {log name: path} (truth.json beside them)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    profiles = campaign_profiles(latitude_deg, quick)
    for index, (name, profile) in enumerate(profiles.items()):
        result = simulate(device, profile, "envelope", "pll", output_rate=100.0, noise=noise, seed=seed * 1000 + index)
        path = folder / f"{name}.parquet"
        write_log(path, result.columns, result.metadata)
        paths[name] = path
        if progress:
            progress((index + 1) / len(profiles))
    truth = calibration_document(device.name, {k: (v, 0.0) for k, v in true_coefficients(device).items()},
                                 ranges=None, data=["truth: tfgyro analytic model of the simulated device"])
    (folder / "truth.json").write_text(json.dumps(truth, indent=1), encoding="utf-8")
    return paths
