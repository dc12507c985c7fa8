"""The calibration laboratory: who issues a certificate, for whom, with what, and how sure its references are.

A lab file (TOML, ``tfgyro report --lab LAB.toml``) holds what ISO/IEC 17025 §7.8 asks a certificate
to state and the calibration's own data cannot: the laboratory, the customer, the authorised
signatory, the reference equipment with its calibration due dates, the traceability statement, the
environmental conditions, and the decision rule. It also holds the lab's type B uncertainties
(rate-table rate accuracy, chamber temperature accuracy, orientation accuracy, reference gravity,
latitude), which `uncertainty.budget` propagates into every coefficient. `src/tfgyro/report/example_lab.toml`
is the demo's. A missing field is refused by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import date
from importlib import resources
from pathlib import Path

from ..exceptions import TfgyroError
from ..io.tomlfile import read_toml_file
from ..units import UnitError, parse_quantity

__all__ = ["Lab", "LabError", "Equipment", "TypeB", "load_lab", "example_lab_file", "TYPE_B"]

TYPE_B = {
    "rate_accuracy": ("1", "rate-table rate accuracy (a relative error of the table's rate)", "10 ppm"),
    "temperature_accuracy": ("delta_degC", "chamber temperature accuracy (an offset of the temperature reading)",
                             "0.1 degC"),
    "orientation_accuracy": ("rad", "orientation accuracy of the fixture (a tilt of the input and normal axes)",
                             "0.005 deg"),
    "gravity": ("1", "reference gravity (a relative error of local g)", "2 ppm"),
    "latitude": ("rad", "latitude of the site", "0.01 deg"),
}
"""The lab's type B inputs: key → (SI unit, meaning, an example). Each is a half-width with its distribution."""
DISTRIBUTIONS = {"rectangular": math.sqrt(3.0), "normal": 1.0, "triangular": math.sqrt(6.0)}
"""Divisor from a stated half-width (rectangular, triangular) or standard uncertainty (normal) to u."""


class LabError(TfgyroError):
    """A lab file that cannot be used; the message names the file and the field."""


@dataclass(frozen=True)
class Equipment:
    """One reference instrument: its identifier, what it is, and until when its calibration holds."""

    id: str
    description: str
    calibrated: str
    due: str
    certificate: str = ""


@dataclass(frozen=True)
class TypeB:
    """One type B input: its standard uncertainty u (SI), as the lab states it."""

    key: str
    u: float
    stated: str
    distribution: str

    @property
    def meaning(self) -> str:
        """What the input is."""
        return TYPE_B[self.key][1]


@dataclass(frozen=True)
class Lab:
    """A calibration laboratory's file (see the module docstring)."""

    name: str
    address: str
    accreditation: str
    certificate_prefix: str
    customer: str
    customer_address: str
    signatory: str
    signatory_role: str
    method: str
    environment: str
    traceability: str
    latitude_deg: float
    guard_band: float
    equipment: tuple[Equipment, ...]
    type_b: dict
    source: str = "lab"

    def certificate_number(self, cal, issued: date) -> str:
        """Return the certificate's unique number: prefix, issue date and the calibration file's hash."""
        return f"{self.certificate_prefix}-{issued:%Y%m%d}-{cal.sha256[:8].upper()}"

    def overdue(self, on: date) -> list[str]:
        """Return the identifiers of reference equipment whose calibration is due before ``on``."""
        return [e.id for e in self.equipment if date.fromisoformat(e.due) < on]


def example_lab_file() -> Path:
    """Return the path of the shipped example lab (the demo's)."""
    return Path(str(resources.files("tfgyro") / "report" / "example_lab.toml"))


def _text(table: dict, key: str, where: str, section: str) -> str:
    value = table.get(key)
    if not isinstance(value, str) or not value.strip():
        raise LabError(f"{where}: [{section}] needs '{key}' (a text); a certificate states it (ISO/IEC 17025 §7.8)",
                       parameter=f"{section}.{key}")
    return value.strip()


def _table(data: dict, key: str, where: str) -> dict:
    value = data.get(key)
    if not isinstance(value, dict):
        raise LabError(f"{where}: the file needs a [{key}] table", parameter=key)
    return value


