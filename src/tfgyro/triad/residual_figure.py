"""The per-pose residual figure of a triad calibration (PNG or SVG, by the file's suffix).

Top: |f| − g at every static pose or face (m/s²). Bottom, multi-position: for each rotation, the
turn the calibrated gyro integrates against the angle gravity turned (held-out rotations marked);
Ferraris: the rms calibrated rate at each face (its rotations are what M_g is fitted to).
"""

from __future__ import annotations

from pathlib import Path

from ..io.files import atomic_path


def residual_figure(residuals: dict, path: str | Path, title: str) -> None:
    """Draw ``residuals`` (a `TriadCalibration.residuals`) to ``path``, written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    poses = [(k, v["gravity_error_m_s2"]) for k, v in residuals.items() if "gravity_error_m_s2" in v]
    turns = [(k, v) for k, v in residuals.items() if "gravity_error_m_s2" not in v]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), constrained_layout=True)
    top.bar(range(len(poses)), [e for _, e in poses], color="tab:blue")
    top.set_xticks(range(len(poses)), [k.replace("pose ", "") for k, _ in poses], fontsize=7)
    top.set_ylabel("|f| − g  (m/s²)")
    top.set_title(f"{title}: static poses")
    top.axhline(0, color="k", lw=0.5)
    if turns and "gravity_turn_deg" in turns[0][1]:
        errors = [100 * (v["integrated_turn_deg"] / v["gravity_turn_deg"] - 1) if v["gravity_turn_deg"] > 30
                  else float("nan") for _, v in turns]
        colors = ["tab:orange" if v.get("held_out") else "tab:green" for _, v in turns]
        bottom.bar(range(len(turns)), errors, color=colors)
        bottom.set_ylabel("integrated / gravity-seen turn − 1  (%)")
        bottom.set_title("rotations (turns over 30°; orange: held out of the fit)")
        for limit in (-0.5, 0.5):
            bottom.axhline(limit, color="tab:red", lw=0.8, ls="--")
        bottom.set_xticks(range(len(turns)), [str(i + 1) for i in range(len(turns))], fontsize=7)
    else:
        faces = [(k, v["rate_rms_deg_s"]) for k, v in residuals.items() if "rate_rms_deg_s" in v]
        bottom.bar(range(len(faces)), [r for _, r in faces], color="tab:green")
        bottom.set_xticks(range(len(faces)), [k for k, _ in faces])
        bottom.set_ylabel("rms rate at rest (°/s)")
        bottom.set_title("faces after calibration (the rotations' own-axis 360° is fitted, so not shown)")
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".").lower() or "png", dpi=110)
    plt.close(fig)
