"""The covariance of a log's window means under the gyro's noise (white, flicker, rate random walk), for the generalised least-squares fit of the error model.

Noise figures N (angle random walk, rad/√s), B (bias instability, rad/s) and K (rate random walk,
rad/s/√s), from the device or an Allan analysis (`tfgyro allan` on a static log). For window means
of length T_w at times t_i (s from the log's start):
    white    N²/T_w on the diagonal;
    flicker  Σ_k σ_k² exp(−|t_i − t_j|/τ_k): Gauss–Markov terms, three per decade from T_w to 10× the
             log's length, σ_k² = B²·Δln τ/π (two-sided PSD B²/(2πf)), the construction the simulator
             uses. Its long-τ part is a random offset of the log's bias (about 0.86 B): why a bias seen
             in separate logs carries run-to-run scatter;
    rate random walk  K²·min(t_i, t_j).
"""

from __future__ import annotations

import math

import numpy as np

PER_DECADE = 3


def window_covariance(times, window_s: float, n_arw: float, b_instability: float, k_rrw: float,
                      duration: float) -> np.ndarray:
    """Covariance matrix (rad/s)² of the window means at ``times`` (s) of one log."""
    t = np.asarray(times, dtype=float)
    cov = np.eye(t.size) * (n_arw**2 / window_s)
    if b_instability > 0:
        tau_min, tau_max = window_s, max(10.0 * duration, 100.0 * window_s)
        n = max(2, int(math.ceil(PER_DECADE * math.log10(tau_max / tau_min))) + 1)
        taus = np.geomspace(tau_min, tau_max, n)
        variance = b_instability**2 * math.log(taus[1] / taus[0]) / math.pi
        lag = np.abs(t[:, None] - t[None, :])
        for tau in taus:
            cov += variance * np.exp(-lag / tau)
    if k_rrw > 0:
        cov += k_rrw**2 * np.minimum(t[:, None], t[None, :])
    return cov


def whitener(cov: np.ndarray):
    """Return a function z ↦ L⁻¹ z with L Lᵀ = cov (Cholesky), for columns and targets alike."""
    from scipy.linalg import solve_triangular

    factor = np.linalg.cholesky(cov)

    def apply(z):
        return solve_triangular(factor, z, lower=True)
    return apply
