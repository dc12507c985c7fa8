"""The `tfgyro` command line: a thin shell over the library.

Every user mistake (unknown device, bad file, unit-less number, unknown flag value) ends in one
line on stderr, ``tfgyro: error: …``, and exit status 2; never a traceback.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click
import numpy as np

from . import __version__
from .device import DeviceError, load_device, shipped_devices
from .errormodel import TERMS
from .units import G, UnitError, celsius_to_kelvin, kelvin_to_celsius, to_si

from .io import LogError
from .sim.profile import ProfileError
from .sim.simulator import SimulationError

from .calib.compensation import CompensationError

USER_ERRORS = (DeviceError, UnitError, ProfileError, SimulationError, LogError, CompensationError, OSError)
"""Exceptions that mean the user's input is wrong; the message names the input and the fix."""

DEVICE_HELP = f"shipped device name ({', '.join(shipped_devices())}) or a device .toml file"


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tfgyro")
def cli():
    """tfgyro: the non-stochastic error model of comb-drive tuning-fork MEMS gyroscopes."""


@cli.group()
def device():
    """Show the shipped devices and their parameters."""


@device.command("list")
def device_list():
    """List the shipped devices."""
    for name in shipped_devices():
        click.echo(f"{name:10s} {load_device(name).description}")


@device.command("show")
@click.argument("name", default="default", metavar="[NAME|FILE]")
@click.option("--json", "as_json", is_flag=True, help="print JSON (SI units)")
def device_show(name, as_json):
    """Print a device's parameters in SI units."""
    dev = load_device(name)
    data = dev.to_json_dict()
    if as_json:
        click.echo(json.dumps(data, indent=2))
        return
    click.echo(f"device {dev.name}: {dev.description}")
    for key, entry in data["parameters"].items():
        click.echo(f"  {key:32s} {entry['value']:<14.6g} {entry['unit']:12s} {entry['description']}")


def _coefficient_rows(prediction: dict) -> list[tuple[str, str, str, str, str]]:
    rows = []
    for name, entry in prediction["coefficients"].items():
        paper = prediction["paper"].get(name)
        rows.append((name, f"{entry['value']:.6g}", entry["unit"],
                     f"{paper['value']:.6g}" if paper else "", TERMS[name].ieee1431))
    return rows


@cli.command()
@click.option("--device", "device_name", default="default", show_default=True, help=DEVICE_HELP)
@click.option("--drive", type=click.Choice(["open-loop", "pll", "pll-agc"]), default="pll", show_default=True,
              help="drive electronics")
@click.option("--temperature", type=float, default=None, help="operating temperature, °C [default: the device's reference]")
@click.option("--fx", type=float, default=0.0, show_default=True, help="specific force along X (drive), g")
@click.option("--fz", type=float, default=0.0, show_default=True, help="specific force along Z (normal), g")
@click.option("--rate", type=float, default=0.0, show_default=True, help="input rate, deg/s")
@click.option("--lever-arm-expands", is_flag=True,
              help="let l0 expand with temperature in the Coriolis prefactor too (the paper: only in k_c)")
@click.option("--json", "as_json", is_flag=True, help="print JSON")
def predict(device_name, drive, temperature, fx, fz, rate, lever_arm_expands, as_json):
    """Predict the error-model coefficients from the device's physics (PHYSICS §2–§6)."""
    from .physics import predict as run_predict

    dev = load_device(device_name)
    for flag, value in (("--temperature", temperature), ("--fx", fx), ("--fz", fz), ("--rate", rate)):
        if value is not None and not math.isfinite(value):
            raise click.BadParameter(f"{value} is not a finite number", param_hint=flag)
    temperature_k = None
    if temperature is not None:
        temperature_k = celsius_to_kelvin(temperature)
        low, high = kelvin_to_celsius(dev.temperature_min), kelvin_to_celsius(dev.temperature_max)
        if not low <= temperature <= high:
            raise click.BadParameter(f"{temperature:g} °C is outside device '{dev.name}''s operating range "
                                     f"[{low:g}, {high:g}] °C", param_hint="--temperature")
    result = run_predict(dev, drive, temperature_k, to_si(fx, "g"), to_si(fz, "g"), to_si(rate, "deg/s"),
                         lever_arm_expands).to_json_dict()
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    cond = result["conditions"]
    click.echo(f"device {result['device']}, drive {drive}, at {cond['temperature_c']:g} °C, "
               f"f_x = {cond['fx_g']:g} g, f_z = {cond['fz_g']:g} g, rate = {cond['rate_dps']:g} deg/s")
    click.echo(f"  drive frequency        {result['drive_frequency_hz']:.3f} Hz")
    click.echo(f"  sense frequency        {result['sense_frequency_hz']:.3f} Hz "
               f"(split {result['mode_split_hz']:+.3f} Hz)")
    click.echo(f"  drive amplitude        {result['drive_amplitude_m'] * 1e6:.4g} um")
    click.echo(f"  mechanical sensitivity {result['mechanical_sensitivity']:.6g} rad/(rad/s)")
    click.echo(f"  scale factor           {result['scale_factor']['value']:.6g} mV/(deg/s)")
    arw = result["noise"]["angle_random_walk_brownian"]
    click.echo(f"  Brownian ARW           {arw['value']:.4g} deg/sqrt(h)")
    click.echo("")
    header = ("coefficient", "predicted", "unit", "paper", "IEEE 1431")
    rows = [header] + _coefficient_rows(result)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    for row in rows:
        click.echo("  " + "  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip())
    click.echo("\n  paper: eq. (12) read consistently for biases, eq. (23) as printed for scale factor;"
               " see docs/physics.md")


class Progress:
    """A progress bar on stderr that appears only once a run has taken more than ``delay`` seconds."""

    def __init__(self, label: str, quiet: bool, delay: float = 2.0):
        import time

        self.label, self.quiet, self.delay = label, quiet, delay
        self.start = time.monotonic()
        self.bar = None
        self.done = 0

    def __call__(self, fraction: float) -> None:
        import time

        if self.quiet:
            return
        if self.bar is None:
            if time.monotonic() - self.start < self.delay:
                return
            self.bar = click.progressbar(length=1000, label=self.label, file=sys.stderr)
            self.bar.__enter__()
        step = int(fraction * 1000) - self.done
        if step > 0:
            self.bar.update(step)
            self.done += step

    def close(self) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)


