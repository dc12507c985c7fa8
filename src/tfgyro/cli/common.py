"""What the command groups share: option help, number lists, JSON output, folders, the progress bar."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import click

from ..device import shipped_devices

DEVICE_HELP = f"shipped device name ({', '.join(shipped_devices())}) or a device .toml file"

FLAGS = {"units": "--units", "mapping": "--map", "fs": "--fs", "terms": "--terms", "column": "--column",
         "fit_taus": "--fit-taus", "latitude": "--latitude", "angle": "--angle", "unit": "--units",
         "refuse_out_of_range": "--refuse-out-of-range", "axis": "--axis", "positions": "--positions",
         "ramp_c_per_min": "--ramp-rate", "logs": "LOGS", "drive": "--drive"}
"""The flag that sets each library parameter an error names (`TfgyroError.parameter`)."""


def hint(parameter: str | None, suggestion: str | None) -> str:
    """Return the command-line hint for a library parameter, or ''."""
    flag = FLAGS.get(parameter or "")
    if not flag:
        return ""
    return f"give {flag} {suggestion}" if suggestion else f"see {flag}"


def floats(text: str, flag: str) -> tuple[float, ...]:
    """Parse a comma-separated list of numbers, or fail naming the flag."""
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"'{text}' is not a comma-separated list of numbers", param_hint=flag) from None


def emit_json(doc: dict | str, out_path: str | None, as_json: bool) -> bool:
    """Write ``doc`` atomically to ``out_path`` (if given) and echo it when ``as_json``; True when echoed."""
    from ..io import atomic_path

    text = doc if isinstance(doc, str) else json.dumps(doc, indent=1, allow_nan=False)
    if out_path:
        with atomic_path(Path(out_path)) as tmp:
            tmp.write_text(text, encoding="utf-8")
    if as_json:
        click.echo(text)
    return as_json


def prepare_folder(folder: Path, force: bool) -> None:
    """Create an output folder; refuse one that is not empty without ``force``."""
    if folder.exists() and not folder.is_dir():
        raise click.UsageError(f"{folder} exists and is not a folder")
    if folder.exists() and any(folder.iterdir()) and not force:
        raise click.UsageError(f"{folder} exists and is not empty; choose another folder or add --force")
    folder.mkdir(parents=True, exist_ok=True)
    stale = folder / "report.html"
    if stale.exists():
        stale.unlink()  # a report from an earlier run must not look like this run's


class Progress:
    """A progress bar on stderr that appears only once a run has taken more than ``delay`` seconds."""

    def __init__(self, label: str, quiet: bool, delay: float = 2.0):
        self.label, self.quiet, self.delay = label, quiet, delay
        self.start = time.monotonic()
        self.bar: Any = None
        self.done = 0

    def __call__(self, fraction: float) -> None:
        """Show that ``fraction`` of the run is done."""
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
        """Close the bar, if it was shown."""
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
