"""The report of a calibration: what physics predicts, what the lab identified, what compensation removed, what noise is left, and where the paper's model holds.

`build_report(out, cal, logs=…, device=…, truth=…, static=…)` writes ``out`` (one self-contained
HTML file). Every figure is drawn from the `Log` objects and the `Calibration` it is given; which
figure a log gets follows its test kind (`Log.test`: its metadata, else what its columns show), never
its file name. Truth columns appear only when a truth calibration is given (simulated data).
"""

from __future__ import annotations

import math

import numpy as np

from .. import __version__, physics
from ..allan_analysis import analyse
from ..calib.logs import to_si, windows
from ..errormodel import TERMS, evaluate, invert
from ..units import G, from_si, kelvin_to_celsius
from .allan_figure import draw_allan
from .html import Report, figure_png, pyplot


def summary_rows(cal, device=None, truth=None) -> list[list]:
    """Return the rows of the summary table: term, predicted, identified, ±σ, truth, IEEE 1431 name, unit.

    Parameters
    ----------
    cal : tfgyro.calib.Calibration
        The calibration.
    device : tfgyro.device.Device, optional
        For the predicted column.
    truth : tfgyro.calib.Calibration, optional
        For the truth column (simulated data).

    Returns
    -------
    list of list of str
        One row per term of `TERMS`.
    """
    predicted = physics.predict(device, "pll", device.reference_temperature, 0.0, 0.0, 0.0).coefficients if device else {}
    rows = []
    identified_terms = cal.coefficients
    truth_terms = truth.coefficients if truth is not None else {}
    for name, term in TERMS.items():
        entry = identified_terms.get(name)
        identified = f"{entry.value:.6g}" if entry else "not identified"
        sigma = f"{entry.sigma:.3g}" if entry else ""
        pred = f"{from_si(predicted[name], term.unit):.6g}" if name in predicted else "—"
        row = [name, pred, identified, sigma]
        if truth is not None:
            t = truth_terms.get(name)
            row.append(f"{t.value:.6g}" if t else "0")
        rows += [row + [term.ieee1431, term.unit]]
    return rows


