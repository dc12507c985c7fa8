"""The whole job on one device: campaign → calibration → compensation → noise → report.

`run_demo(device, folder, seed, quick, say)` simulates the lab campaign (`calib.campaign`) and a
long static run, calibrates, compensates the held-out and static logs, analyses the noise left and
writes ``folder/report.html`` last, so an interrupted demo leaves no report that looks complete.
"""

from __future__ import annotations

from pathlib import Path

from .calib.calfile import load_calibration
from .calib.campaign import run_campaign
from .calib.compensation import compensate_log
from .calib.procedure import calibrate
from .io import atomic_path, read_table, write_log
from .report.build import build_report
from .sim import labtests, simulate

FIT_LOGS = ("rate_table_-40C", "rate_table_+25C", "rate_table_+85C", "tumble", "thermal_ramp", "centrifuge")


def run_demo(device, folder: str | Path, seed: int = 0, quick: bool = False, say=print) -> dict:
    """Run every stage into ``folder``; return the paths written."""
    import json

    folder = Path(folder)
    logs = folder / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    say("1/5 simulating the lab campaign (rate tables at 3 soaks, tumble, thermal ramp, centrifuge)")
    run_campaign(device, logs, seed, quick)
    say("2/5 simulating a static run for the noise analysis")
    static = simulate(device, labtests.static(600.0 if quick else 3600.0, latitude_deg=45.0), "envelope",
                      output_rate=100.0, noise=True, seed=seed * 1000 + 99)
    write_log(logs / "static.parquet", static.columns, static.metadata)
    say("3/5 calibrating")
    _, doc = calibrate([logs / f"{n}.parquet" for n in FIT_LOGS])
    cal_path = folder / "calibration.json"
    with atomic_path(cal_path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1), encoding="utf-8")
    cal = load_calibration(cal_path)
    say("4/5 compensating the held-out and static logs")
    compensate_log(logs / "heldout.parquet", cal, logs / "heldout_compensated.parquet")
    compensate_log(logs / "static.parquet", cal, logs / "static_compensated.parquet")
    say("5/5 analysing the noise left and writing the report")
    static_comp = read_table(logs / "static_compensated.parquet")
    truth_rate = static_comp["rate_true_dps"]
    report = folder / "report.html"
    shown = build_report(report, cal_path, [logs / f"{n}.parquet" for n in FIT_LOGS] + [logs / "heldout.parquet"],
                         device, logs / "truth.json", static_comp["gyro_dps"] - truth_rate,
                         static_comp["gyro_comp_dps"] - truth_rate, 100.0)
    return {"report": report, "calibration": cal_path, "logs": logs, "shown": shown}
