"""Howe's total deviations and Theo1: the Allan family's estimators for long τ from short records.

Holds the kernels behind ``allan_deviation(kind=…)`` for
- ``mtotdev``, the modified total deviation (NIST SP 1065 §5.2.12): for each of the N − 3m + 1
  subsequences of 3m phase points, its slope (the difference of the means of its two halves over
  the distance between their centres) is removed, it is extended to 9m points by its mirror image
  at both ends, and the mean square of the 6m second differences of m-point averages is taken;
  MTOTVAR = mean over the subsequences / (2 τ²);
- ``ttotdev``, the time total deviation, τ · MTOT / √3 (§5.2.13);
- ``htotdev``, the Hadamard total deviation (§5.2.14): the same procedure on the 3m-point
  subsequences of frequency (rate) samples, divided by 6; at m = 1 the overlapping Hadamard
  variance;
- ``theo1``, Theo1 (§5.2.15): at even m ≥ 2, τ = 0.75 m τ0,
  THEO1 = Σ_{i<N−m} Σ_{δ<m/2} [(x_i − x_{i−δ+m/2}) + (x_{i+m} − x_{i+δ+m/2})]² / (m/2 − δ)
          / (0.75 (N − m) (m τ0)²).

`bias` gives the divisors that remove their bias at a noise type (``bias_removal``). Each costs
O(N·m) per τ: the subsequences are not shifts of one another (each has its own slope and mirror
images), and Theo1 weighs every lag up to m/2. `WORK_LIMIT` bounds the work of one τ list.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["BIASED", "EXTENDED", "HTOT_BIAS", "MTOT_BIAS", "WORK_LIMIT", "bias", "extended_variance", "points_needed",
           "theo1_factors", "work"]

EXTENDED = ("mtotdev", "ttotdev", "htotdev", "theo1")
BIASED = ("mtotdev", "ttotdev", "htotdev")
"""The statistics `bias` removes a bias from."""

WORK_LIMIT = 2e10
"""Most multiply-adds the τ of one call may take together (about 10 s on two cores); a τ past it is
left out with the reason, and the overlapping Allan or total deviation serves there."""

HTOT_BIAS = {0: -0.005, -1: -0.149, -2: -0.229, -3: -0.283, -4: -0.321}
"""a(α): E[HTOTVAR] = (1 + a) HVAR for the FM noises (Howe and Tasset 2005, Table I; NIST SP 1065
§5.2.14). PM noise (α > 0) has no bias."""

MTOT_BIAS = {2: 0.94, 1: 0.83, 0: 0.73, -1: 0.70, -2: 0.69}
"""B(α) by which Stable32 divides MTOTVAR and TTOTVAR (W. J. Riley, "Confidence intervals and bias
corrections for the Stable32 variance functions"): Stable32 1.53's all-τ tables of PHASE.DAT carry
0.73 at its white-FM rows and 0.83 at its flicker-PM rows (`tests/test_allan_family.py`); 1.60's do
not."""


def bias(kind: str, factors, alphas) -> np.ndarray:
    """Return the divisor of each variance of ``kind`` for bias removal at noise types ``alphas`` (1: none).

    htotdev: 1 + a(α) (`HTOT_BIAS`), none at m = 1 (the overlapping Hadamard variance) or for PM
    noise; mtotdev, ttotdev: `MTOT_BIAS`; the other statistics: none.
    """
    out = []
    for m, a in zip(factors, alphas, strict=True):
        if kind == "htotdev":
            out.append(1.0 if int(m) == 1 else 1.0 + HTOT_BIAS.get(int(a), 0.0))
        elif kind in ("mtotdev", "ttotdev"):
            out.append(MTOT_BIAS[min(max(int(a), -2), 2)])
        else:
            out.append(1.0)
    return np.asarray(out)


CHUNK = 256
"""Subsequences per task of the kernels; fixed, so the sums are the same bits on any thread count."""


@njit(cache=True)
def _extended_mean_square(seg, m, work):
    """Mean of the 6m squared second differences of m-averages of ``seg`` (3m points) detrended and mirrored to 9m."""
    n3 = 3 * m
    half = n3 // 2
    centre = 0.0
    for k in range(n3):
        centre += seg[k]
    centre /= n3
    first = 0.0
    second = 0.0
    for k in range(half):
        first += seg[k]
        second += seg[n3 - half + k]
    slope = (second - first) / half / (n3 - half)
    # work[j] is the running sum of the extended sequence: mirror, the detrended points, mirror
    mid = 0.5 * (n3 - 1)
    w = 0.0
    work[0] = 0.0
    for k in range(n3):
        w += seg[n3 - 1 - k] - centre - slope * (n3 - 1 - k - mid)
        work[k + 1] = w
    for k in range(n3):
        w += seg[k] - centre - slope * (k - mid)
        work[n3 + k + 1] = w
    for k in range(n3):
        w += seg[n3 - 1 - k] - centre - slope * (n3 - 1 - k - mid)
        work[2 * n3 + k + 1] = w
    total = 0.0
    for j in range(6 * m):
        z = (work[j + 3 * m] - 3.0 * work[j + 2 * m] + 3.0 * work[j + m] - work[j]) / m
        total += z * z
    return total / (6 * m)


@njit(cache=True, parallel=True)
def _extended_sum(data, m):
    """Σ over the subsequences of `_extended_mean_square`, in fixed chunks summed in order."""
    count = data.size - 3 * m + 1
    chunks = (count + CHUNK - 1) // CHUNK
    partial = np.zeros(chunks)
    for c in prange(chunks):
        work = np.empty(9 * m + 1)
        s = 0.0
        for n in range(c * CHUNK, min((c + 1) * CHUNK, count)):
            s += _extended_mean_square(data[n:n + 3 * m], m, work)
        partial[c] = s
    return partial.sum()


@njit(cache=True, parallel=True)
def _theo1_sum(x, m):
    """Σ_i Σ_δ [(x_i − x_{i−δ+m/2}) + (x_{i+m} − x_{i+δ+m/2})]² / (m/2 − δ), i < N − m, δ < m/2."""
    count = x.size - m
    h = m // 2
    chunks = (count + CHUNK - 1) // CHUNK
    partial = np.zeros(chunks)
    for c in prange(chunks):
        s = 0.0
        for i in range(c * CHUNK, min((c + 1) * CHUNK, count)):
            for d in range(h):
                t = (x[i] - x[i - d + h]) + (x[i + m] - x[i + d + h])
                s += t * t / (h - d)
        partial[c] = s
    return partial.sum()


def theo1_factors(factors: np.ndarray) -> np.ndarray:
    """Theo1's averaging factors from a τ list's: even, at least 2 (τ = 0.75 m τ0)."""
    m = np.asarray(factors, dtype=np.int64)
    return np.unique(np.maximum(2, m + (m % 2)))


def extended_variance(kind: str, x: np.ndarray, m: int, tau0: float) -> tuple[float, int]:
    """Return the variance of ``kind`` (one of `EXTENDED`) at factor m, and the number of terms it averages.

    Parameters
    ----------
    kind : str
        mtotdev, ttotdev, htotdev (raw) or theo1.
    x : numpy.ndarray
        (N,) phase samples (htotdev takes their differences, the frequency), float64.
    m : int
        Averaging factor (Theo1: even; its τ is 0.75 m τ0).
    tau0 : float
        Sample interval, s.

    Returns
    -------
    variance : float
        In the phase unit per second, squared (ttotdev: the phase unit squared).
    terms : int
        Subsequences (total deviations) or squared differences, (N − m)·m/2 (Theo1, as Stable32 counts).
    """
    tau = m * tau0
    if kind == "theo1":
        return _theo1_sum(x, m) / (0.75 * (x.size - m) * tau**2), (x.size - m) * (m // 2)
    if kind == "htotdev":
        y = np.diff(x) / tau0
        if m == 1:
            d = y[2:] - 2.0 * y[1:-1] + y[:-2]
            return float(np.dot(d, d)) / (6.0 * d.size), d.size
        return _extended_sum(y, m) / (6.0 * (y.size - 3 * m + 1)), y.size - 3 * m + 1
    count = x.size - 3 * m + 1
    var = _extended_sum(x, m) / (2.0 * tau**2 * count)
    return (var * tau**2 / 3.0 if kind == "ttotdev" else var), count


def work(kind: str, n: int, m: int) -> float:
    """Multiply-adds of one τ: about 25 per point of each 9m extension, m/2 lags per Theo1 position."""
    return (n - m) * m / 2 if kind == "theo1" else 25.0 * m * max(n - 3 * m + 1, 0)


def points_needed(kind: str, m: int) -> int:
    """Phase points one τ needs: 3m (3m + 1 for htotdev's frequency), m + 1 for Theo1."""
    return m + 1 if kind == "theo1" else 3 * m + (1 if kind == "htotdev" else 0)
