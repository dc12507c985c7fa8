"""The five-term noise model of an Allan deviation (IEEE Std 952 Annex C), fitted in field units.

Quantization, angle random walk, bias instability, rate random walk and rate ramp, by weighted least squares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..units import HOUR
from .deviations import AllanError, AllanResult

# --- noise identification (five-term model) --------------------------------------------------
NOISE_TERMS = ("quantization", "angle_random_walk", "bias_instability", "rate_random_walk", "rate_ramp")
FLICKER_FLOOR = math.sqrt(2.0 * math.log(2.0) / math.pi)
"""The Allan deviation of flicker rate noise of bias instability B is 0.664·B (IEEE Std 952 C.1)."""


def noise_model_columns(tau):
    """Regressors of the five-term Allan-variance model, σ²(τ) = Σ c_j·g_j(τ), c = (Q², N², B², K², R²).

    σ² = 3Q²/τ² + N²/τ + (2 ln 2/π)·B² + K²τ/3 + R²τ²/2 (IEEE Std 952 Annex C, rate data).
    """
    tau = np.asarray(tau, dtype=float)
    return np.column_stack([3.0 / tau**2, 1.0 / tau, np.full_like(tau, FLICKER_FLOOR**2), tau / 3.0, tau**2 / 2.0])


@dataclass
class NoiseFit:
    """Identified noise coefficients (in the data's rate unit r: Q in r·s, N in r/√Hz … see `units`).

    Examples
    --------
    >>> fit = fit_noise(result, edf)  # doctest: +SKIP
    >>> fit.values["bias_instability"]  # doctest: +SKIP
    0.0014
    """

    values: dict
    sigmas: dict
    model_deviation: np.ndarray
    tau_range: tuple = (0.0, math.inf)
    points: int = 0
    """The τ values fitted; fewer than the five terms leave the terms underdetermined."""


FIT_MIN_FACTOR = 10
"""The noise fit starts at τ = 10 τ0 by default: a sensor's low-pass filters and quantiser correlate
the first few samples, and the five-term model assumes white noise at τ well above them."""


def fit_noise(result: AllanResult, edf, tau_range: tuple[float, float] | None = None) -> NoiseFit:
    """Weighted least squares of the five-term model to an (overlapping) Allan variance.

    The fit is of log σ², where an estimate with edf degrees of freedom has the variance 2/edf
    whatever its level: each τ weighted by edf/2 (`edf.intervals`, Greenhall–Riley), the mean of
    log(χ²_edf/edf), ψ(edf/2) − log(edf/2), taken off. A weight from the measured σ̂² (edf/(2σ̂⁴))
    gives the points that scatter low the more weight and pulls the fit down (K by 20 % on white
    noise plus a rate random walk); one from the model lets an overshoot lower its own weight and
    run away at the long τ (twice the white noise's variance at τ = T on white noise alone). The log
    fit has neither (`tests/test_allan.py`). The coefficients c_j ≥ 0 (scipy.optimize.least_squares
    within bounds, started from the linear fit by scipy.optimize.nnls); a term the data do not show
    comes out 0, with its one-sigma room as its sigma.

    Parameters
    ----------
    result : AllanResult
        An overlapping (or plain) Allan deviation.
    edf : array_like
        (k,) degrees of freedom at each τ.
    tau_range : tuple of float, optional
        (min, max) τ fitted, s; by default from `FIT_MIN_FACTOR` τ0.

    Returns
    -------
    NoiseFit
        Values and sigmas of Q, N, B, K, R in the data's rate unit and seconds.

    Raises
    ------
    AllanError
        Fewer than 2 non-zero variances in the range.

    Examples
    --------
    >>> from tfgyro import allan_deviation
    >>> r = allan_deviation(np.random.default_rng(0).normal(size=100_000), fs=1.0)
    >>> fit = fit_noise(r, np.full(r.tau.size, 100.0), (1.0, 1000.0))
    >>> round(fit.values["angle_random_walk"], 1)
    1.0
    """
    tau, avar = result.tau, result.deviation**2
    low, high = tau_range if tau_range is not None else (FIT_MIN_FACTOR * result.tau0, math.inf)
    keep = (avar > 0) & (tau >= low * (1 - 1e-9)) & (tau <= high * (1 + 1e-9))
    if keep.sum() < 2:
        raise AllanError(f"fewer than 2 non-zero Allan variances with τ in [{low:g}, {high:g}] s to fit the noise "
                         "terms; widen the fit's τ range or use a longer log", parameter="fit_taus")
    tau, avar = tau[keep], avar[keep]
    edf = np.asarray(edf, dtype=float)[keep]
    columns = noise_model_columns(tau)
    coef, design = _log_fit(columns, avar, edf)
    cov = np.linalg.pinv(design.T @ design)
    values, sigmas = {}, {}
    for j, name in enumerate(NOISE_TERMS):
        c, sc = coef[j], math.sqrt(max(cov[j, j], 0.0))
        values[name] = math.sqrt(c)
        # σ of sqrt(c): sc/(2 sqrt c); at c = 0 the one-sigma room is sqrt(sc)
        sigmas[name] = sc / (2.0 * math.sqrt(c)) if c > 0 else math.sqrt(sc)
    return NoiseFit(values, sigmas, np.sqrt(noise_model_columns(result.tau) @ coef),
                    (float(tau.min()), float(tau.max())), int(tau.size))


def _log_fit(columns: np.ndarray, avar: np.ndarray, edf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the coefficients c ≥ 0 of log(columns @ c) fitted to log avar, and the fit's Jacobian (weighted).

    The Jacobian's rows are √(edf/2)·columns/model: (JᵀJ)⁻¹ is the coefficients' covariance.
    """
    from scipy.optimize import least_squares, nnls
    from scipy.special import digamma

    weight = np.sqrt(edf / 2.0)
    start_design = columns * (weight / avar)[:, None]
    norm = np.linalg.norm(start_design, axis=0)
    start, _ = nnls(start_design / norm, weight)
    start = start / norm
    # each coefficient in units of its own size (they span many decades); a term the linear fit drops
    # starts at a millionth of what would make it the largest variance
    scale = np.where(start > 0, start, 1e-6 * avar.max() / np.maximum(columns.max(axis=0), 1e-300))
    offset = digamma(edf / 2.0) - np.log(edf / 2.0)   # the mean of log(chi2_edf / edf)

    def residual(p):
        return weight * (np.log(np.maximum(columns @ (p * scale), 1e-300)) - np.log(avar) - offset)

    solved = least_squares(residual, np.where(start > 0, 1.0, 0.0), bounds=(0.0, np.inf), method="trf",
                           x_scale=1.0)
    coef = np.where(solved.active_mask != 0, 0.0, solved.x * scale)   # a term held at its bound is zero
    model = np.maximum(columns @ coef, 1e-300)
    return coef, columns * (weight / model)[:, None]


def allan_minimum(result: AllanResult, rate_unit_in_dps: float = 1.0) -> dict:
    """Return the Allan-deviation minimum and the bias instability read from it as σ_min/0.664 (deg/h).

    This is the conventional reading (IEEE Std 952 C.1). It equals the fitted B only when flicker
    noise dominates at the minimum; otherwise it is an upper bound of it.
    """
    j = int(np.argmin(result.deviation))
    sigma = float(result.deviation[j]) * rate_unit_in_dps * HOUR
    return {"tau_s": float(result.tau[j]), "deviation": {"value": sigma, "unit": "deg/h"},
            "bias_instability": {"value": sigma / FLICKER_FLOOR, "unit": "deg/h"}}


def noise_in_field_units(fit: NoiseFit, rate_unit_in_dps: float) -> dict:
    """Return the fit in the field's units, given the data's rate unit in deg/s (1 for deg/s)."""
    k = rate_unit_in_dps
    units = {  # name: (unit, factor from (deg/s)·s^p)
        "quantization": ("deg", k * 1.0),               # Q: angle, r·s
        "angle_random_walk": ("deg/sqrt(h)", k * math.sqrt(HOUR)),  # r/√Hz = r·√s → deg/√h ×60
        "bias_instability": ("deg/h", k * HOUR),
        "rate_random_walk": ("deg/h/sqrt(h)", k * HOUR * math.sqrt(HOUR)),
        "rate_ramp": ("deg/h/h", k * HOUR * HOUR),
    }
    out = {}
    for name, (unit, factor) in units.items():
        out[name] = {"value": fit.values[name] * factor, "unit": unit, "sigma": fit.sigmas[name] * factor}
    n = fit.values["angle_random_walk"] * k
    out["angle_random_walk"]["rate_noise_density_one_sided"] = {"value": math.sqrt(2.0) * n, "unit": "deg/s/sqrt(Hz)"}
    out["angle_random_walk"]["rate_noise_density_two_sided"] = {"value": n, "unit": "deg/s/sqrt(Hz)"}
    out["bias_instability"]["allan_floor"] = {"value": FLICKER_FLOOR * fit.values["bias_instability"] * k * HOUR,
                                              "unit": "deg/h", "note": "B = floor/0.664"}
    return out
