"""The calibration certificate: what was calibrated, under which conditions, what was found with which confidence, how it holds on data the fit never saw, and whether the unit meets its specification.

`build_report(out, cal, logs=…, device=…, truth=…, static=…, spec=…, serial=…, pdf=…)` writes
``out`` (one self-contained HTML file, printable) and, given ``pdf``, the same certificate printed
by headless Chromium. Every figure and table is drawn from the `Log` objects and the `Calibration`
it is given. Which figure a log gets follows its test kind (`Log.test`: its metadata, else what its
columns show), never its file name. The held-out logs are those whose metadata say
``role = "heldout"``. Truth columns appear only when a truth calibration is given (simulated data).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import physics
from .._version import __version__
from ..calib.logs import to_si
from ..calib.windows import windows
from . import figures
from .certificate import (
    SIGNIFICANCE,
    UNCERTAIN_Z,
    cause_rows,
    coefficient_entries,
    condition_rows,
    identity_rows,
    spec_check,
)
from .html import Report
from .validation import BLOCK_WINDOWS, validate

__all__ = ["build_report", "coefficient_rows"]


def _number(value: float, digits: str = ".4g") -> str:
    return f"{value:{digits}}" if math.isfinite(value) else "—"


def coefficient_rows(entries, with_prediction: bool, with_truth: bool) -> tuple[list[str], list[list], list[list]]:
    """Return the coefficient table: header, rows and each cell's CSS class.

    A term the fit kept gets its value, σ, significance (p of the t test that it is zero) and its
    distance to the prediction and to the truth in σ; a term without a value says why.
    """
    header = ["coefficient", "value", "± σ", "unit", "significant"] + \
             (["predicted", "(identified − predicted)/σ"] if with_prediction else []) + \
             (["truth", "(identified − truth)/σ"] if with_truth else [])
    rows, classes = [], []
    for e in entries:
        if e.status == "identified":
            p = f"p = {e.p_value:.2g}" if e.p_value > 0 else "p < 1e-300"
            flag = f"{'yes' if e.significant else 'no'}, {p}" if math.isfinite(e.p_value) else "p not recorded"
            row = [e.term, _number(e.value, ".6g"), _number(e.sigma, ".3g"), e.unit, flag]
            cells = ["", "", "", "", "pass" if e.significant else "muted"]
        else:
            row = [e.term, e.status, "", e.unit, e.reason]
            cells = ["", "muted", "", "", "text"]
        if with_prediction:
            row += [_number(e.predicted, ".4g"), _number(e.z_predicted, "+.2f")]
            cells += ["", ""]
        if with_truth:
            row += [_number(e.truth, ".4g"), _number(e.z_truth, "+.2f")]
            cells += ["", ""]
        rows.append(row)
        classes.append(cells)
    return header, rows, classes


def _noise(static):
    """Return the static log's Allan figure and noise terms, raw and compensated, less a true rate that moves."""
    raw, comp = static["gyro_dps"], static["gyro_comp_dps"]
    if "rate_true_dps" in static and np.ptp(static["rate_true_dps"]) > 0:
        truth_rate = np.asarray(static["rate_true_dps"])
        raw, comp = raw - truth_rate, comp - truth_rate
    # a constant true rate (Earth rate, or none) is left in: Allan deviations do not see a constant, and
    # the columns of a long log (memory-mapped) are then analysed without a copy
    return figures.allan(raw, comp, static.fs)


def _likely_causes(report: Report, doc: dict, failed: list[str]) -> None:
    report.heading("Likely causes", anchor="causes")
    rows = cause_rows(doc, failed)
    fit = doc["fit"]
    if rows:
        report.table(["parameter", "design ± prior σ", "found ± σ", "from design (prior σ)", "unit", "carried by"],
                     rows, table_id="causes", classes=[["text", "", "", "", "", "text"]] * len(rows))
    report.paragraph(
        f"The device's parameters that explain the identified coefficients ({doc['method']}; the design's tolerances "
        f"as priors). Listed are those the calibration identifies, their posterior σ at most half the prior's, "
        f"furthest from design first; a group is a combination of parameters seen only together. "
        + ("None is identified: the coefficients do not point at a physical cause. " if not rows else "")
        + ("The model does not explain these coefficients (χ² p value "
           f"{fit['p_value']:.2g}): the causes are the nearest the design's parameters come. " if not fit["explained"]
           else "") + "tfgyro diagnose CAL.json gives every parameter.")