@cli.command()
@click.option("--device", "device_name", default="default", show_default=True, help=DEVICE_HELP)
@click.option("--profile", "profile_path", required=True, type=click.Path(dir_okay=False),
              help="profile file (.toml or .json), see `tfgyro profile --help`")
@click.option("--method", type=click.Choice(["carrier", "envelope"]), default="carrier", show_default=True,
              help="carrier: every drive cycle integrated; envelope: slowly varying amplitudes (long runs)")
@click.option("--drive", type=click.Choice(["open-loop", "pll", "pll-agc"]), default="pll", show_default=True)
@click.option("--output-rate", type=float, default=None, help="output sample rate, Hz [default: the device's]")
@click.option("--noise", type=click.Choice(["on", "off"]), default="on", show_default=True)
@click.option("--seed", type=int, default=0, show_default=True, help="random seed (same seed, same log)")
@click.option("--carrier-rate", type=float, default=None, help="carrier sample rate, Hz [default: 12 per drive cycle]")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="log file: .csv or .parquet")
@click.option("--quiet", is_flag=True, help="no progress bar")
def simulate(device_name, profile_path, method, drive, output_rate, noise, seed, carrier_rate, out_path, quiet):
    """Simulate the gyro and its electronics over a profile; write the log."""
    from .io import log_format, write_log
    from .sim import load_profile, simulate as run_simulation
    from .units import kelvin_to_celsius

    log_format(out_path)
    dev = load_device(device_name)
    profile = load_profile(profile_path, kelvin_to_celsius(dev.reference_temperature))
    progress = Progress("simulating", quiet)
    try:
        result = run_simulation(dev, profile, method=method, drive=drive, output_rate=output_rate,
                                noise=(noise == "on"), seed=seed, carrier_rate=carrier_rate, progress=progress)
    finally:
        progress.close()
    write_log(out_path, result.columns, result.metadata)
    if not quiet:
        click.echo(f"wrote {len(result)} samples ({profile.duration:g} s at {result.metadata['output_rate_hz']:g} Hz) "
                   f"to {out_path}", err=True)


PROFILE_KINDS = ("rate-table", "tumble", "thermal-soak", "thermal-ramp", "centrifuge", "static")


def _floats(text: str, flag: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"'{text}' is not a comma-separated list of numbers", param_hint=flag) from None


@cli.command("profile")
@click.argument("kind", type=click.Choice(PROFILE_KINDS))
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="profile file (.json)")
@click.option("--rates", default="1,10,50,100,200,300", show_default=True, help="rate-table: rates, deg/s")
@click.option("--positions", type=int, default=8, show_default=True, help="tumble: number of positions")
@click.option("--axis", default=None, help="tumble: x|y|z [y]; centrifuge: x|z [x]")
@click.option("--latitude", type=float, default=45.0, show_default=True, help="tumble, static: latitude, deg")
@click.option("--heading", type=float, default=0.0, show_default=True, help="tumble: heading of the input axis, deg")
@click.option("--temperatures", default="-40,25,85", show_default=True, help="thermal-soak: °C")
@click.option("--start", type=float, default=-40.0, show_default=True, help="thermal-ramp: start, °C")
@click.option("--end", type=float, default=85.0, show_default=True, help="thermal-ramp: end, °C")
@click.option("--ramp-rate", type=float, default=1.0, show_default=True, help="thermal-ramp: °C/min")
@click.option("--levels", default="2,4,6", show_default=True, help="centrifuge: centripetal levels, g")
@click.option("--dwell", type=float, default=None, help="seconds per position, rate, level or plateau")
@click.option("--duration", type=float, default=3600.0, show_default=True, help="static: seconds")
@click.option("--temperature", type=float, default=25.0, show_default=True, help="°C where the test holds one")
def profile_command(kind, out_path, rates, positions, axis, latitude, heading, temperatures, start, end,
                    ramp_rate, levels, dwell, duration, temperature):
    """Write the profile of a standard lab test."""
    from .sim import labtests

    extra = {} if dwell is None else {"dwell": dwell}
    try:
        if kind == "rate-table":
            prof = labtests.rate_table(_floats(rates, "--rates"), temperature_c=temperature, **extra)
        elif kind == "tumble":
            prof = labtests.tumble(positions, axis or "y", latitude, heading, temperature_c=temperature, **extra)
        elif kind == "thermal-soak":
            prof = labtests.thermal_soak(_floats(temperatures, "--temperatures"), **extra)
        elif kind == "thermal-ramp":
            prof = labtests.thermal_ramp(start, end, ramp_rate, **({"hold": dwell} if dwell else {}))
        elif kind == "centrifuge":
            prof = labtests.centrifuge(_floats(levels, "--levels"), axis or "x", temperature_c=temperature, **extra)
        else:
            prof = labtests.static(duration, temperature, latitude)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    prof.save(out_path)
    click.echo(f"wrote {kind} profile: {len(prof.durations)} segments, {prof.duration:g} s, to {out_path}", err=True)