def _sf_vs_temperature(parts, cal):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    c, t_ref = cal.coefficients_si, cal.reference_temperature_c
    temps, ks = [], []
    for w in parts:
        moving = np.abs(w.rate) > math.radians(5.0)
        if moving.sum() < 4:
            continue
        slope = np.polyfit(w.rate[moving], w.output[moving], 1)[0]
        temps.append(float(kelvin_to_celsius(np.mean(w.temperature[moving]))))
        ks.append((slope - 1.0) * 1e6)
    grid = np.linspace(-45, 90, 100)
    model = (evaluate(c, math.radians(1.0), grid - t_ref, 0.0, G) - evaluate(c, 0.0, grid - t_ref, 0.0, G)) / math.radians(1.0)
    ax.plot(grid, (model - 1.0) * 1e6, "-", color="C1", label="calibrated model (f_z = 1 g)")
    ax.plot(temps, ks, "o", color="C0", label="rate-table runs (measured)")
    ax.set_xlabel("temperature (°C)")
    ax.set_ylabel("scale-factor error (ppm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return figure_png(fig)


def _bias_vs_f(tumble, cal):
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), constrained_layout=True)
    c, t_ref = cal.coefficients_si, cal.reference_temperature_c
    bias = from_si(tumble.output - tumble.rate, "deg/h")
    dT = kelvin_to_celsius(tumble.temperature) - t_ref
    for ax, (values, label) in zip(axes[:2], ((tumble.fx, "f_x"), (tumble.fz, "f_z")), strict=True):
        ax.plot(values / G, bias, ".", ms=3, color="C0", label="tumble windows (measured)")
        # f_x and f_z change together around the tumble: the model at each window's own (f_x, f_z)
        model = from_si(evaluate(c, 0.0, dT, tumble.fx, tumble.fz), "deg/h")
        ax.plot(values / G, model, "x", ms=6, color="C1", label="calibrated model at the same (f_x, f_z)")
        ax.set_xlabel(f"{label} (g)")
        ax.set_ylabel("bias (deg/h)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fx, fz = np.meshgrid(np.linspace(-6, 6, 61), np.linspace(-6, 6, 61))
    surface = from_si(evaluate(c, 0.0, 0.0, fx * G, fz * G) - evaluate(c, 0.0, 0.0, 0.0, 0.0), "deg/h")
    mesh = axes[2].contourf(fx, fz, surface, levels=20, cmap="RdBu_r")
    fig.colorbar(mesh, ax=axes[2], label="bias change (deg/h)")
    axes[2].set_xlabel("f_x (g)")
    axes[2].set_ylabel("f_z (g)")
    axes[2].set_title("calibrated bias over f_x, f_z", fontsize=9)
    return figure_png(fig)


def _before_after(parts, cal, title):
    """Residual against the true rate, before and after compensation, per window."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    c, t_ref = cal.coefficients_si, cal.reference_temperature_c
    for w in parts:
        dT = kelvin_to_celsius(w.temperature) - t_ref
        comp = invert(c, w.output, dT, w.fx, w.fz, w.dtdt)
        ax.plot(np.degrees(w.rate), from_si(w.output - w.rate, "deg/h"), ".", ms=3, color="C3")
        ax.plot(np.degrees(w.rate), from_si(comp - w.rate, "deg/h"), ".", ms=3, color="C2")
    ax.plot([], [], ".", color="C3", label="before compensation")
    ax.plot([], [], ".", color="C2", label="after compensation")
    ax.set_xlabel("true rate (deg/s)")
    ax.set_ylabel("output − true rate (deg/h)")
    ax.set_yscale("symlog", linthresh=10.0)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return figure_png(fig)


def _ramp(ramp_log, cal):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    c, t_ref = cal.coefficients_si, cal.reference_temperature_c
    w = windows(ramp_log, 1.0, settle=0.0)
    dT = kelvin_to_celsius(w.temperature) - t_ref
    comp = invert(c, w.output, dT, w.fx, w.fz, w.dtdt)
    minutes = np.arange(w.output.size) / 60.0
    ax.plot(minutes, from_si(w.output - w.rate, "deg/h"), color="C3", lw=1, label="before compensation")
    ax.plot(minutes, from_si(comp - w.rate, "deg/h"), color="C2", lw=1, label="after compensation")
    twin = ax.twinx()
    twin.plot(minutes, kelvin_to_celsius(w.temperature), color="0.6", lw=0.8, ls="--")
    twin.set_ylabel("temperature (°C)", color="0.4")
    ax.set_xlabel("time (min)")
    ax.set_ylabel("output − true rate, 1 s means (deg/h)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return figure_png(fig)


def _allan(raw, comp, fs):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.2, 4.8), constrained_layout=True)
    summary = {}
    for data, name, color in ((raw, "raw", "C3"), (comp, "compensated", "C0")):
        a = analyse(data, fs=fs, what=f"{name} static log")
        summary[name] = a.noise
        if name == "compensated":
            draw_allan(ax, a.result, a.low, a.high, a.fit, a.noise, "deg/s", label="compensated static log")
        else:
            ax.loglog(a.result.tau, a.result.deviation, "s--", color=color, ms=3, lw=0.8, label="raw static log")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("Allan deviation of the static log", fontsize=9)
    return figure_png(fig), summary


def _paper_comparison(device):
    from ..sim import Segment, build_profile, simulate

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    before, after = (0.0, 0.0, 1.0), (0.0, 0.0, 21.0)
    profile = build_profile([Segment(0.3, 0.0, before), Segment(1.2, 0.0, after)])
    run = simulate(device, profile, "carrier", "pll")
    t, out = run["time_s"] - 0.3, from_si(np.radians(run["gyro_dps"]), "deg/h")
    out = out - out[(t > -0.2) & (t < 0)].mean()
    ours = float(from_si(physics.output_rate(device, 0.0, 0.0, 0.0, 21 * G) - physics.output_rate(device, 0.0, 0.0, 0.0, G),
                         "deg/h"))
    paper = float(from_si(physics.paper_bias_eq12(device, 0.0, 21 * G) - physics.paper_bias_eq12(device, 0.0, G), "deg/h"))
    ax.plot(t, out, color="C0", lw=1, label="simulation (carrier rate)")
    ax.axhline(ours, color="C2", ls="--", label=f"tfgyro steady state: {ours:.3g} deg/h")
    ax.axhline(paper, color="C3", ls=":", label=f"paper eq. (12): {paper:.3g} deg/h")
    ax.set_xlabel("time after a 20 g step of f_z (s)")
    ax.set_ylabel("output change (deg/h)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return figure_png(fig), ours, paper


def build_report(out, cal, logs=(), device=None, truth=None, static=None, paper_figure: bool = True) -> dict:
    """Write the report of a calibration to ``out``; return the numbers it shows (for cross-checks).

    Parameters
    ----------
    out : str or pathlib.Path
        The HTML file, written atomically.
    cal : tfgyro.calib.Calibration
        The calibration.
    logs : sequence of Log
        The calibration logs to plot; each gets the figures of its test kind (`Log.test`).
    device : tfgyro.device.Device, optional
        For the predicted column and the paper comparison.
    truth : tfgyro.calib.Calibration, optional
        The truth of a simulated campaign.
    static : Log, optional
        A compensated static log (``gyro_dps``, ``gyro_comp_dps``, ``time_s``; ``rate_true_dps`` where
        known) for the noise section.
    paper_figure : bool
        Draw the paper comparison (needs ``device``; simulates 1.5 s at the carrier rate).

    Returns
    -------
    dict
        ``summary`` (the table's rows) and ``noise`` (the noise terms, raw and compensated).

    Examples
    --------
    >>> build_report("report.html", cal, campaign.fit_logs, device, campaign.truth)  # doctest: +SKIP
    """
    report = Report(f"tfgyro report: {cal.device}",
                    f"calibration {cal.source}, created {cal.created}; tfgyro {__version__}")
    report.heading("Summary: the error model")
    header = ["coefficient", "predicted from physics", "identified", "± σ"] + (["truth"] if truth else []) + \
             ["IEEE 1431", "unit"]
    rows = summary_rows(cal, device, truth)
    report.table(header, rows, table_id="summary")
    for line in cal.not_identifiable:
        report.paragraph("Not identifiable: " + line)
    fit = cal.summary
    report.paragraph(f"Fit: {fit.get('method', '')}; {fit.get('windows', '?')} windows; residual "
                     f"{fit.get('residual_rms_deg_h', float('nan')):.3g} deg/h rms.")
    fitted = [log for log in logs if log.metadata.get("role") != "heldout"]
    by_kind: dict[str, list] = {}
    for log in fitted:
        by_kind.setdefault(log.test, []).append(log)
    rate_parts = [windows(to_si(log)) for log in by_kind.get("rate_table", [])]
    if rate_parts:
        report.heading("Scale factor versus temperature")
        report.figure(_sf_vs_temperature(rate_parts, cal), "Scale-factor error of each rate-table run against "
                      "the calibrated model (ppm against °C).")
        report.heading("Rate-table residuals before and after compensation")
        report.figure(_before_after(rate_parts, cal, "rate tables, 1 s windows"),
                      "Output minus true rate (deg/h, symmetric log scale) against the true rate (deg/s).")
    if by_kind.get("tumble"):
        report.heading("Bias versus specific force")
        report.figure(_bias_vs_f(windows(to_si(by_kind["tumble"][0])), cal), "Bias (deg/h) against f_x and f_z (g) "
                      "in the tumble, with the calibrated model; right: the calibrated bias surface over f_x and f_z.")
    if by_kind.get("thermal_ramp"):
        report.heading("Thermal ramp before and after compensation")
        report.figure(_ramp(to_si(by_kind["thermal_ramp"][0]), cal), "Output minus true rate (1 s means, deg/h) "
                      "through the thermal ramp; dashed: temperature (°C).")
    shown = {"summary": rows}
    if static is not None:
        report.heading("Noise left after compensation")
        raw, comp = static["gyro_dps"], static["gyro_comp_dps"]
        if "rate_true_dps" in static and np.ptp(static["rate_true_dps"]) > 0:
            truth_rate = np.asarray(static["rate_true_dps"])
            raw, comp = raw - truth_rate, comp - truth_rate
        # a constant true rate (Earth rate, or none) is left in: Allan deviations do not see a constant, and
        # the columns of a long log (memory-mapped) are then analysed without a copy
        png, summary = _allan(raw, comp, static.fs)
        report.figure(png, "Overlapping Allan deviation (deg/s) of the raw and compensated static log, with the "
                      "fitted noise terms and their 68.3 % confidence band.")
        report.table(["noise term", "raw", "compensated", "unit"],
                     [[k, f"{summary['raw'][k]['value']:.4g}", f"{summary['compensated'][k]['value']:.4g}",
                       summary['compensated'][k]['unit']] for k in summary["raw"]], table_id="noise")
        shown["noise"] = summary
        report.paragraph("On a static log at one temperature compensation removes the constant bias, which the "
                         "Allan deviation does not see: the noise left is the gyro's own, and its terms are the same "
                         "before and after.")
    if paper_figure and device is not None:
        report.heading("Where the paper's model holds")
        png, ours, paper = _paper_comparison(device)
        report.figure(png, "Simulated response to a 20 g step of f_z against tfgyro's steady state and the "
                      "paper's eq. (12) (docs/physics.md §9).")
        report.paragraph(f"After the sense mode's ringing the simulation settles at {ours:.3g} deg/h, tfgyro's "
                         f"prediction, not at the paper's {paper:.3g} deg/h.")
    report.write(out)
    return shown
