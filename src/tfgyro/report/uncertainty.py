"""Each coefficient's uncertainty as the GUM states it: type A from the fit, type B from the lab, U = k·u.

For every coefficient the standard uncertainty of the fit (type A, with the fit's degrees of freedom,
windows less fitted terms) is combined with the lab's type B inputs (`lab.TYPE_B`), each propagated
through the error model (PHYSICS §6) by its sensitivity coefficient. The sensitivities follow from
how an input's error enters the fitted model. The model is evaluated at the calibrated values, so
each is a first-order term of the GUM's law of propagation (JCGM 100:2008, §5.1.2):

- rate accuracy ε (the table turns at (1 + ε)·Ω): every scale-factor term is relative to the true
  rate, so sf_error moves by (1 + sf_error)·ε and the other sf terms by their own value·ε;
- temperature accuracy δT (the chamber reads ΔT + δT): B = bias + bias_temp·ΔT + bias_temp2·ΔT²
  refitted with the offset moves bias by bias_temp·δT and bias_temp by 2·bias_temp2·δT; sf_error
  and sf_temp move alike with sf_temp and sf_temp2;
- orientation accuracy δθ (the fixture tilts the axes): Earth's rate on the input axis moves by
  Ω_E·δθ, which the bias takes, and gravity turns between X and Z, so bias_fx takes bias_fz·δθ and
  bias_fz takes bias_fx·δθ;
- reference gravity δg/g: the specific force is in g, so every term per g moves by its own value·δg/g
  (per g² twice that);
- latitude δφ: Earth's vertical rate Ω_E·sin φ moves by Ω_E·cos φ·δφ, which the bias takes.

The effective degrees of freedom are Welch–Satterthwaite's (the type B inputs, stated bounds, have
infinitely many). k is the t distribution's 97.5 % quantile at them, for a coverage of about 95 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy import stats

from ..display import rounded
from ..units import EARTH_RATE, from_si

__all__ = ["Budget", "budget", "COVERAGE"]

COVERAGE = 0.95
"""The coverage probability U is stated for."""


@dataclass(frozen=True)
class Budget:
    """One coefficient's uncertainty budget, in the coefficient's field unit.

    Attributes
    ----------
    term, unit : str
    value : float
    rows : list of tuple
        (source, type "A" or "B", standard uncertainty u_i, degrees of freedom ν_i (inf for B), how it enters).
    u : float
        The combined standard uncertainty.
    dof : float
        Welch–Satterthwaite's effective degrees of freedom.
    k : float
        The coverage factor.
    """

    term: str
    unit: str
    value: float
    rows: list
    u: float
    dof: float
    k: float

    @property
    def expanded(self) -> float:
        """U = k·u."""
        return self.k * self.u

    def shown(self) -> str:
        """Return ``value ± U unit``: the value rounded to U's second significant digit."""
        return rounded(self.value, self.expanded, self.unit)


def _sensitivities(si: dict, lab) -> dict:
    """{term: [(input key, |∂term/∂input| in SI per the input's SI unit, how)]} at the calibrated values."""
    latitude = math.radians(lab.latitude_deg)
    rows: dict = {t: [] for t in si}

    def add(term, key, c, how):
        if term in rows and c != 0:
            rows[term].append((key, abs(c), how))

    for term, value in si.items():
        if term == "sf_error":
            add(term, "rate_accuracy", 1.0 + value, "(1 + sf_error)·ε")
        elif term.startswith("sf_"):
            add(term, "rate_accuracy", value, f"{term}·ε")
    add("bias", "temperature_accuracy", si.get("bias_temp", 0.0), "bias_temp·δT")
    add("bias_temp", "temperature_accuracy", 2 * si.get("bias_temp2", 0.0), "2·bias_temp2·δT")
    add("sf_error", "temperature_accuracy", si.get("sf_temp", 0.0), "sf_temp·δT")
    add("sf_temp", "temperature_accuracy", 2 * si.get("sf_temp2", 0.0), "2·sf_temp2·δT")
    add("bias", "orientation_accuracy", EARTH_RATE, "Ω_E·δθ")
    add("bias_fx", "orientation_accuracy", si.get("bias_fz", 0.0), "bias_fz·δθ")
    add("bias_fz", "orientation_accuracy", si.get("bias_fx", 0.0), "bias_fx·δθ")
    for term, factor in (("bias_fx", 1), ("bias_fz", 1), ("sf_fz", 1), ("bias_fxfz", 2)):
        add(term, "gravity", factor * si.get(term, 0.0), f"{'2·' if factor == 2 else ''}{term}·δg/g")
    add("bias", "latitude", EARTH_RATE * math.cos(latitude), "Ω_E·cos φ·δφ")
    return rows


def budget(cal, lab=None) -> dict[str, Budget]:
    """Return every coefficient's uncertainty budget.

    Parameters
    ----------
    cal : tfgyro.calib.Calibration
    lab : tfgyro.report.lab.Lab, optional
        The lab's type B inputs; without one the budget is the fit's alone (type A).

    Returns
    -------
    dict
        {term: Budget}, in the calibration's order.
    """
    coefficients = cal.coefficients
    summary = cal.summary
    windows = summary.get("windows")
    dof_a = float(windows - len(coefficients)) if isinstance(windows, int) and windows > len(coefficients) \
        else math.inf
    si = {t: c.si for t, c in coefficients.items()}
    sensitivities = _sensitivities(si, lab) if lab is not None else {t: [] for t in si}
    out = {}
    for term, c in coefficients.items():
        rows = [("fit (type A): the coefficient's standard error", "A", c.sigma, dof_a, "σ of the weighted fit")]
        for key, sensitivity, how in sensitivities[term]:
            entry = lab.type_b[key]
            u_i = float(from_si(sensitivity * entry.u, c.unit))
            if u_i > 0:
                rows.append((f"{entry.meaning}: {entry.stated}, {entry.distribution}", "B", u_i, math.inf, how))
        u = math.sqrt(sum(r[2] ** 2 for r in rows))
        denominator = sum(r[2] ** 4 / r[3] for r in rows if math.isfinite(r[3]))
        dof = u**4 / denominator if denominator > 0 else math.inf
        k = float(stats.t.ppf(0.5 + COVERAGE / 2, dof)) if math.isfinite(dof) else float(stats.norm.ppf(0.975))
        out[term] = Budget(term, c.unit, c.value, rows, u, dof, k)
    return out