RATE_UNITS = {"deg/s": 1.0, "rad/s": 57.29577951308232, "deg/h": 1.0 / 3600.0, "rad/h": 57.29577951308232 / 3600.0}
TIME_COLUMNS = ("time_s", "time", "t", "timestamp")


def _pick_rate_column(columns: dict, name: str | None, path: str) -> str:
    if name is not None:
        if name not in columns:
            raise click.UsageError(f"{path}: no column '{name}'; the log has {', '.join(columns)}")
        return name
    if len(columns) == 1:
        return next(iter(columns))
    gyro = [c for c in columns if "gyro" in c.lower()]
    if len(gyro) == 1:
        return gyro[0]
    listed = ", ".join(gyro or list(columns))
    raise click.UsageError(f"{path}: choose the rate column with --column; candidates: {listed}")


def _range(text: str) -> tuple[float, float]:
    try:
        low, high = (float(v) if v else default for v, default in zip(text.split(":"), (0.0, float("inf"))))
    except ValueError:
        raise click.BadParameter(f"'{text}' is not MIN:MAX in seconds", param_hint="--fit-taus") from None
    return low, high


def _sample_rate(columns: dict, fs: float | None, path: str) -> float:
    time_name = next((c for c in TIME_COLUMNS if c in columns), None)
    if time_name is None:
        if fs is None:
            raise click.UsageError(f"{path}: the log has no time column ({', '.join(TIME_COLUMNS)}); give --fs HZ")
        return fs
    t = columns[time_name]
    if t.size < 2:
        raise click.UsageError(f"{path}: fewer than 2 samples")
    chunk = 1 << 22  # in chunks: the column may be a memory-mapped 1e9-sample log
    nominal = float(np.median(np.diff(np.asarray(t[:chunk + 1], dtype=float))))
    irregular, first_row, first_step = 0, None, 0.0
    for start in range(0, t.size - 1, chunk):
        step = np.diff(np.asarray(t[start:start + chunk + 1], dtype=float))
        bad = np.flatnonzero(np.abs(step - nominal) > 1e-6 * abs(nominal) + 1e-12)
        if bad.size and first_row is None:
            first_row, first_step = start + int(bad[0]) + 1, float(step[bad[0]])
        irregular += bad.size
    if nominal <= 0 or irregular:
        row = first_row or 1
        raise click.UsageError(
            f"{path}: column '{time_name}' is not regular: row {row} steps by {first_step:g} s against "
            f"{nominal:g} s ({irregular} such steps); an Allan deviation needs evenly spaced samples "
            "without gaps (split the log at the gaps)")
    if fs is not None and abs(fs * nominal - 1.0) > 1e-6:
        raise click.UsageError(f"{path}: --fs {fs:g} Hz disagrees with the timestamps ({1 / nominal:g} Hz)")
    return 1.0 / nominal


@cli.command()
@click.argument("log", type=click.Path(dir_okay=False))
@click.option("--column", default=None, help="rate (or angle) column [default: the log's one gyro column]")
@click.option("--fs", type=float, default=None, help="sample rate, Hz [default: from the time column]")
@click.option("--phase", is_flag=True, help="the column holds angle (integrated rate), not rate")
@click.option("--deviation", "kind", type=click.Choice(["oadev", "adev", "mdev", "hdev", "ohdev", "totdev", "tdev"]),
              default="oadev", show_default=True)
@click.option("--taus", default="octave", show_default=True, help="octave | decade | all | comma list of τ in s")
@click.option("--units", "unit", type=click.Choice(list(RATE_UNITS)), default="deg/s", show_default=True,
              help="the column's rate unit (angle unit × 1 s with --phase)")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None, help="figure file, .png or .svg")
@click.option("--fit-taus", default=None, help="τ range of the noise fit, MIN:MAX in s [default: from 10 τ0]")
@click.option("--json", "as_json", is_flag=True, help="print JSON")
def allan(log, column, fs, phase, kind, taus, unit, plot_path, fit_taus, as_json):
    """Allan-family deviation of a gyro log, and its noise terms (IEEE Std 952 Annex C)."""
    import tempfile

    from .io import column_names, stream_to_memmap

    names = column_names(log)
    name = _pick_rate_column(dict.fromkeys(names), column, log)
    time_name = next((c for c in TIME_COLUMNS if c in names), None)
    with tempfile.TemporaryDirectory(prefix="tfgyro-allan-") as folder:
        if log.lower().endswith((".csv", ".csv.gz", ".txt", ".parquet", ".pq")):
            # streamed into memory-mapped files: bounded memory for logs of any length
            columns = stream_to_memmap(log, [name] + ([time_name] if time_name else []), folder)
        else:
            from .io import read_table

            columns = read_table(log)
        _allan_report(log, columns, name, fs, phase, kind, taus, unit, plot_path, fit_taus, as_json)


