"""`tfgyro store …`: every unit's calibrations by serial number (SQLite file or PostgreSQL server)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..store import DEFAULT_URL
from .common import check_output, force_option

DB_HELP = ("the store: sqlite:///PATH, or postgresql://USER@/DB?host=SOCKETDIR&port=PORT, "
           "postgresql://USER:PASS@HOST:PORT/DB")


def _db(function):
    return click.option("--db", "url", default=DEFAULT_URL, show_default=True, help=DB_HELP)(function)


def _json(function):
    return click.option("--json", "as_json", is_flag=True, help="print JSON")(function)


def _open(url):
    from ..store import Store

    return Store(url)


@click.group()
def store():
    """Keep every unit's calibrations by serial number; find drift and lot outliers."""


@store.command("add")
@click.argument("cal_path", type=click.Path(dir_okay=False))
@click.option("--serial", required=True, help="the unit's serial number")
@click.option("--lot", default=None, help="the unit's lot")
@click.option("--station", default=None, help="the station that calibrated it")
@click.option("--tag", "tags", multiple=True, help="a free tag of the unit (repeat the option)")
@_db
@_json
def store_add(cal_path, serial, lot, station, tags, url, as_json):
    """Store a calibration file under a serial number (once: the same file again is not stored twice)."""
    from ..calib import Calibration

    cal = Calibration.from_file(cal_path)
    with _open(url) as db:
        result = db.add(cal, serial, lot=lot, station=station, tags=tags)
    if as_json:
        click.echo(json.dumps({"serial": serial, "id": result.id, "added": result.added, "sha256": cal.sha256}))
    elif result.added:
        click.echo(f"stored {cal_path} for unit {serial} as calibration {result.id}")
    else:
        click.echo(f"{cal_path} is already stored for unit {serial} (calibration {result.id}); not stored again")


@store.command("list")
@_db
@_json
def store_list(url, as_json):
    """List the units: how many calibrations each has, and the latest's date."""
    with _open(url) as db:
        rows = db.units()
    if as_json:
        click.echo(json.dumps([{"serial": r["serial"], "lot": r["lot"], "calibrations": r["calibrations"],
                                "latest": r["latest"]} for r in rows], indent=1))
        return
    click.echo(f"  {'serial':16s} {'lot':12s} {'calibrations':>12s}  latest")
    for r in rows:
        click.echo(f"  {r['serial']:16s} {r['lot'] or '':12s} {r['calibrations']:12d}  {r['latest'] or ''}")


@store.command("show")
@click.argument("serial")
@_db
@_json
def store_show(serial, url, as_json):
    """Show a unit's calibrations, oldest first, with every coefficient's value, σ and unit."""
    with _open(url) as db:
        history = db.history(serial)
    if as_json:
        click.echo(json.dumps({"serial": serial, "calibrations": [
            {"id": h["id"], "created": h["created"], "sha256": h["sha256"], "station": h["station"],
             "coefficients": {t: {k: c[k] for k in ("value", "sigma", "unit", "verdict")}
                              for t, c in h["coefficients"].items()}} for h in history]}, indent=1))
        return
    for h in history:
        click.echo(f"calibration {h['id']} of unit {serial}, created {h['created']}"
                   f"{', station ' + h['station'] if h['station'] else ''}, sha256 {h['sha256'][:12]}…")
        for term, c in h["coefficients"].items():
            click.echo(f"  {term:14s} {c['value']:13.5g} ± {c['sigma']:<10.3g} {c['unit']:20s} {c['verdict']}")


@store.command("drift")
@click.option("--serial", default=None, help="one unit [all]")
@click.option("--sigmas", type=click.FloatRange(min=0, min_open=True), default=3.0, show_default=True,
              help="flag a change beyond this many σ (both calibrations' σ combined)")
@_db
@_json
def store_drift(serial, sigmas, url, as_json):
    """Flag, per unit and term, a change between consecutive calibrations beyond 3σ combined."""
    with _open(url) as db:
        flags = db.drift(serial, sigmas)
    if as_json:
        click.echo(json.dumps({"flags": [{k: f[k] for k in ("serial", "term", "from_id", "to_id", "change", "sigma",
                                                            "z")} for f in flags]}, indent=1))
        return
    if not flags:
        click.echo(f"no change beyond {sigmas:g}σ between consecutive calibrations")
    for f in flags:
        click.echo(f"  unit {f['serial']}: {f['term']} moved by {f['change']:+.4g} {f['unit']} from calibration "
                   f"{f['from_id']} to {f['to_id']} (σ {f['sigma']:.3g}, z = {f['z']:+.1f})")


@store.command("outliers")
@click.option("--lot", required=True, help="the lot")
@click.option("--score", type=click.FloatRange(min=0, min_open=True), default=3.5, show_default=True,
              help="flag a unit beyond this score: (x − median)/√((1.4826·MAD)² + σ²)")
@_db
@_json
def store_outliers(lot, score, url, as_json):
    """Flag the units of a lot far from the lot's robust centre, per term (each unit's latest calibration)."""
    with _open(url) as db:
        flags = db.outliers(lot, score)
    if as_json:
        click.echo(json.dumps({"lot": lot, "flags": flags}, indent=1))
        return
    if not flags:
        click.echo(f"no unit of lot {lot} beyond a modified z score of {score:g}")
    for f in flags:
        click.echo(f"  unit {f['serial']}: {f['term']} = {f['value']:.5g} {f['unit']} against the lot's median "
                   f"{f['median']:.5g} (MAD {f['mad']:.3g}, score {f['score']:+.1f}, {f['units']} units)")


@store.command("export-c")
@click.argument("serial")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="the header file (.h)")
@_db
@force_option
def store_export_c(serial, out_path, url, force):
    """Write a unit's latest calibration as the C header of libtfgcomp."""
    from ..io.files import atomic_path

    check_output(out_path, force)
    with _open(url) as db:
        cal = db.latest(serial)
    with atomic_path(Path(out_path)) as tmp:
        tmp.write_text(cal.c_header(f"the store, unit {serial}"), encoding="utf-8")
    click.echo(f"wrote {out_path}", err=True)


@store.command("upgrade")
@_db
def store_upgrade(url):
    """Bring a store to the current schema (its records are kept)."""
    with _open(url) as db:
        before, after = db.upgrade()
    click.echo(f"the store is at schema revision {after}" + ("" if before == after else f" (was {before})"))