def build_report(out, cal, logs=(), device=None, truth=None, static=None, paper_figure: bool = True, spec=None,
                 serial: str | None = None, pdf=None, diagnosis=None) -> dict:
    """Write the calibration certificate to ``out`` (and ``pdf``); return the numbers it shows.

    Parameters
    ----------
    out : str or pathlib.Path
        The HTML file, written atomically.
    cal : tfgyro.calib.Calibration
        The calibration.
    logs : sequence of Log
        The calibration logs, and the held-out logs (``role = "heldout"``); each gets the figures of
        its test kind (`Log.test`).
    device : tfgyro.device.Device, optional
        For the identity, the predicted column and the paper comparison.
    truth : tfgyro.calib.Calibration, optional
        The truth of a simulated campaign.
    static : Log, optional
        A compensated static log (``gyro_dps``, ``gyro_comp_dps``, ``time_s``; ``rate_true_dps`` where
        known) for the noise section.
    paper_figure : bool
        Draw the paper comparison (needs ``device``; simulates 1.5 s at the carrier rate).
    spec : tfgyro.report.spec.Spec, optional
        The specification; its verdict stands at the top.
    serial : str, optional
        The unit's serial number.
    pdf : str or pathlib.Path, optional
        Also print the certificate to this PDF (headless Chromium, A4).
    diagnosis : tfgyro.diagnosis.Diagnosis, optional
        The unit's diagnosis: a unit that fails a limit gets a "Likely causes" section from it.

    Returns
    -------
    dict
        ``entries`` (the coefficients), ``validation`` (the held-out logs' residuals or None), ``noise``
        (raw and compensated noise terms, where a static log is given), ``verdict`` (PASS, FAIL,
        INCOMPLETE, or None without a spec) and ``spec`` (its rows).

    Examples
    --------
    >>> build_report("report.html", cal, campaign.fit_logs, device, campaign.truth)  # doctest: +SKIP
    """
    predicted = physics.predict(device, "pll", device.reference_temperature, 0.0, 0.0, 0.0).coefficients \
        if device is not None else None
    entries = coefficient_entries(cal, predicted, truth)
    heldout = [log for log in logs if log.metadata.get("role") == "heldout"]
    validation = validate(heldout, cal) if heldout else None
    check = spec_check(spec, entries, validation.residuals() if validation else None) if spec is not None else None
    shown = {"entries": entries, "validation": validation, "verdict": check.verdict if check else None,
             "spec": check.rows if check else None}
    noise_png, noise = _noise(static) if static is not None else (None, None)

    title = f"Calibration certificate: {cal.device}" + (f", serial {serial}" if serial else "")
    report = Report(title, f"calibration {cal.source}, created {cal.created}; tfgyro {__version__}")
    if check is not None:
        failed = sum(r.result.startswith("fail") for r in check.rows)
        unverified = sum(r.result == "not verified" for r in check.rows)
        report.verdict(f"Verdict: {check.verdict} against {Path(check.source).name} ({len(check.rows)} limits; {failed} failed, "
                       f"{unverified} not verified)", check.verdict)
    else:
        report.verdict("Verdict: none (no specification given: a SPEC.toml of limits gives one, docs/report.md)", "NONE")

    report.heading("Identity", anchor="identity")
    identity = identity_rows(cal, device, serial)
    report.table(["field", "value"], identity, table_id="identity", classes=[["", "text"]] * len(identity))
    report.heading("Test conditions", anchor="conditions")
    report.table(["log", "test", "duration", "rates", "temperature", "f_x", "f_z", "sample rate", "origin"],
                 condition_rows(logs), table_id="conditions")
    report.paragraph("Rates are the true (table) rates; a static log's rate is Earth's. Held-out logs are not "
                     "fitted: they check the result (\"Validation on the held-out logs\").")

    if check is not None:
        report.heading("Specification", anchor="specification")
        report.table(["quantity", "limit", "found", "result", "note"],
                     [[r.quantity, r.limit, r.value, r.result, r.note] for r in check.rows], table_id="spec",
                     classes=[["", "", "", "fail" if r.result.startswith("fail") else
                               ("muted" if r.result == "not verified" else "pass"), "text"] for r in check.rows])
        report.paragraph(f"Decision rule: simple acceptance, a value inside its limits passes. 'Uncertain' marks a "
                         f"limit within {UNCERTAIN_Z} σ of the value (its 95 % interval crosses the limit). A term "
                         "dropped by BIC is checked at zero; a term not identified, or a residual the held-out log "
                         "cannot give, is not verified, and the verdict is then INCOMPLETE unless a limit failed.")
    if check is not None and check.verdict == "FAIL" and diagnosis is not None:
        _likely_causes(report, diagnosis.to_json_dict(), [r.quantity for r in check.rows if r.result.startswith("fail")])
        shown["causes"] = diagnosis.identified

    report.heading("Coefficients", new_page=True, anchor="coefficients")
    header, rows, classes = coefficient_rows(entries, predicted is not None, truth is not None)
    report.table(header, rows, table_id="summary", classes=classes)
    fit = cal.summary
    report.paragraph(f"Significance: the two-sided t test of 'the coefficient is zero'; significant where p < "
                     f"{SIGNIFICANCE:g}. A term that is not significant is consistent with zero at that level. "
                     f"Fit: {fit.get('method', '')}; {fit.get('windows', '?')} windows of {fit.get('window_s', 1):g} s; "
                     f"residual {fit.get('residual_rms_deg_h', float('nan')):.3g} deg/h rms; term selection: "
                     f"{fit.get('selection', 'none')}.")
    heat = figures.correlation_heatmap(cal)
    if heat is not None:
        report.figure(heat, "Correlation of the fitted coefficients: near ±1, two terms are told apart only "
                      "weakly and their σ grow together.")

    if validation is not None:
        report.heading("Validation on the held-out logs", new_page=True, anchor="validation")
        report.paragraph(f"{validation.source}: {validation.settled_seconds:.0f} s of settled 1 s windows the fit "
                         f"never saw" + (f" ({validation.stepped} window across a temperature step left out)"
                                         if validation.stepped else "") + ".")
        report.table(["temperature", "bias before (deg/h)", "bias after (deg/h)", "± σ (deg/h)"],
                     [[f"{t:g} °C", f"{b:.4g}", f"{a:.3g}", f"{s:.2g}"] for t, b, a, s in validation.bias],
                     table_id="heldout-bias")
        report.figure(figures.heldout_bias(validation), "Bias at rest over the held-out temperatures, before and "
                      "after compensation (deg/h; after with the standard error of its mean).")
        instability = noise["compensated"].get("bias_instability") if noise else None
        if instability is not None and not figures.supported(instability):
            instability = None
        report.paragraph("σ is the scatter of the held-out windows about their mean. Between logs the bias also "
                         "wanders by the gyro's bias instability" +
                         (f" (B = {instability['value']:.3g} deg/h on the static log)" if instability else "") +
                         ", which no σ here includes: a bias left of a few B is that wander, not a model error. So is a "
                         "scale-factor residual at a low rate, taken from two directions recorded apart.")
        report.table(["temperature", "|rate| (deg/s)", "SF residual before (ppm)", "after (ppm)", "± σ (ppm)"],
                     [[f"{t:g} °C", f"{r:g}", f"{b:.4g}", f"{a:.3g}", f"{s:.2g}"]
                      for t, r, b, a, s in validation.scale_factor], table_id="heldout-sf")
        report.figure(figures.heldout_scale_factor(validation), "Scale-factor residual after compensation against "
                      "rate at each held-out temperature (ppm, from the pair of directions).")
        report.table(["temperature", f"nonlinearity before (% of {validation.full_scale_dps:g} deg/s)", "after"],
                     [[f"{t:g} °C", f"{b:.3g}", f"{a:.3g}"] for t, b, a in validation.nonlinearity],
                     table_id="heldout-nonlinearity")
        rms_rows = []
        for label, (b, a, n) in validation.rms.items():
            rms_rows.append([label, f"{b:.4g}" if n else "—", f"{a:.3g}" if n else
                             f"needs {BLOCK_WINDOWS} s of settled data", str(n)])
        report.table(["means over", "RMS before (deg/h)", "RMS after (deg/h)", "means"], rms_rows, table_id="heldout-rms")

    by_kind: dict[str, list] = {}
    for log in logs:
        if log.metadata.get("role") != "heldout":
            by_kind.setdefault(log.test, []).append(log)
    rate_parts = [windows(to_si(log)) for log in by_kind.get("rate_table", [])]
    significant = {e.term for e in entries if e.significant}
    if rate_parts or by_kind.get("tumble") or by_kind.get("thermal_ramp"):
        report.heading("The calibration data", new_page=True, anchor="data")
    if rate_parts:
        report.figure(figures.sf_vs_temperature(rate_parts, cal), title="Scale factor versus temperature", caption="Scale-factor error of each rate-table run against "
                      "the calibrated model (ppm against °C).")
        report.figure(figures.before_after(rate_parts, cal, "rate tables, 1 s windows"),
                      title="Rate-table residuals before and after compensation", caption="Output minus true rate (deg/h, symmetric log scale) against the true rate (deg/s).")
    if by_kind.get("tumble"):
        png, drawn = figures.bias_vs_f(windows(to_si(by_kind["tumble"][0])), cal, significant)
        left_out = [t for t in figures.F_TERMS if t not in drawn]
        note = (f" The surface is drawn from {', '.join(drawn)} only" + (f"; {', '.join(left_out)} "
                f"{'is' if len(left_out) == 1 else 'are'} not significant and left out." if left_out else ".")) \
            if drawn else " No f term is significant, so no surface is drawn."
        report.figure(png, title="Bias versus specific force",
                      caption="Bias (deg/h) against f_x and f_z (g) in the tumble, with the calibrated model." + note)
    if by_kind.get("thermal_ramp"):
        report.figure(figures.ramp(to_si(by_kind["thermal_ramp"][0]), cal), title="Thermal ramp before and after "
                      "compensation", caption="Output minus true rate (1 s means, "
                      "deg/h) through the thermal ramp; dashed: temperature (°C).")

    if noise_png is not None and noise is not None:
        report.heading("Noise", new_page=True, anchor="noise")
        summary = noise
        report.figure(noise_png, "Overlapping Allan deviation (deg/s) of the raw and compensated static log, with the "
                      "supported noise terms of the compensated log (± σ) and the 68.3 % confidence band.")
        noise_rows = []
        for k in summary["raw"]:
            cells = [k]
            for name in ("raw", "compensated"):
                e = summary[name][k]
                cells += [f"{e['value']:.4g}", f"{e['sigma']:.2g}"] if figures.supported(e) else \
                    [f"not supported (< {figures.SUPPORT_Z:g} σ)", f"{e['sigma']:.2g}"]
            noise_rows.append(cells + [summary["compensated"][k]["unit"]])
        report.table(["noise term", "raw", "± σ", "compensated", "± σ", "unit"], noise_rows, table_id="noise")
        report.paragraph(f"A term whose fitted value is below {figures.SUPPORT_Z:g} σ is not supported by the data and "
                         "is given as no value: the record is too short or too quiet at the τ that term governs. On "
                         "a static log at one temperature compensation removes the constant bias, which the Allan "
                         "deviation does not see: the noise left is the gyro's own.")
        shown["noise"] = summary
    if paper_figure and device is not None:
        report.heading("Where the paper's model holds", new_page=True, anchor="paper")
        png, ours, paper = figures.paper_comparison(device)
        report.figure(png, "Simulated response to a 20 g step of f_z against tfgyro's steady state and the "
                      "paper's eq. (12) (docs/physics.md §9).")
        report.paragraph(f"After the sense mode's ringing the simulation settles at {ours:.3g} deg/h, tfgyro's "
                         f"prediction, not at the paper's {paper:.3g} deg/h.")
    report.write(out)
    if pdf is not None:
        from .browser import print_pdf

        print_pdf(out, pdf)
    return shown