def _allan_report(log, columns, name, fs, phase, kind, taus, unit, plot_path, fit_taus, as_json):
    from .allan import AllanError, allan_deviation, allan_minimum, fit_noise, noise_in_field_units
    from .allan_edf import intervals

    rate_hz = _sample_rate(columns, fs, log)
    data = columns[name]
    if not np.issubdtype(np.asarray(data).dtype, np.number):
        raise click.UsageError(f"{log}: column '{name}' is not numeric (it holds {np.asarray(data).dtype} values)")
    tau_choice = taus if taus in ("octave", "decade", "all") else _floats(taus, "--taus")
    if plot_path and not plot_path.lower().endswith((".png", ".svg")):
        raise click.UsageError(f"{plot_path}: the plot must be a .png or .svg file")
    try:
        result = allan_deviation(data, fs=rate_hz, kind=kind, taus=tau_choice, phase=phase,
                                 what=f"{log} column {name}")
        alphas, edf, low, high = intervals(kind, result.factor, result.deviation, data, phase)
        fit = field = None
        if kind in ("oadev", "adev"):
            fit = fit_noise(result, edf, _range(fit_taus) if fit_taus else None)
            field = noise_in_field_units(fit, RATE_UNITS[unit])
    except AllanError as exc:
        raise click.UsageError(str(exc)) from None
    if plot_path:
        from .report.allan_figure import plot_allan

        plot_allan(result, low, high, fit, field, plot_path, unit, title=f"{Path(log).name}: {name}")
    out = {"file": str(log), "column": name, "unit": unit, "fs_hz": rate_hz, "deviation_kind": kind,
           "tau_s": result.tau.tolist(), "deviation": result.deviation.tolist(), "ci_low": low.tolist(),
           "ci_high": high.tolist(), "edf": edf.tolist(), "noise_alpha": alphas.tolist(),
           "terms": result.terms.tolist(), "confidence": 0.683,
           "ci_method": "chi-squared with the Greenhall-Riley edf; noise type per tau from the lag-1 autocorrelation",
           "left_out": [{"tau_s": t, "why": why} for t, why in result.left_out],
           "noise": field or {},
           "noise_fit_tau_range_s": list(fit.tau_range) if fit else None,
           "allan_minimum": allan_minimum(result, RATE_UNITS[unit]) if kind in ("oadev", "adev") else None}
    if as_json:
        click.echo(json.dumps(out, indent=1))
        return
    click.echo(f"{log}: column {name} ({unit}), {len(data)} samples at {rate_hz:g} Hz, {kind}")
    click.echo(f"  {'tau (s)':>12s} {'deviation':>12s} {'ci low':>12s} {'ci high':>12s} {'terms':>10s}")
    for row in zip(result.tau, result.deviation, low, high, result.terms):
        click.echo(f"  {row[0]:12.5g} {row[1]:12.5g} {row[2]:12.5g} {row[3]:12.5g} {row[4]:10d}")
    for t, why in result.left_out:
        click.echo(f"  τ = {t:g} s left out: {why}")
    if field:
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


def _mapping(text: str | None) -> dict:
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        if "=" not in item:
            raise click.BadParameter(f"'{item}' is not NAME=COLUMN", param_hint="--map")
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


@cli.command()
@click.argument("logs", nargs=-1, required=True)
@click.option("--terms", default="all", show_default=True, help="all | auto (BIC selection) | comma list of terms")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="calibration file (.json)")
@click.option("--map", "mapping", default=None, help="NAME=COLUMN,… for logs with other column names")
@click.option("--units", "units", default=None,
              help="the log's units: gyro=deg/s|rad/s|deg/h|counts:SCALE (counts per deg/s),f=g|m/s2 [deg/s, g]")
@click.option("--tumble", "tumble_column", default=None,
              help="a tumble log without truth: the column of position angles (deg); with --axis, --latitude, --heading")
@click.option("--axis", default="y", show_default=True, help="--tumble: the gyro axis it turns about")
@click.option("--latitude", type=float, default=None, help="--tumble: latitude, deg (Earth rate)")
@click.option("--heading", type=float, default=0.0, show_default=True, help="--tumble: heading of Y at 0°, deg")
@click.option("--reference-temperature", type=float, default=None, help="°C that ΔT is counted from [from the logs]")
@click.option("--noise", "noise_text", default=None,
              help="gyro noise N,B,K in deg/sqrt(h), deg/h, deg/h/sqrt(h) (from `tfgyro allan` on a static log) "
                   "[from the logs' metadata; without it the fit assumes white noise]")
