"""Calibration files: versioned JSON with a published schema (``tfgyro/schemas/calibration-1.schema.json``).

A file holds the error model's coefficients in the field's units (the names and units of
`errormodel.TERMS`, as `tfgyro predict` prints them) with their one-sigma uncertainties, the terms
the data could not identify, the valid input ranges, the reference temperature ΔT is counted from,
the device, and the data used. `load_calibration` checks the schema and the version.
"""

from __future__ import annotations

import json
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path

from .. import __version__
from ..errormodel import TERMS
from ..units import from_si, to_si

FORMAT = "tfgyro-calibration"
MODEL_VERSION = 1


class CalibrationFileError(ValueError):
    """A calibration file that cannot be used; the message names the file and what is wrong."""


def schema(name: str = "calibration-1") -> dict:
    """A shipped JSON Schema: the single-gyro calibration file, model version 1, by default."""
    return json.loads((resources.files("tfgyro") / "schemas" / f"{name}.schema.json").read_text("utf-8"))


def check_document(doc, schema_name: str, path, error: type[Exception], format_name: str) -> None:
    """Raise ``error`` naming ``path``, the model version or the failing field, if ``doc`` breaks the schema.

    A document of the right ``format_name`` but another model version gets a message about the version.
    """
    import jsonschema

    version = int(schema_name.rsplit("-", 1)[1])
    if isinstance(doc, dict) and doc.get("format") == format_name and doc.get("model_version") != version:
        raise error(f"{path}: model version {doc.get('model_version')!r}; this tfgyro reads version "
                    f"{version} (convert the file or use the tfgyro that wrote it)")
    try:
        jsonschema.validate(doc, schema(schema_name))
    except jsonschema.ValidationError as exc:
        where = "/".join(str(p) for p in exc.absolute_path) or "(top level)"
        raise error(f"{path}: does not follow the {schema_name.rsplit('-', 1)[0]} schema at {where}: "
                    f"{exc.message}") from None


def calibration_document(device: str, coefficients: dict, ranges: dict | None, data: list[str],
                         reference_temperature_c: float = 25.0, not_identifiable: list[str] | None = None,
                         fit: dict | None = None) -> dict:
    """The file's content; ``coefficients`` is {term: (SI value, SI sigma)}."""
    doc = {
        "format": FORMAT, "model_version": MODEL_VERSION, "tfgyro_version": __version__, "device": device,
        "reference_temperature_c": reference_temperature_c,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "data": list(data),
        "coefficients": {name: {"value": from_si(value, TERMS[name].unit), "unit": TERMS[name].unit,
                                "sigma": from_si(sigma, TERMS[name].unit)}
                         for name, (value, sigma) in coefficients.items()},
    }
    if not_identifiable:
        doc["not_identifiable"] = list(not_identifiable)
    if ranges:
        doc["valid_ranges"] = ranges
    if fit:
        doc["fit"] = fit
    return doc


def load_calibration(path: str | Path) -> dict:
    """Read and check a calibration file; return it with ``coefficients_si`` ({term: SI value}) added."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CalibrationFileError(f"{path}: no such calibration file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CalibrationFileError(f"{path}: not a readable JSON file ({exc})") from None
    check_document(doc, f"calibration-{MODEL_VERSION}", path, CalibrationFileError, FORMAT)
    for name, entry in doc["coefficients"].items():
        if entry["unit"] != TERMS[name].unit:
            raise CalibrationFileError(f"{path}: coefficient '{name}' is in '{entry['unit']}', expected "
                                       f"'{TERMS[name].unit}'")
    doc["coefficients_si"] = {name: to_si(entry["value"], entry["unit"]) for name, entry in doc["coefficients"].items()}
    return doc
