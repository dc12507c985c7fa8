"""The posterior of a unit's physical parameters given its calibration: MAP, Laplace, and a sampling check.

In the normal scores z of the tolerances the prior is N(0, R) and the likelihood is that of the
calibration's coefficients y with covariance C around the model's f(z). The posterior's mode is
the least-squares solution of the whitened residuals [W (f(z) − y); L_R⁻¹ z] (scipy's
`least_squares`, trust-region reflective, within ±`SCORE_BOUND`). Around it the posterior is taken
as Gaussian with covariance (Jᵀ J)⁻¹ of those residuals (Laplace's approximation, exact for a
linear model). The problem is small (about ten parameters and ten coefficients) and nearly linear
near the design. Where it is not, importance sampling from that Gaussian shows it: `SAMPLES`
draws weighed by the exact posterior. When their mean or spread differ from Laplace's by more
than the thresholds, or the draws' effective share is low, the sampled moments and quantiles are
reported instead, and the diagnosis says so: drawn from a mixture of the Gaussian widened and the
prior, which covers a second mode or a curved ridge that the Gaussian misses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, sparse, stats

from .model import SCORE_BOUND, CoefficientModel, normal_logpdf
from .observation import Observation

__all__ = ["Posterior", "posterior", "posteriors", "log_posterior", "SAMPLES", "LEVEL"]

SAMPLES = 2048
"""Draws of the importance-sampling check."""
LEVEL = 0.95
"""The level of the reported intervals."""
MEAN_SHIFT = 0.2
"""Laplace holds when the sampled mean of every score is within 0.2 of its σ of the mode, …"""
SPREAD_CHANGE = 0.2
"""… its sampled σ within 20 % of Laplace's, …"""
EFFECTIVE_SHARE = 0.3
"""… and the importance weights keep at least 30 % of the draws' worth."""
WIDE_SAMPLES = 32768
"""Draws of the wider sampling that replaces Laplace where it does not hold."""
WIDEN = 2.0
"""The Gaussian half of that sampling's proposal has twice Laplace's σ."""


@dataclass(frozen=True)
class Posterior:
    """A unit's posterior in normal scores.

    Attributes
    ----------
    mean : numpy.ndarray
        (p,) posterior mean of the scores: the mode, or the sampled mean when Laplace does not hold.
    covariance : numpy.ndarray
        (p, p) posterior covariance (Laplace's, or the sampled one).
    low, high : numpy.ndarray
        (p,) the `LEVEL` interval of each score.
    mode : numpy.ndarray
        (p,) the posterior's mode (MAP).
    jacobian : numpy.ndarray
        (m, p) d(coefficients)/dz at the mode, SI.
    chi2 : float
        Σ of the whitened coefficient residuals² at the mode.
    dof : float
        m minus the parameters' effective number, tr(1 − R⁻¹ P).
    laplace : bool
        Whether the sampling check confirmed the Gaussian approximation.
    check : dict
        ``effective_share``, ``max_mean_shift``, ``max_spread_change`` of the sampling check.
    """

    mean: np.ndarray
    covariance: np.ndarray
    low: np.ndarray
    high: np.ndarray
    mode: np.ndarray
    jacobian: np.ndarray
    chi2: float
    dof: float
    laplace: bool
    check: dict

    @property
    def sigma(self) -> np.ndarray:
        """(p,) posterior σ of each score (the prior's is 1)."""
        return np.sqrt(np.diag(self.covariance))

    @property
    def p_value(self) -> float:
        """P(χ² ≥ chi2) for dof degrees of freedom: whether the model explains the coefficients at all."""
        return float(stats.chi2.sf(self.chi2, self.dof)) if self.dof > 0 else math.nan


def posterior(model: CoefficientModel, observation: Observation, seed: int = 0) -> Posterior:
    """Return the posterior of the toleranced parameters' scores given one calibration.

    Parameters
    ----------
    model : CoefficientModel
    observation : Observation
        Its ``terms`` are a subset of ``model.terms``.
    seed : int
        Seed of the sampling check's draws.

    Returns
    -------
    Posterior
    """
    return posteriors(model, [observation], [seed])[0]