@click.option("--json", "as_json", is_flag=True, help="print the calibration file")
def calibrate(logs, terms, out_path, mapping, units, tumble_column, axis, latitude, heading, reference_temperature,
              noise_text, as_json):
    """Identify the error model from lab logs (files or folders), with uncertainties and a verdict."""
    from .calib.logs import CalibrationLogError
    from .calib.procedure import calibrate as run_calibration

    term_choice = terms if terms in ("all", "auto") else [t.strip() for t in terms.split(",")]
    noise = None
    if noise_text:
        values = _floats(noise_text, "--noise")
        if len(values) != 3 or min(values) < 0:
            raise click.BadParameter("give three non-negative numbers N,B,K", param_hint="--noise")
        noise = (to_si(values[0], "deg/sqrt(h)"), to_si(values[1], "deg/h"), to_si(values[2], "deg/h/sqrt(h)"))
    tumble = None
    if tumble_column:
        if latitude is None:
            raise click.UsageError("--tumble needs --latitude (the Earth rate seen in each position)")
        tumble = {"column": tumble_column, "axis": axis, "latitude_deg": latitude, "heading_deg": heading}
    try:
        fit, doc = run_calibration(logs, term_choice, _mapping(mapping), units, reference_temperature,
                                   noise_figures=noise, tumble=tumble)
    except (CalibrationLogError, ValueError) as exc:
        raise click.UsageError(str(exc)) from None
    if _emit_json(doc, out_path, as_json):
        return
    click.echo(f"calibration of {doc['device']} from {len(doc['data'])} logs, {doc['fit']['windows']} windows "
               f"of {doc['fit']['window_s']:g} s; residual {doc['fit']['residual_rms_deg_h']:.3g} deg/h rms; "
               f"{doc['fit']['method']}")
    click.echo(f"  {'term':12s} {'value':>13s} {'sigma':>11s} {'unit':14s} {'p':>8s}  IEEE 1431")
    for name, entry in doc["coefficients"].items():
        click.echo(f"  {name:12s} {entry['value']:13.5g} {entry['sigma']:11.3g} {entry['unit']:14s} "
                   f"{fit.p_values[name]:8.2g}  {TERMS[name].ieee1431}")
    for line in doc.get("not_identifiable", []):
        click.echo(f"  not identifiable: {line}")
    if fit.dropped:
        click.echo(f"  left out by {fit.selection}: {', '.join(fit.dropped)}")
    click.echo(f"wrote {out_path}", err=True)


@cli.command()
@click.option("--device", "device_name", default="default", show_default=True, help=DEVICE_HELP)
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--quick", is_flag=True, help="shorter dwells (tests)")
@click.option("--noise", type=click.Choice(["on", "off"]), default="on", show_default=True)
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="folder for the logs")
@click.option("--force", is_flag=True, help="write into a folder that is not empty")
def campaign(device_name, seed, quick, noise, out_dir, force):
    """Simulate a complete lab campaign: logs plus truth.json (the coefficients they embody)."""
    from .calib.campaign import run_campaign

    dev = load_device(device_name)
    folder = Path(out_dir)
    if folder.exists() and any(folder.iterdir()) and not force:
        raise click.UsageError(f"{folder} exists and is not empty; choose another folder or add --force")
    progress = Progress("campaign", quiet=False)
    try:
        paths = run_campaign(dev, folder, seed, quick, progress=progress, noise=(noise == "on"))
    finally:
        progress.close()
    click.echo(f"wrote {len(paths)} logs and truth.json to {folder}", err=True)


@cli.command()
@click.argument("log", type=click.Path(dir_okay=False))
@click.option("--cal", "cal_path", required=True, type=click.Path(dir_okay=False),
              help="calibration file: a single gyro's (tfgyro calibrate) or a triad's (tfgyro triad …)")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="output log (.csv/.parquet)")
@click.option("--refuse-out-of-range", is_flag=True, help="fail if a sample lies outside the calibrated ranges")
@click.option("--acc-columns", default=None, help="triad: raw accelerometer columns [those of the calibration]")
@click.option("--gyro-columns", default=None, help="triad: raw gyro columns [those of the calibration]")
def compensate(log, cal_path, out_path, refuse_out_of_range, acc_columns, gyro_columns):
    """Remove the calibrated error model from a log, every row kept in order.

    A single gyro's calibration adds gyro_comp_dps; a triad's adds gyro_comp_x_dps … (deg/s) and
    acc_comp_x_g … (g).
    """
    from .calib.calfile import CalibrationFileError, load_calibration
    from .calib.compensation import compensate_log, compensate_triad_log
    from .triad.model import TriadError, from_document, is_triad_document

    try:
        doc = json.loads(Path(cal_path).read_text(encoding="utf-8")) if Path(cal_path).is_file() else None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        doc = None  # load_calibration gives the message
    try:
        if is_triad_document(doc):
            split = (lambda text: [c.strip() for c in text.split(",")] if text else None)
            report = compensate_triad_log(log, from_document(doc, cal_path), out_path, split(acc_columns),
                                          split(gyro_columns))
        else:
            report = compensate_log(log, load_calibration(cal_path), out_path, refuse_out_of_range)
    except (CalibrationFileError, TriadError) as exc:
        raise click.UsageError(str(exc)) from None
    if report["outside"]:
        click.echo(f"tfgyro: warning: {report['outside']} of {report['rows']} samples lie outside the calibrated "
                   f"ranges ({report['detail']})", err=True)
    click.echo(f"wrote {report['rows']} rows to {out_path}", err=True)


