"""`tfgyro allan`: the Allan-family deviation of a gyro log, its intervals and noise terms."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import click

from ..allan.kinds import DEVIATIONS
from ..units import RATE_UNITS
from .common import check_output, force_option


def _range(text: str) -> tuple[float, float]:
    try:
        low, high = (float(v) if v else default for v, default in zip(text.split(":"), (0.0, float("inf")), strict=False))
    except ValueError:
        raise click.BadParameter(f"'{text}' is not MIN:MAX in seconds", param_hint="--fit-taus") from None
    return low, high


@click.command()
@click.argument("log", type=click.Path(dir_okay=False))
@click.option("--column", default=None, help="rate (or angle) column [default: the log's one gyro column]")
@click.option("--fs", type=float, default=None, help="sample rate, Hz [default: from the time column]")
@click.option("--phase", is_flag=True, help="the column holds angle (integrated rate), not rate")
@click.option("--deviation", "kind", type=click.Choice(list(DEVIATIONS)), default="oadev", show_default=True)
@click.option("--taus", default="octave", show_default=True, help="octave | decade | all | comma list of τ in s")
@click.option("--units", "unit", type=click.Choice(list(RATE_UNITS)), default="deg/s", show_default=True,
              help="the column's rate unit (angle unit × 1 s with --phase)")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None, help="figure file, .png or .svg")
@click.option("--fit-taus", default=None, help="τ range of the noise fit, MIN:MAX in s [default: from 10 τ0]")
@click.option("--confidence", type=click.FloatRange(0.0, 1.0, min_open=True, max_open=True), default=0.683,
              show_default=True, help="two-sided confidence level of the intervals (0.683 is 1σ)")
@click.option("--bias-removal", is_flag=True, help="htotdev, mtotdev, ttotdev: remove their bias at the identified noise type")
@click.option("--json", "as_json", is_flag=True, help="print JSON")
@force_option
def allan(log, column, fs, phase, kind, taus, unit, plot_path, fit_taus, confidence, bias_removal, as_json, force):
    """Allan-family deviation of a gyro log, and its noise terms (IEEE Std 952 Annex C)."""
    from ..allan.analysis import FIT_KINDS, analyse, rate_column, statistic_unit
    from ..gyrolog import Log, read_log
    from ..io.formats import STREAMED_FORMATS
    from ..io.logfile import read_metadata
    from ..io.readers import FileColumns, column_names
    from .common import floats

    tau_choice = taus if taus in ("octave", "decade", "all") else floats(taus, "--taus")
    if plot_path and not plot_path.lower().endswith((".png", ".svg")):
        raise click.UsageError(f"{plot_path}: the plot must be a .png or .svg file")
    check_output(plot_path, force, [log])
    name = rate_column(column_names(log), column, log)
    with tempfile.TemporaryDirectory(prefix="tfgyro-allan-") as folder:
        if log.lower().endswith(STREAMED_FORMATS):
            # streamed into memory-mapped files, column by column as used: bounded memory for any length
            data = Log(FileColumns(log, folder), read_metadata(log), Path(log).name, log)
        else:
            data = read_log(log)
        result = analyse(data, fs, kind, tau_choice, phase, unit, _range(fit_taus) if fit_taus else None,
                         column=name, what=log, confidence=confidence, bias_removal=bias_removal)
        if plot_path:
            from ..report.allan_figure import plot_allan

            plot_allan(result.result, result.low, result.high, result.fit, result.noise, plot_path, unit,
                       title=f"{Path(log).name}: {name}", confidence=confidence)
    out = result.to_document(str(log), name)
    if as_json:
        click.echo(json.dumps(out, indent=1))
        return
    r = result.result
    click.echo(f"{log}: column {name} ({unit}), {result.samples} samples at {result.fs:g} Hz, {kind}")
    value_unit = statistic_unit(kind, unit)
    click.echo(f"  {'tau (s)':>12s} {f'{kind} ({value_unit})':>14s} {'ci low':>12s} {'ci high':>12s} {'terms':>10s}"
               f"   ({confidence:g} confidence)")
    for row in zip(r.tau, r.deviation, result.low, result.high, r.terms, strict=True):
        bounds = " ".join(f"{v:12.5g}" if v == v else f"{'—':>12s}" for v in row[2:4])
        click.echo(f"  {row[0]:12.5g} {row[1]:14.5g} {bounds} {row[4]:10d}")
    if kind in ("mtie", "tierms"):
        click.echo(f"  {kind} has no χ² interval" + ("" if phase else "; the rate is integrated about its mean rate"))
    for asked, used in r.rounded:
        click.echo(f"  τ = {asked:g} s is not a whole multiple of τ0 = {r.tau0:g} s: used {used:g} s (rounded down, "
                   "as allantools does)")
    if r.gaps:
        click.echo(f"  {r.gaps} NaN samples taken as gaps: the differences that span one are left out")
    for t, why in r.left_out:
        click.echo(f"  τ = {t:g} s left out: {why}")
    if result.noise_type_clamped.any():
        clamped = ", ".join(f"{t:g}" for t in r.tau[result.noise_type_clamped])
        click.echo(f"  noise type not identifiable at τ = {clamped} s (band-limited data, smoother than any power "
                   "law): the intervals there assume rate random walk")
    if kind not in FIT_KINDS:
        click.echo(f"  no noise fit for {kind}: the five-term model is that of the Allan variance; run "
                   "--deviation oadev for the noise terms")
    if result.fit:
        fit, field = result.fit, result.noise
        click.echo(f"  noise (weighted fit of the five-term Allan variance model, τ from {fit.tau_range[0]:g} "
                   f"to {fit.tau_range[1]:g} s):")
        for key, entry in field.items():
            click.echo(f"    {key:18s} {entry['value']:.4g} ± {entry['sigma']:.2g} {entry['unit']}")
        minimum = out["allan_minimum"]
        click.echo(f"    Allan minimum      {minimum['deviation']['value']:.4g} deg/h at τ = {minimum['tau_s']:g} s: "
                   f"bias instability read as minimum/0.664 = {minimum['bias_instability']['value']:.4g} deg/h")
        click.echo(f"    (bias instability B = Allan floor/0.664; ARW N as rate noise density: "
                   f"{field['angle_random_walk']['rate_noise_density_one_sided']['value']:.3g} deg/s/√Hz one-sided, "
                   f"{field['angle_random_walk']['rate_noise_density_two_sided']['value']:.3g} two-sided)")