def _date(text: str, where: str, field: str) -> str:
    try:
        return date.fromisoformat(text).isoformat()
    except ValueError:
        raise LabError(f"{where}: {field} = {text!r} is not a date; write it YYYY-MM-DD", parameter=field) from None


def load_lab(path: str | Path) -> Lab:
    """Read a lab file.

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file (`example_lab_file` shows every field).

    Returns
    -------
    Lab

    Raises
    ------
    LabError
        An unreadable file, a missing field (named), a date or quantity that does not parse.
    """
    where = str(path)
    data = read_toml_file(path, "lab file", LabError)
    lab = _table(data, "laboratory", where)
    customer = _table(data, "customer", where)
    signatory = _table(data, "signatory", where)
    uncertainty = _table(data, "uncertainty", where)
    decision = _table(data, "decision", where)
    raw_equipment = data.get("equipment")
    if not isinstance(raw_equipment, list) or not raw_equipment:
        raise LabError(f"{where}: the file needs its reference equipment, one [[equipment]] table each (id, "
                       "description, calibrated, due)", parameter="equipment")
    equipment = []
    for k, item in enumerate(raw_equipment):
        if not isinstance(item, dict):
            raise LabError(f"{where}: [[equipment]] {k + 1} must be a table", parameter="equipment")
        section = f"equipment {k + 1}"
        equipment.append(Equipment(_text(item, "id", where, section), _text(item, "description", where, section),
                                   _date(_text(item, "calibrated", where, section), where, f"{section}.calibrated"),
                                   _date(_text(item, "due", where, section), where, f"{section}.due"),
                                   str(item.get("certificate", ""))))
    type_b = {}
    for key, (unit, meaning, example) in TYPE_B.items():
        entry = uncertainty.get(key)
        if not isinstance(entry, dict) or "value" not in entry:
            raise LabError(f"{where}: [uncertainty] needs '{key}' = {{value = \"…\", distribution = \"rectangular\"}}: "
                           f"the {meaning}", parameter=f"uncertainty.{key}")
        dist = entry.get("distribution", "rectangular")
        if dist not in DISTRIBUTIONS:
            raise LabError(f"{where}: uncertainty.{key}: distribution {dist!r}; choose one of "
                           f"{', '.join(DISTRIBUTIONS)}", parameter=f"uncertainty.{key}")
        try:
            value = parse_quantity(entry["value"], unit)
        except UnitError:
            raise LabError(f"{where}: uncertainty.{key} = {entry['value']!r} is not the {meaning}; write it like "
                           f"\"{example}\"", parameter=f"uncertainty.{key}") from None
        if not (math.isfinite(value) and value >= 0):
            raise LabError(f"{where}: uncertainty.{key} must be zero or positive", parameter=f"uncertainty.{key}")
        type_b[key] = TypeB(key, value / DISTRIBUTIONS[dist], str(entry["value"]), dist)
    guard = decision.get("guard_band_u")
    if isinstance(guard, bool) or not isinstance(guard, (int, float)) or not 0 <= guard <= 3:
        raise LabError(f"{where}: [decision] needs guard_band_u, a number from 0 to 3 (got {guard!r}): the guard band in "
                       "multiples of the expanded uncertainty U (ILAC-G8: 1 for guarded acceptance, 0 for simple "
                       "acceptance)",
                       parameter="decision.guard_band_u")
    try:
        latitude = parse_quantity(_text(lab, "latitude", where, "laboratory"), "rad")
    except UnitError as exc:
        raise LabError(f"{where}: laboratory.latitude: {exc}", parameter="laboratory.latitude") from None
    return Lab(
        name=_text(lab, "name", where, "laboratory"), address=_text(lab, "address", where, "laboratory"),
        accreditation=_text(lab, "accreditation", where, "laboratory"),
        certificate_prefix=_text(lab, "certificate_prefix", where, "laboratory"),
        customer=_text(customer, "name", where, "customer"), customer_address=_text(customer, "address", where, "customer"),
        signatory=_text(signatory, "name", where, "signatory"), signatory_role=_text(signatory, "role", where, "signatory"),
        method=_text(lab, "method", where, "laboratory"), environment=_text(lab, "environment", where, "laboratory"),
        traceability=_text(lab, "traceability", where, "laboratory"), latitude_deg=math.degrees(latitude),
        guard_band=float(guard), equipment=tuple(equipment), type_b=type_b, source=where)