@cli.command("export-c")
@click.argument("cal_path", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="folder for the header")
def export_c(cal_path, out_dir):
    """Write tfgcomp_coefficients.h: a calibration's coefficients for the C library (c/)."""
    from .calib.calfile import CalibrationFileError, load_calibration
    from .calib.kernel import COEFFICIENTS
    from .io import atomic_path

    try:
        cal = load_calibration(cal_path)
    except CalibrationFileError as exc:
        raise click.UsageError(str(exc)) from None
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    si = cal["coefficients_si"]
    lines = [
        "/* Generated by `tfgyro export-c` from " + Path(cal_path).name + " (device " + cal["device"] + ", created "
        + cal["created"] + "). SI units, order tfg_term of tfgcomp.h. */",
        "#ifndef TFGCOMP_COEFFICIENTS_H", "#define TFGCOMP_COEFFICIENTS_H", '#include "tfgcomp.h"', "",
        f"#define TFG_REFERENCE_TEMPERATURE_C ((tfg_real){cal['reference_temperature_c']!r})", "",
        "static const tfg_real TFG_COEFFICIENTS[TFG_NUM_COEFFS] = {",
    ]
    for name in COEFFICIENTS:
        lines.append(f"    (tfg_real){float(si.get(name, 0.0))!r}, /* {name} */")
    lines += ["};", "", "#endif", ""]
    target = folder / "tfgcomp_coefficients.h"
    with atomic_path(target) as tmp:
        tmp.write_text("\n".join(lines), encoding="utf-8")
    click.echo(f"wrote {target}", err=True)


def _prepare_folder(folder: Path, force: bool) -> None:
    if folder.exists() and not folder.is_dir():
        raise click.UsageError(f"{folder} exists and is not a folder")
    if folder.exists() and any(folder.iterdir()) and not force:
        raise click.UsageError(f"{folder} exists and is not empty; choose another folder or add --force")
    folder.mkdir(parents=True, exist_ok=True)
    stale = folder / "report.html"
    if stale.exists():
        stale.unlink()  # a report from an earlier run must not look like this run's


@cli.command()
@click.option("--device", "device_name", default="default", show_default=True, help=DEVICE_HELP)
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--quick", is_flag=True, help="shorter runs (under a minute)")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="output folder")
@click.option("--force", is_flag=True, help="write into a folder that is not empty")
def demo(device_name, seed, quick, out_dir, force):
    """The whole job: simulate a lab campaign, calibrate, compensate, analyse noise, write report.html."""
    import time

    from .demo import run_demo

    dev = load_device(device_name)
    folder = Path(out_dir)
    _prepare_folder(folder, force)
    start = time.monotonic()
    result = run_demo(dev, folder, seed, quick, say=lambda text: click.echo(f"[{time.monotonic() - start:5.1f} s] {text}",
                                                                           err=True))
    click.echo(f"wrote {result['report']} (calibration {result['calibration']}, logs in {result['logs']})", err=True)


@cli.command()
@click.option("--cal", "cal_path", required=True, type=click.Path(dir_okay=False), help="calibration file")
@click.option("--logs", "logs", multiple=True, help="calibration logs to plot (repeat the option)")
@click.option("--device", "device_name", default=None, help="device for the predicted column [none]")
@click.option("--truth", "truth_path", default=None, help="truth.json of a simulated campaign [none]")
@click.option("--static", "static_path", default=None, help="a static log for the noise section (.parquet/.csv)")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="output folder")
@click.option("--force", is_flag=True, help="write into a folder that is not empty")
def report(cal_path, logs, device_name, truth_path, static_path, out_dir, force):
    """Build report.html from any calibration and logs (without truth, the truth column is left out)."""
    from .calib.calfile import CalibrationFileError, load_calibration
    from .calib.logs import CalibrationLogError
    from .errormodel import invert
    from .io import read_table
    from .report.build import build_report

    folder = Path(out_dir)
    _prepare_folder(folder, force)
    try:
        cal = load_calibration(cal_path)
        raw = comp = None
        if static_path:
            table = read_table(static_path)
            truth = np.asarray(table.get("rate_true_dps", np.zeros(len(table["gyro_dps"]))), dtype=float)
            dT = np.asarray(table["temp_c"], dtype=float) - cal["reference_temperature_c"]
            rate = invert(cal["coefficients_si"], np.radians(table["gyro_dps"]), dT,
                          np.asarray(table["fx_g"]) * 9.80665, np.asarray(table["fz_g"]) * 9.80665)
            raw, comp = np.asarray(table["gyro_dps"]) - truth, np.degrees(rate) - truth
        device = load_device(device_name) if device_name else None
        build_report(folder / "report.html", cal_path, logs, device, truth_path, raw, comp,
                     paper_figure=device is not None)
    except (CalibrationFileError, CalibrationLogError, KeyError) as exc:
        raise click.UsageError(str(exc)) from None
    click.echo(f"wrote {folder / 'report.html'}", err=True)


def _emit_json(doc: dict, out_path: str | None, as_json: bool) -> bool:
    """Write `doc` atomically to `out_path` (if given) and echo it when `as_json`; True when echoed."""
    from .io import atomic_path

    if out_path:
        with atomic_path(Path(out_path)) as tmp:
            tmp.write_text(json.dumps(doc, indent=1), encoding="utf-8")
    if as_json:
        click.echo(json.dumps(doc, indent=1))
    return as_json


def _echo_triad(cal) -> None:
    """The fitted triad in readable units: scales per deg/s and m/s², biases, G in (deg/s)/g."""
    rows = (("gyro scale, raw per deg/s (rows: gyro axis, columns: rate axis)", cal.gyro_scale * math.pi / 180),
            ("g-sensitivity, (deg/s)/g in rate units", np.degrees(np.linalg.solve(cal.gyro_scale, cal.g_sensitivity)) * G),
            ("accelerometer scale, raw per m/s²", cal.acc_scale))
    for title, matrix in rows:
        click.echo(f"  {title}:")
        for row in matrix:
            click.echo("    " + "  ".join(f"{v:10.4f}" for v in row))
    click.echo("  gyro bias (raw): " + "  ".join(f"{v:.3f}" for v in cal.gyro_bias))
    click.echo("  accelerometer bias (raw): " + "  ".join(f"{v:.3f}" for v in cal.acc_bias))


