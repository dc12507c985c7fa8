"""`tfgyro simulate` and `tfgyro profile`: lab-test profiles, and the simulated gyro's log."""

from __future__ import annotations

import click

from ..device import load_device
from ..units import kelvin_to_celsius
from .common import DEVICE_HELP, Progress, check_output, floats, force_option


@click.command()
@click.option("--device", "device_name", default="default", show_default=True, help=DEVICE_HELP)
@click.option("--profile", "profile_path", required=True, type=click.Path(dir_okay=False),
              help="profile file (.toml or .json), see `tfgyro profile --help`")
@click.option("--method", type=click.Choice(["carrier", "envelope"]), default="carrier", show_default=True,
              help="carrier: every drive cycle integrated; envelope: slowly varying amplitudes (long runs)")
@click.option("--drive", type=click.Choice(["open-loop", "pll", "pll-agc"]), default="pll", show_default=True)
@click.option("--output-rate", type=float, default=None, help="output sample rate, Hz [default: the device's]")
@click.option("--noise", type=click.Choice(["on", "off"]), default="on", show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="random seed (same seed, same log)")
@click.option("--carrier-rate", type=float, default=None, help="carrier sample rate, Hz [default: 12 per drive cycle]")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="log file: .csv or .parquet")
@click.option("--quiet", is_flag=True, help="no progress bar")
@force_option
def simulate(device_name, profile_path, method, drive, output_rate, noise, seed, carrier_rate, out_path, quiet,
             force):
    """Simulate the gyro and its electronics over a profile; write the log."""
    from ..io.formats import log_format
    from ..sim import load_profile
    from ..sim import simulate as run_simulation

    log_format(out_path)
    check_output(out_path, force, [profile_path, device_name])
    dev = load_device(device_name)
    profile = load_profile(profile_path, kelvin_to_celsius(dev.reference_temperature))
    progress = Progress("simulating", quiet)
    try:
        result = run_simulation(dev, profile, method=method, drive=drive, output_rate=output_rate,
                                noise=(noise == "on"), seed=seed, carrier_rate=carrier_rate, progress=progress)
    finally:
        progress.close()
    result.write(out_path)
    if not quiet:
        click.echo(f"wrote {len(result)} samples ({profile.duration:g} s at {result.metadata['output_rate_hz']:g} Hz) "
                   f"to {out_path}", err=True)


PROFILE_KINDS = ("rate-table", "tumble", "thermal-soak", "thermal-ramp", "centrifuge", "static")


@click.command("profile")
@click.argument("kind", type=click.Choice(PROFILE_KINDS))
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="profile file (.json or .toml)")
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
@force_option
def profile_command(kind, out_path, rates, positions, axis, latitude, heading, temperatures, start, end,
                    ramp_rate, levels, dwell, duration, temperature, force):
    """Write the profile of a standard lab test (.json or .toml)."""
    from ..sim import labtests

    check_output(out_path, force)

    extra = {} if dwell is None else {"dwell": dwell}
    if kind == "rate-table":
        prof = labtests.rate_table(floats(rates, "--rates"), temperature_c=temperature, **extra)
    elif kind == "tumble":
        prof = labtests.tumble(positions, axis or "y", latitude, heading, temperature_c=temperature, **extra)
    elif kind == "thermal-soak":
        prof = labtests.thermal_soak(floats(temperatures, "--temperatures"), **extra)
    elif kind == "thermal-ramp":
        prof = labtests.thermal_ramp(start, end, ramp_rate, **({"hold": dwell} if dwell else {}))
    elif kind == "centrifuge":
        prof = labtests.centrifuge(floats(levels, "--levels"), axis or "x", temperature_c=temperature, **extra)
    else:
        prof = labtests.static(duration, temperature, latitude)
    prof.save(out_path)
    click.echo(f"wrote {kind} profile: {len(prof.durations)} segments, {prof.duration:g} s, to {out_path}", err=True)
