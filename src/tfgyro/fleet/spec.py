"""A specification: limits per error-model coefficient, in field units, and checking units against it.

A spec file (TOML) names coefficients (`tfgyro.errormodel.TERMS`)::

    bias_fz = {max_abs = "100 deg/h/g"}
    sf_temp = {min = "-50 ppm/degC", max = "50 ppm/degC"}

``max_abs`` bounds |value|; ``min`` and ``max`` bound the value (either may be left out).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errormodel import TERMS
from ..errors import TfgyroError
from ..tomlfile import read_toml_file
from ..units import UnitError, from_si, parse_quantity

__all__ = ["Limit", "Spec", "SpecError", "load_spec"]


class SpecError(TfgyroError):
    """A spec file that cannot be used; the message names the file and the entry."""


@dataclass(frozen=True)
class Limit:
    """One coefficient's limits, SI (±inf where open)."""

    term: str
    low: float
    high: float

    def fails(self, values) -> np.ndarray:
        """Return where ``values`` (SI) are outside the limits (NaN fails too)."""
        values = np.asarray(values, dtype=float)
        return ~((values >= self.low) & (values <= self.high))

    def text(self) -> str:
        """Return the limits in the term's field unit, as a reader checks them."""
        unit = TERMS[self.term].unit
        low, high = (from_si(v, unit) if math.isfinite(v) else v for v in (self.low, self.high))
        if math.isfinite(low) and math.isfinite(high) and math.isclose(low, -high):
            return f"|{self.term}| ≤ {high:g} {unit}"
        if not math.isfinite(low):
            return f"{self.term} ≤ {high:g} {unit}"
        if not math.isfinite(high):
            return f"{self.term} ≥ {low:g} {unit}"
        return f"{low:g} ≤ {self.term} ≤ {high:g} {unit}"


@dataclass(frozen=True)
class Spec:
    """Limits per coefficient.

    Attributes
    ----------
    limits : tuple of Limit
    source : str
    """

    limits: tuple[Limit, ...]
    source: str = "spec"

    def failures(self, coefficients: dict) -> dict[str, np.ndarray]:
        """Return {term: where it fails} for {term: SI values (n,)}; a limit of a term not given is left out."""
        return {limit.term: limit.fails(coefficients[limit.term]) for limit in self.limits if limit.term in coefficients}

    def passed(self, coefficients: dict) -> np.ndarray:
        """Return where every limit holds, (n,) booleans."""
        failures = self.failures(coefficients)
        n = np.shape(next(iter(coefficients.values())))
        return ~np.any(list(failures.values()), axis=0) if failures else np.ones(n, dtype=bool)

    def to_json_dict(self) -> dict:
        """Return {term: {"min", "max", "unit"}} in field units (None where open)."""
        out = {}
        for limit in self.limits:
            unit = TERMS[limit.term].unit
            out[limit.term] = {"min": from_si(limit.low, unit) if math.isfinite(limit.low) else None,
                               "max": from_si(limit.high, unit) if math.isfinite(limit.high) else None,
                               "unit": unit}
        return out


def _value(raw, term: str, key: str, where: str) -> float:
    try:
        return parse_quantity(raw, SI_UNITS[term])
    except UnitError as exc:
        raise SpecError(f"{where}: '{term}' {key}: {exc}", parameter=term) from None


SI_UNITS = {
    "bias": "rad/s", "bias_temp": "rad/s/K", "bias_temp2": "rad/s/K**2", "bias_temp_rate": "rad/K",
    "bias_fx": "rad/s/(m/s**2)", "bias_fz": "rad/s/(m/s**2)", "bias_fxfz": "rad/s/(m/s**2)**2",
    "sf_error": "1", "sf_temp": "1/K", "sf_temp2": "1/K**2", "sf_fz": "1/(m/s**2)", "sf_rate2": "1/(rad/s)**2",
    "sf_asym": "1",
}
"""Each coefficient's SI unit in pint's spelling (the field units of `TERMS` are converted from these)."""


def load_spec(path: str | Path) -> Spec:
    """Read a spec file (see the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file.

    Returns
    -------
    Spec

    Raises
    ------
    SpecError
        An unreadable file, an unknown coefficient, a limit without a unit or of another dimension.

    Examples
    --------
    >>> load_spec("spec.toml").limits[0].term  # doctest: +SKIP
    'bias_fz'
    """
    where = str(path)
    data = read_toml_file(path, "spec file", SpecError)
    limits = []
    for term, raw in data.items():
        if term not in TERMS:
            near = difflib.get_close_matches(term, TERMS, n=1)
            hint = f"; did you mean '{near[0]}'?" if near else f"; limits name coefficients: {', '.join(TERMS)}"
            raise SpecError(f"{where}: '{term}' is not a coefficient{hint}", parameter=term)
        if not isinstance(raw, dict) or not raw or set(raw) - {"max_abs", "min", "max"}:
            raise SpecError(f"{where}: '{term}' must be a table of max_abs, or min and/or max, e.g. "
                            f"{term} = {{max_abs = \"1 {TERMS[term].unit}\"}}", parameter=term)
        if "max_abs" in raw and ({"min", "max"} & set(raw)):
            raise SpecError(f"{where}: '{term}': give max_abs or min/max, not both", parameter=term)
        if "max_abs" in raw:
            bound = _value(raw["max_abs"], term, "max_abs", where)
            if bound < 0:
                raise SpecError(f"{where}: '{term}' max_abs must not be negative", parameter=term)
            low, high = -bound, bound
        else:
            low = _value(raw["min"], term, "min", where) if "min" in raw else -math.inf
            high = _value(raw["max"], term, "max", where) if "max" in raw else math.inf
            if low > high:
                raise SpecError(f"{where}: '{term}': min is above max", parameter=term)
        limits.append(Limit(term, low, high))
    if not limits:
        raise SpecError(f"{where}: no limits; give at least one, e.g. bias_fz = {{max_abs = \"100 deg/h/g\"}}")
    return Spec(tuple(limits), where)