def _triad_plot(cal, plot_path: str | None, title: str) -> None:
    if plot_path:
        from .triad.residual_figure import residual_figure

        if Path(plot_path).suffix.lower() not in (".png", ".svg"):
            raise click.UsageError(f"--plot {plot_path}: write a .png or .svg file")
        residual_figure(cal.residuals, plot_path, title)


@cli.group()
def triad():
    """Calibrate an IMU triad (three gyros, three accelerometers) from real recordings."""


@triad.command("ferraris")
@click.argument("log", type=click.Path(dir_okay=False))
@click.option("--fs", type=float, required=True, help="sample rate, Hz")
@click.option("--sections", "sections", required=True,
              help="a column of section labels (x_p … z_a, x_rot …) or a JSON file of {name: {start, end}}")
@click.option("--angle", type=float, default=360.0, show_default=True, help="rotation angle of each rotation, deg")
@click.option("--gravity", type=float, default=9.80665, show_default=True, help="local gravity, m/s²")
@click.option("--acc-columns", default="acc_x,acc_y,acc_z", show_default=True)
@click.option("--gyro-columns", default="gyr_x,gyr_y,gyr_z", show_default=True)
@click.option("--latitude", type=float, default=None, help="latitude, deg: removes the vertical Earth rate from G")
@click.option("--bias-instability", type=click.FloatRange(min=0), default=None,
              help="the gyros' bias instability B, deg/h (tfgyro allan): added to the bias uncertainty")
@click.option("--out", "out_path", default=None, type=click.Path(dir_okay=False), help="calibration file (.json)")
@click.option("--plot", "plot_path", default=None, type=click.Path(dir_okay=False), help="residuals per pose (.png/.svg)")
@click.option("--json", "as_json", is_flag=True)
def triad_ferraris(log, fs, sections, angle, gravity, acc_columns, gyro_columns, latitude, bias_instability, out_path,
                   plot_path, as_json):
    """Six static faces and three rotations of a known angle (Ferraris et al. 1995)."""
    from .io import read_table
    from .triad.ferraris import ferraris
    from .triad.model import TriadError

    table = read_table(log)

    def columns(text, flag):
        names = [c.strip() for c in text.split(",")]
        missing = [c for c in names if c not in table]
        if len(names) != 3 or missing:
            raise click.UsageError(f"{log}: {flag} needs three columns of the log; missing {', '.join(missing) or '?'}"
                                   f" (the log has {', '.join(table)})")
        return np.column_stack([np.asarray(table[c], dtype=float) for c in names])
    acc, gyro = columns(acc_columns, "--acc-columns"), columns(gyro_columns, "--gyro-columns")
    bad = np.flatnonzero(~np.isfinite(acc).all(axis=1) | ~np.isfinite(gyro).all(axis=1))
    if bad.size:
        raise click.UsageError(f"{log}: row {bad[0] + 1} has a NaN or infinite sample")
    if sections in table:
        labels = np.asarray(table[sections]).astype(str)
        parts = {name: np.flatnonzero(labels == name) for name in np.unique(labels)}
    else:
        try:
            ranges = json.loads(Path(sections).read_text())
            parts = {name: np.arange(int(r["start"]), int(r["end"])) for name, r in ranges.items()}
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise click.UsageError(f"--sections: '{sections}' is neither a column of {log} nor a JSON file of "
                                   f"{{name: {{start, end}}}} ({exc})") from None
    try:
        cal = ferraris(acc, gyro, fs, parts, angle, gravity, latitude_deg=latitude,
                       bias_instability_dph=bias_instability)
    except TriadError as exc:
        raise click.UsageError(f"{log}: {exc}") from None
    cal.columns = {"acc": [c.strip() for c in acc_columns.split(",")], "gyro": [c.strip() for c in gyro_columns.split(",")]}
    out = cal.document(data=[str(log)], fs_hz=fs, gravity_m_s2=gravity, latitude_deg=latitude)
    _triad_plot(cal, plot_path, f"Ferraris, {Path(log).name}")
    if _emit_json(out, out_path, as_json):
        return
    click.echo(f"Ferraris calibration of {log} ({fs:g} Hz)")
    _echo_triad(cal)
    click.echo("  residuals per pose:")
    for name, r in cal.residuals.items():
        click.echo(f"    {name:6s} " + ", ".join(f"{k} {np.round(v, 4).tolist() if isinstance(v, list) else round(v, 4)}"
                                            for k, v in r.items()))
    for line in cal.not_identifiable:
        click.echo(f"  not identifiable: {line}")


@triad.command("simulate")
@click.option("--device", "device_name", default="default", show_default=True, help=DEVICE_HELP)
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="session log (.csv/.parquet)")
@click.option("--truth", "truth_path", default=None, type=click.Path(dir_okay=False),
              help="write the true triad model here (the calibration file's shape)")
@click.option("--fs", type=click.FloatRange(min=1.0), default=100.0, show_default=True, help="output rate, Hz")
@click.option("--face-seconds", type=click.FloatRange(min=1.0), default=20.0, show_default=True)
@click.option("--rate", "rate_dps", type=click.FloatRange(min=1.0, max=1000.0), default=45.0, show_default=True,
              help="rotation rate, deg/s")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--noise", type=click.Choice(["on", "off"]), default="on", show_default=True)