def posteriors(model: CoefficientModel, observations: list[Observation], seeds: list[int]) -> list[Posterior]:
    """Return the posteriors of many units at once: one least-squares problem of independent blocks.

    The units share nothing, so the joint problem's minimum is each unit's own. Solved together,
    every evaluation of the model covers all units (`physics.coefficients` takes arrays), which is
    what makes a lot fast. The trust region's sparse solver (LSMR) handles the block-diagonal
    Jacobian. The result is each unit's `posterior`, to the solver's tolerance.

    Parameters
    ----------
    model : CoefficientModel
    observations : list of Observation
    seeds : list of int
        One per observation: the seed of its sampling check.

    Returns
    -------
    list of Posterior
    """
    n, p = len(observations), len(model.names)
    rows = [[model.terms.index(t) for t in o.terms] for o in observations]
    whites = [o.whitening() for o in observations]
    prior = np.linalg.inv(np.linalg.cholesky(model.tolerances.correlation))
    cache: dict = {}

    def evaluate(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = model.linearised(x.reshape(n, p))
        return cache[key]

    def residuals(x):
        values, _ = evaluate(x)
        z = x.reshape(n, p)
        return np.concatenate([np.concatenate([w @ (values[i, r] - o.values), prior @ z[i]])
                               for i, (w, r, o) in enumerate(zip(whites, rows, observations, strict=True))])

    def blocks(x):
        _, slope = evaluate(x)
        return [np.vstack([w @ slope[i][r], prior]) for i, (w, r) in enumerate(zip(whites, rows, strict=True))]

    def jacobian(x):
        parts = blocks(x)
        return parts[0] if n == 1 else sparse.block_diag(parts, format="csr")

    fit = optimize.least_squares(residuals, np.zeros(n * p), jac=jacobian, bounds=(-SCORE_BOUND, SCORE_BOUND),
                                 method="trf", tr_solver="exact" if n == 1 else "lsmr", x_scale=1.0,
                                 xtol=1e-12, ftol=1e-12, gtol=1e-10, max_nfev=100 + 20 * p)
    modes = fit.x.reshape(n, p)
    values, slope = evaluate(fit.x)
    covariances = [np.linalg.inv(b.T @ b) for b in blocks(fit.x)]
    draws = np.stack([np.random.Generator(np.random.PCG64(seed)).multivariate_normal(m, c, size=SAMPLES,
                                                                                      method="cholesky")
                      for m, c, seed in zip(modes, covariances, seeds, strict=True)])
    predicted = model(draws.reshape(n * SAMPLES, p)).reshape(n, SAMPLES, -1)
    r_inv = prior.T @ prior
    out = []
    for i, (o, w, r) in enumerate(zip(observations, whites, rows, strict=True)):
        misfit = w @ (values[i, r] - o.values)
        chi2 = float(misfit @ misfit)
        dof = len(r) - float(np.trace(np.eye(p) - r_inv @ covariances[i]))
        log_post = _log_density(predicted[i][:, r], draws[i], o.values, w, prior)
        out.append(_checked(model, o, modes[i], covariances[i], draws[i], log_post, slope[i][r], chi2, dof,
                            seeds[i]))
    return out


def _checked(model, observation, mode, covariance, draws, log_post, jacobian, chi2, dof, seed) -> Posterior:
    """Laplace's Gaussian at the mode, confirmed by importance sampling or replaced by a wider sampling's moments."""
    p = len(mode)
    weights, effective = _weights(log_post - normal_logpdf(draws, mode, covariance), draws)
    sampled_mean = weights @ draws
    sampled_cov = ((draws - sampled_mean) * weights[:, None]).T @ (draws - sampled_mean)
    sigma = np.sqrt(np.diag(covariance))
    shift = float(np.max(np.abs(sampled_mean - mode) / sigma))
    spread = float(np.max(np.abs(np.sqrt(np.diag(sampled_cov)) / sigma - 1.0)))
    laplace = effective >= EFFECTIVE_SHARE and shift <= MEAN_SHIFT and spread <= SPREAD_CHANGE
    check = {"samples": SAMPLES, "effective_share": effective, "max_mean_shift": shift, "max_spread_change": spread}
    tail = (1.0 - LEVEL) / 2.0
    if laplace:
        half = stats.norm.ppf(1.0 - tail) * sigma
        return Posterior(mode, covariance, mode - half, mode + half, mode, jacobian, chi2, dof, True, check)
    # Laplace does not hold: a defensive mixture (Hesterberg 1995) of the Gaussian at the mode, widened,
    # and the prior, which holds every mode and ridge the posterior may have
    prior = model.tolerances.correlation
    rng = np.random.Generator(np.random.PCG64([seed, 1]))
    n = WIDE_SAMPLES // 2
    wide = np.vstack([rng.multivariate_normal(mode, WIDEN**2 * covariance, size=n, method="cholesky"),
                      rng.multivariate_normal(np.zeros(p), prior, size=n, method="cholesky")])
    proposal = np.logaddexp(normal_logpdf(wide, mode, WIDEN**2 * covariance),
                            normal_logpdf(wide, np.zeros(p), prior)) - math.log(2.0)
    weights, effective = _weights(log_posterior(model, observation, wide) - proposal, wide)
    mean = weights @ wide
    cov = ((wide - mean) * weights[:, None]).T @ (wide - mean)
    check.update(wide_samples=WIDE_SAMPLES, wide_effective_samples=effective * WIDE_SAMPLES)
    low = np.array([_weighted_quantile(wide[:, j], weights, tail) for j in range(p)])
    high = np.array([_weighted_quantile(wide[:, j], weights, 1.0 - tail) for j in range(p)])
    return Posterior(mean, cov, low, high, mode, jacobian, chi2, dof, False, check)


def _weights(log_ratio: np.ndarray, draws: np.ndarray) -> tuple[np.ndarray, float]:
    """Normalised importance weights (draws outside the search bound get none) and their effective share."""
    inside = np.all(np.abs(draws) <= SCORE_BOUND, axis=1) & np.isfinite(log_ratio)
    log_ratio = np.where(inside, log_ratio, -np.inf)
    weights = np.exp(log_ratio - np.max(log_ratio))
    weights /= weights.sum()
    return weights, float(1.0 / np.sum(weights**2) / len(draws))


def log_posterior(model: CoefficientModel, observation: Observation, z: np.ndarray) -> np.ndarray:
    """Unnormalised log posterior of the scores ``z`` (n, p) given one observation, (n,)."""
    rows = [model.terms.index(t) for t in observation.terms]
    prior = np.linalg.inv(np.linalg.cholesky(model.tolerances.correlation))
    return _log_density(model(z)[:, rows], z, observation.values, observation.whitening(), prior)


def _log_density(predicted: np.ndarray, z: np.ndarray, values, white, prior) -> np.ndarray:
    """−½|W (f(z) − y)|² − ½|L_R⁻¹ z|² of each row: the log posterior up to its constant."""
    return -0.5 * np.sum(((predicted - values) @ white.T) ** 2, axis=1) - 0.5 * np.sum((z @ prior.T) ** 2, axis=1)


def _weighted_quantile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    order = np.argsort(values)
    cumulative = np.cumsum(weights[order])
    return float(np.interp(q, cumulative - weights[order] / 2.0, values[order]))
