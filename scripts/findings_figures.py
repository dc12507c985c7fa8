"""Figures of docs/physics.md §9: the simulated response to steps and slow ramps of specific force.

    .venv/bin/python scripts/findings_figures.py        (writes docs/figures/*.png, prints the numbers)

Carrier-rate simulation (noise off, PLL drive) of the matched and default devices. Each panel shows
the simulated output change (deg/h) after f_x, f_z or both change, with the analytic steady
state of tfgyro (`physics.output_rate`) and the paper's eq. (12) in its consistent reading
(`physics.paper_bias_eq12`).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from tfgyro import physics
from tfgyro.device import load_device
from tfgyro.sim import Segment, build_profile, simulate
from tfgyro.units import G, from_si

OUT = Path(__file__).resolve().parents[1] / "docs" / "figures"
LEVEL = 20.0  # g
CASES = {"f_x": ((0, 0, 1), (LEVEL, 0, 1)), "f_z": ((0, 0, 1), (0, 0, 1 + LEVEL)),
         "f_x and f_z": ((0, 0, 1), (LEVEL, 0, 1 + LEVEL))}


def predictions(device, before, after):
    """(tfgyro steady change, paper eq. (12) change), deg/h."""
    fb, fa = np.array(before) * G, np.array(after) * G
    ours = physics.output_rate(device, 0.0, 0.0, fa[0], fa[2]) - physics.output_rate(device, 0.0, 0.0, fb[0], fb[2])
    paper = physics.paper_bias_eq12(device, fa[0], fa[2]) - physics.paper_bias_eq12(device, fb[0], fb[2])
    return math.degrees(ours) * 3600, math.degrees(paper) * 3600


def run(device, before, after, ramp):
    hold = 0.3
    second = Segment(2.0 if ramp else 1.0, 0.0, after, 25.0, ramp=ramp)
    profile = build_profile([Segment(hold, 0.0, before, 25.0), second, Segment(1.5, 0.0, after, 25.0)])
    result = simulate(device, profile, "carrier", "pll")
    t, out = result.columns["time_s"], from_si(np.radians(result["gyro_dps"]), "deg/h")
    return t - hold, out - out[(t > 0.1) & (t < hold)].mean()


def figure(ramp: bool):
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), constrained_layout=True)
    kind = "ramp" if ramp else "step"
    for row, name in enumerate(("matched", "default")):
        device = load_device(name)
        for col, (label, (before, after)) in enumerate(CASES.items()):
            ax = axes[row, col]
            t, out = run(device, before, after, ramp)
            ours, paper = predictions(device, before, after)
            ax.plot(t, out, color="C0", lw=1.2, label="simulation (carrier rate)")
            ax.axhline(ours, color="C2", ls="--", label=f"tfgyro steady state: {ours:.3g} °/h")
            ax.axhline(paper, color="C3", ls=":", label=f"paper eq. (12): {paper:.3g} °/h")
            ax.set_title(f"{name}: {kind} of {label} by {LEVEL:g} g")
            ax.set_xlabel("time after the change starts (s)")
            ax.set_ylabel("output change (°/h)")
            span = max(abs(ours), abs(paper), np.max(np.abs(out))) * 1.15
            ax.set_ylim(-span, span)
            ax.legend(fontsize=7, loc="lower right")
            settled = out[t > (3.0 if ramp else 2.0)].mean()  # ≥ 10 sense time constants after the change
            print(f"{kind:4s} {name:8s} {label:12s} simulated {settled:+.4g} °/h, tfgyro {ours:+.4g} °/h, "
                  f"paper {paper:+.4g} °/h, peak |transient| {np.max(np.abs(out)):.3g} °/h")
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"specific_force_{kind}.png"
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    figure(ramp=False)
    figure(ramp=True)