def triad_simulate(device_name, out_path, truth_path, fs, face_seconds, rate_dps, seed, noise):
    """A Ferraris session of three simulated TFGs at known misalignments (labels in column 'part')."""
    from .io import write_log
    from .triad.simulate import ferraris_session

    dev = load_device(device_name)
    columns, truth = ferraris_session(dev, fs, face_seconds, rate_dps, seed=seed, noise=(noise == "on"))
    meta = {"kind": "triad ferraris session", "device": dev.name, "fs_hz": fs, "seed": seed, "noise": noise,
            "truth": truth.document()}
    write_log(out_path, columns, meta)
    if truth_path:
        _emit_json(truth.document(device=dev.name, seed=seed), truth_path, False)
    click.echo(f"wrote {len(columns['time_s'])} rows to {out_path}; calibrate with: tfgyro triad ferraris {out_path} "
               f"--fs {fs:g} --sections part --bias-instability {math.degrees(dev.bias_instability) * 3600:g}", err=True)


def _read_txyz(path: str) -> np.ndarray:
    """A whitespace-separated `t x y z` file (imu_tk's format) as an (n, 4) array."""
    try:
        data = np.loadtxt(path, comments="#")
    except (OSError, ValueError) as exc:
        raise click.UsageError(f"{path}: not a whitespace-separated 't x y z' file ({exc})") from None
    if data.ndim != 2 or data.shape[1] != 4:
        raise click.UsageError(f"{path}: expected 4 columns 't x y z', found shape {data.shape}")
    if not np.all(np.isfinite(data)):
        raise click.UsageError(f"{path}: row {int(np.flatnonzero(~np.isfinite(data).all(axis=1))[0]) + 1} is not finite")
    return data


@triad.command("multi-position")
@click.option("--acc", "acc_path", required=True, type=click.Path(dir_okay=False), help="accelerometer: t x y z")
@click.option("--gyro", "gyro_path", required=True, type=click.Path(dir_okay=False), help="gyro: t x y z")
@click.option("--fs", type=float, default=None, help="sample rate, Hz [from the timestamps]")
@click.option("--static-init", type=float, default=50.0, show_default=True, help="initial static period, s")
@click.option("--gravity", type=float, default=9.80665, show_default=True, help="local gravity, m/s²")
@click.option("--latitude", type=float, default=None, help="latitude, deg: removes the vertical Earth rate from G")
@click.option("--hold-out", type=click.IntRange(min=0), default=0, show_default=True,
              help="leave every k-th rotation out of the gyro fit, to check the fit on turns it has not seen")
@click.option("--out", "out_path", default=None, type=click.Path(dir_okay=False), help="calibration file (.json)")
@click.option("--plot", "plot_path", default=None, type=click.Path(dir_okay=False), help="residuals per pose (.png/.svg)")
@click.option("--json", "as_json", is_flag=True)
def triad_multi_position(acc_path, gyro_path, fs, static_init, gravity, latitude, hold_out, out_path, plot_path,
                         as_json):
    """Hand-placed static poses separated by rotations (Tedaldi, Pretto, Menegatti 2014)."""
    from .triad.model import TriadError
    from .triad.multiposition import multi_position

    acc, gyro = _read_txyz(acc_path), _read_txyz(gyro_path)
    if acc.shape != gyro.shape or not np.allclose(acc[:, 0], gyro[:, 0]):
        raise click.UsageError(f"{acc_path} and {gyro_path} must have the same timestamps, row by row")
    try:
        cal = multi_position(acc[:, 0], acc[:, 1:], gyro[:, 1:], static_init, gravity, fs, latitude_deg=latitude,
                             hold_out=hold_out)
    except TriadError as exc:
        raise click.UsageError(f"{acc_path}: {exc}") from None
    out = cal.document(data=[str(acc_path), str(gyro_path)], gravity_m_s2=gravity, latitude_deg=latitude)
    _triad_plot(cal, plot_path, f"multi-position, {Path(acc_path).name}")
    if _emit_json(out, out_path, as_json):
        return
    turns = [v for k, v in cal.residuals.items() if k.startswith("rotation")]
    click.echo(f"multi-position calibration: {len(cal.poses)} static poses, {len(turns)} rotations")
    _echo_triad(cal)
    for label, chosen in (("fitted", [v for v in turns if not v["held_out"]]), ("held out", [v for v in turns if v["held_out"]])):
        errors = [abs(v["integrated_turn_deg"] / v["gravity_turn_deg"] - 1) for v in chosen if v["gravity_turn_deg"] > 30]
        if errors:
            click.echo(f"  {label} turns over 30°: integrated against gravity-seen angle, median error "
                       f"{100 * np.median(errors):.2f} %, largest {100 * max(errors):.2f} % ({len(errors)} turns)")
    for line in cal.not_identifiable:
        click.echo(f"  not identifiable: {line}")


def main(argv=None) -> int:
    """Entry point: run the CLI, turning user errors into one line on stderr and exit 2."""
    try:
        cli.main(args=argv, prog_name="tfgyro", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo("tfgyro: interrupted; no output was written", err=True)
        return 130
    except click.ClickException as exc:
        click.echo(f"tfgyro: error: {exc.format_message()}", err=True)
        return 2
    except USER_ERRORS as exc:
        click.echo(f"tfgyro: error: {exc}", err=True)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
