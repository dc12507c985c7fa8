"""Allan-family deviations of gyro output (IEEE Std 952 Annex C, IEEE Std 1431; NIST SP 1065 §5.2).

Holds `allan_deviation(data, …)` for the overlapping Allan (``oadev``, the default), Allan
(``adev``), modified Allan (``mdev``), time (``tdev``), Hadamard (``hdev``), overlapping Hadamard
(``ohdev``) and total (``totdev``) deviations, on rate samples (gyro output, the default) or on
phase (angle) samples; `tau_list` for the τ choices ``octave``, ``decade``, ``all`` or explicit
values.

Definitions, with phase x_i (N points, spacing τ0), rate samples y_i = (x_{i+1} − x_i)/τ0 (M = N − 1),
τ = m τ0, and ȳ_i the mean of y over m samples starting at i:
    AVAR  = Σ (ȳ_{i+m} − ȳ_i)² / (2 n),  i = 0, m, 2m, …       (adev)
    OAVAR = same over every i, n = M − 2m + 1                   (oadev)
    HVAR  = Σ (ȳ_{i+2m} − 2ȳ_{i+m} + ȳ_i)² / (6 n)            (hdev, and ohdev over every i)
    MVAR  = Σ_j [Σ_{i=j}^{j+m−1} (x_{i+2m} − 2x_{i+m} + x_i)]² / (2 m² τ² (N − 3m + 1))
    TVAR  = τ² MVAR / 3
    TOTVAR = Σ_{i=1}^{N−2} (x*_{i−m} − 2x*_i + x*_{i+m})² / (2 τ² (N − 2)), x* the data reflected
             about both end points (x*_{−j} = 2x_0 − x_j, x*_{N−1+j} = 2x_{N−1} − x_{N−1−j})

Speed and memory. ``adev``, ``oadev``, ``hdev`` and ``ohdev`` for all τ come from one pass over
the rate samples (`_difference_sums`, compiled, both cores). Every offset i + j·m that some τ needs
is a stream carrying its running phase through the data block by block, so the differences of a
block are vector arithmetic and the data are read once from memory for all τ. Nothing the size of
the input is allocated: peak memory is the input array plus (number of streams) × 2048 doubles, and
a memory-mapped ``.npy`` is read straight from disk. ``mdev``, ``tdev`` and ``totdev`` work on the
phase and use up to four temporary arrays of the input's size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

DEVIATIONS = ("oadev", "adev", "mdev", "tdev", "hdev", "ohdev", "totdev")
TAU_CHOICES = ("octave", "decade", "all")


class AllanError(ValueError):
    """Input that has no Allan deviation: too short, not finite, a bad τ list. Names the fix."""


@dataclass
class AllanResult:
    """Deviations at each τ, with the number of terms each estimate averages.

    tau (s), deviation (the data's rate unit, or fractional frequency for phase in seconds),
    factor (m = τ/τ0), terms (number of differences summed), left_out (τ dropped, with why).
    """

    kind: str
    tau: np.ndarray
    deviation: np.ndarray
    factor: np.ndarray
    terms: np.ndarray
    tau0: float
    left_out: list = field(default_factory=list)


BLOCK = 2048
"""Positions per block of the fused kernel: its buffers (streams × BLOCK doubles) stay in L2."""


@njit(cache=True)
def _phase_values(y, positions, mean):
    """Phase x(p) = Σ_{q<p} (y_q − mean) at sorted ``positions``, by one chain of additions from x(0) = 0."""
    out = np.empty(positions.shape[0])
    x = 0.0
    q = 0
    for j in range(positions.shape[0]):
        target = min(positions[j], y.shape[0])  # a stream that starts past the end is never read
        while q < target:
            x += y[q] - mean
            q += 1
        out[j] = x
    return out


@njit(cache=True, fastmath={"reassoc", "contract"})
def _block_sum(buf, rows, coef, n):
    """Σ_t (Σ_j coef_j · buf[rows_j, t])² over the first n columns (vectorised)."""
    total = 0.0
    if rows.shape[0] == 3:
        r0, r1, r2 = buf[rows[0]], buf[rows[1]], buf[rows[2]]
        c0, c1, c2 = coef[0], coef[1], coef[2]
        for t in range(n):
            d = c0 * r0[t] + c1 * r1[t] + c2 * r2[t]
            total += d * d
    else:
        r0, r1, r2, r3 = buf[rows[0]], buf[rows[1]], buf[rows[2]], buf[rows[3]]
        c0, c1, c2, c3 = coef[0], coef[1], coef[2], coef[3]
        for t in range(n):
            d = c0 * r0[t] + c1 * r1[t] + c2 * r2[t] + c3 * r3[t]
            total += d * d
    return total


@njit(cache=True)
def _segment_sums(y, offsets, rows, coef, factors, span, start, stop, mean, non_overlapping):
    """Sums of squared phase differences for positions [start, stop), every m at once.

    Stream s holds the phase at positions i + offsets[s] for the block of i; all streams reach a
    position by the same chain of additions, so their values are those of one cumulative sum.
    """
    n_rate = y.shape[0]
    k_count = factors.shape[0]
    n_streams = offsets.shape[0]
    over = np.zeros(k_count)
    non = np.zeros(k_count)
    non_n = np.zeros(k_count, dtype=np.int64)
    current = _phase_values(y, start + offsets, mean)
    buf = np.empty((n_streams, BLOCK + 8))  # one cache line of padding: rows 16 KB apart alias
    last_offset = offsets[n_streams - 1]
    for block in range(start, stop, BLOCK):
        n = min(BLOCK, stop - block)
        if block + last_offset + n < n_rate:
            # every stream has n more samples: four streams advance side by side, their running
            # phases in registers (one stream's additions form a chain that waits on itself)
            s = 0
            while s + 4 <= n_streams:
                f0, f1, f2, f3 = block + offsets[s], block + offsets[s + 1], block + offsets[s + 2], block + offsets[s + 3]
                x0, x1, x2, x3 = current[s], current[s + 1], current[s + 2], current[s + 3]
                r0, r1, r2, r3 = buf[s], buf[s + 1], buf[s + 2], buf[s + 3]
                for t in range(n):
                    r0[t] = x0
                    r1[t] = x1
                    r2[t] = x2
                    r3[t] = x3
                    x0 += y[f0 + t] - mean
                    x1 += y[f1 + t] - mean
                    x2 += y[f2 + t] - mean
                    x3 += y[f3 + t] - mean
                current[s], current[s + 1], current[s + 2], current[s + 3] = x0, x1, x2, x3
                s += 4
            while s < n_streams:
                first = block + offsets[s]
                x = current[s]
                row = buf[s]
                for t in range(n):
                    row[t] = x
                    x += y[first + t] - mean
                current[s] = x
                s += 1
        else:
            for s in range(n_streams):
                first = block + offsets[s]
                valid = min(n, n_rate - first + 1)  # phase positions run 0 … n_rate
                x = current[s]
                for t in range(valid):
                    buf[s, t] = x
                    if first + t < n_rate:
                        x += y[first + t] - mean
                current[s] = x
        for k in range(k_count):
            m = factors[k]
            count = min(n, n_rate - span[k] - block + 1)  # positions i with i + span ≤ n_rate
            if count <= 0:
                continue
            over[k] += _block_sum(buf, rows[k], coef, count)
            if non_overlapping:
                t = (m - block % m) % m
                while t < count:
                    d = 0.0
                    for j in range(rows.shape[1]):
                        d += coef[j] * buf[rows[k, j], t]
                    non[k] += d * d
                    non_n[k] += 1
                    t += m
    return over, non, non_n


@njit(cache=True, parallel=True)
def _threaded_sums(y, offsets, rows, coef, factors, span, edges, mean, non_overlapping):
    """`_segment_sums` over the position ranges [edges[q], edges[q+1]), one per thread, summed."""
    n_parts = edges.shape[0] - 1
    k_count = factors.shape[0]
    over = np.zeros((n_parts, k_count))
    non = np.zeros((n_parts, k_count))
    non_n = np.zeros((n_parts, k_count), dtype=np.int64)
    for q in prange(n_parts):
        o, nn, c = _segment_sums(y, offsets, rows, coef, factors, span, edges[q], edges[q + 1], mean,
                                 non_overlapping)
        over[q], non[q], non_n[q] = o, nn, c
    return over.sum(axis=0), non.sum(axis=0), non_n.sum(axis=0)


def _difference_sums(y, factors, order, mean, non_overlapping, threads: int = 2):
    """Overlapping and non-overlapping sums of squared phase differences of ``order`` (2: Allan,
    3: Hadamard) for every averaging factor, in one pass over the rate samples.

    Returns (overlapping sums, their counts, non-overlapping sums, their counts), one per factor.
    """
    coef = np.array([1.0, -2.0, 1.0]) if order == 2 else np.array([-1.0, 3.0, -3.0, 1.0])
    multiples = np.outer(factors, np.arange(order + 1))
    offsets = np.unique(multiples)
    rows = np.searchsorted(offsets, multiples).astype(np.int64)
    span = (order * factors).astype(np.int64)
    positions = y.shape[0] - int(span.min()) + 1
    edges = np.linspace(0, positions, threads + 1).astype(np.int64)
    over, non, non_n = _threaded_sums(y, offsets.astype(np.int64), rows, coef, factors, span, edges, mean,
                                      non_overlapping)
    return over, y.shape[0] - span + 1, non, non_n


def tau_list(n_points: int, tau0: float, taus="octave") -> np.ndarray:
    """Averaging factors m (ascending, unique) for ``taus`` = octave | decade | all | sequence of τ in s."""
    if isinstance(taus, str):
        if taus == "octave":
            return 2 ** np.arange(0, max(1, int(math.log2(max(n_points, 2))) + 1))
        if taus == "decade":
            decades = 10 ** np.arange(0, max(1, int(math.log10(max(n_points, 2))) + 1))
            return np.unique(np.concatenate([decades, 2 * decades, 4 * decades]))
        if taus == "all":
            return np.arange(1, n_points + 1)
        raise AllanError(f"unknown τ choice '{taus}'; use octave, decade, all, or a list of τ in seconds")
    values = np.asarray(taus, dtype=float)
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise AllanError("τ values must be positive numbers of seconds")
    factors = np.rint(values / tau0).astype(np.int64)
    if np.any(np.abs(factors * tau0 - values) > 1e-9 * values) or np.any(factors < 1):
        bad = values[(np.abs(factors * tau0 - values) > 1e-9 * values) | (factors < 1)][0]
        raise AllanError(f"τ = {bad:g} s is not a whole multiple of the sample interval τ0 = {tau0:g} s")
    return np.unique(factors)


CHECK_CHUNK = 1 << 22
"""Samples per chunk of the finiteness check, so that a memory-mapped log is checked in bounded memory."""


def _check(data: np.ndarray, what: str) -> np.ndarray:
    data = np.asarray(data)
    if data.ndim != 1:
        raise AllanError(f"{what}: expected one column of samples, got an array of shape {data.shape}")
    if not np.issubdtype(data.dtype, np.number):
        raise AllanError(f"{what}: the samples are not numbers (dtype {data.dtype})")
    count, first = 0, None
    for start in range(0, data.size, CHECK_CHUNK):
        bad = np.flatnonzero(~np.isfinite(data[start:start + CHECK_CHUNK]))
        if bad.size and first is None:
            first = start + int(bad[0])
        count += bad.size
    if count:
        raise AllanError(f"{what}: sample {first} (0-based) is {data[first]}; {count} samples are NaN or "
                         "infinite; remove or fill them (a gap changes the statistics, it is not skipped silently)")
    return data


def _phase(y: np.ndarray, tau0: float) -> np.ndarray:
    x = np.empty(y.size + 1)
    x[0] = 0.0
    np.cumsum(y, out=x[1:])
    x[1:] *= tau0
    return x


def _mvar(x, m, tau):
    s = x[2 * m:] - 2.0 * x[m:-m] + x[:-2 * m]
    c = np.concatenate([[0.0], np.cumsum(s)])
    v = c[m:] - c[:-m]
    return float(np.sum(v * v)) / (2.0 * m * m * tau * tau * v.size), v.size


def _totvar(x, m, tau):
    n = x.size
    inner = x[1:n - 1]
    ext = np.concatenate([2.0 * x[0] - inner[::-1], x, 2.0 * x[-1] - inner[::-1]])
    centre = np.arange(1, n - 1) + (n - 2)
    d = ext[centre - m] - 2.0 * ext[centre] + ext[centre + m]
    return float(np.sum(d * d)) / (2.0 * tau * tau * (n - 2)), n - 2


def allan_deviation(data, fs: float | None = None, tau0: float | None = None, kind: str = "oadev",
                    taus="octave", phase: bool = False, what: str = "data") -> AllanResult:
    """Allan-family deviation of rate samples (default) or phase samples (``phase=True``).

    Parameters
    ----------
    data : 1-D array. Rate samples (e.g. gyro output in deg/s; the deviation comes out in the same
        unit) or phase samples (angle, or time error in s).
    fs, tau0 : sample rate (Hz) or sample interval (s); one of them.
    kind : one of `DEVIATIONS`.
    taus : ``"octave"``, ``"decade"``, ``"all"`` or τ values in s (whole multiples of τ0).
    what : name of the data in messages (file and column).

    A τ too long for the data is left out and listed in ``left_out``; constant data give zeros.
    """
    if kind not in DEVIATIONS:
        raise AllanError(f"unknown deviation '{kind}'; choose one of {', '.join(DEVIATIONS)}")
    if (fs is None) == (tau0 is None):
        raise AllanError("give the sample rate (fs, Hz) or the sample interval (tau0, s), one of them")
    tau0 = float(tau0) if tau0 is not None else 1.0 / float(fs)
    if not (tau0 > 0 and math.isfinite(tau0)):
        raise AllanError(f"sample interval {tau0:g} s must be a positive number")
    data = _check(data, what)
    if phase:
        if data.size < 3:
            raise AllanError(f"{what}: {data.size} phase samples; at least 3 are needed")
        rate = np.diff(data.astype(np.float64)) / tau0
    else:
        if data.size < 2:
            raise AllanError(f"{what}: {data.size} rate samples; at least 2 are needed")
        rate = data if data.dtype == np.float64 else data.astype(np.float64)
    n_rate = rate.size
    mean = float(np.mean(rate))
    windows = {"adev": 2, "oadev": 2, "hdev": 3, "ohdev": 3, "mdev": 3, "tdev": 3, "totdev": 1}[kind]
    factors = tau_list(n_rate, tau0, taus)
    usable = factors[factors * windows <= n_rate]
    if kind == "totdev":
        usable = factors[factors <= n_rate]
    left_out = [(float(m * tau0), f"needs {windows * m} samples, the data have {n_rate}")
                for m in factors if m not in set(usable.tolist())]
    tau = usable * tau0
    if kind in ("adev", "oadev", "hdev", "ohdev"):
        over, over_n, non, non_n = _difference_sums(np.ascontiguousarray(rate), usable.astype(np.int64), windows,
                                                    mean, kind in ("adev", "hdev"))
        norm = 2.0 if windows == 2 else 6.0
        if kind.startswith("o"):
            var, terms = over / (norm * usable**2 * over_n), over_n
        else:
            var, terms = non / (norm * usable**2 * non_n), non_n
    else:
        x = data.astype(np.float64) if phase else _phase(rate, tau0)
        x = x - x[0]
        pairs = [(_totvar if kind == "totdev" else _mvar)(x, int(m), m * tau0) for m in usable]
        var = np.array([p[0] for p in pairs])
        terms = np.array([p[1] for p in pairs], dtype=np.int64)
        if kind == "tdev":
            var = var * tau**2 / 3.0
    return AllanResult(kind=kind, tau=tau, deviation=np.sqrt(np.maximum(var, 0.0)), factor=usable,
                       terms=np.asarray(terms), tau0=tau0, left_out=left_out)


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
    """Identified noise coefficients (in the data's rate unit r: Q in r·s, N in r/√Hz … see `units`)."""

    values: dict
    sigmas: dict
    model_deviation: np.ndarray
    tau_range: tuple = (0.0, math.inf)


FIT_MIN_FACTOR = 10
"""The noise fit starts at τ = 10 τ0 by default: a sensor's low-pass filters and quantiser correlate
the first few samples, and the five-term model assumes white noise at τ well above them."""


def fit_noise(result: AllanResult, edf, tau_range: tuple[float, float] | None = None) -> NoiseFit:
    """Weighted least squares of the five-term model to an (overlapping) Allan variance.

    Each τ is weighted by its estimate's inverse variance, edf/(2σ̂⁴), with σ̂² the measured value
    and edf per τ (`allan_edf.intervals`, Greenhall–Riley)
    (weighting by the model instead lets an overshoot lower its own weight and run away). The
    coefficients c_j ≥ 0 (scipy.optimize.nnls, on unit-norm columns: they span many decades); a term
    the data do not show comes out 0, with its one-sigma room as its sigma.
    """
    from scipy.optimize import nnls

    tau, avar = result.tau, result.deviation**2
    low, high = tau_range if tau_range is not None else (FIT_MIN_FACTOR * result.tau0, math.inf)
    keep = (avar > 0) & (tau >= low * (1 - 1e-9)) & (tau <= high * (1 + 1e-9))
    if keep.sum() < 2:
        raise AllanError(f"fewer than 2 non-zero Allan variances with τ in [{low:g}, {high:g}] s to fit the noise "
                         "terms; widen the range (--fit-taus MIN:MAX) or use a longer log")
    tau, avar = tau[keep], avar[keep]
    edf = np.asarray(edf, dtype=float)[keep]
    w = np.sqrt(edf / 2.0) / avar                # sqrt of the inverse variance of each σ² estimate
    design = noise_model_columns(tau) * w[:, None]
    scale = np.linalg.norm(design, axis=0)
    scaled, _ = nnls(design / scale, avar * w)
    coef = scaled / scale
    cov = np.linalg.pinv(design.T @ design)
    values, sigmas = {}, {}
    for j, name in enumerate(NOISE_TERMS):
        c, sc = coef[j], math.sqrt(max(cov[j, j], 0.0))
        values[name] = math.sqrt(c)
        # σ of sqrt(c): sc/(2 sqrt c); at c = 0 the one-sigma room is sqrt(sc)
        sigmas[name] = sc / (2.0 * math.sqrt(c)) if c > 0 else math.sqrt(sc)
    return NoiseFit(values, sigmas, np.sqrt(noise_model_columns(result.tau) @ coef),
                    (float(tau.min()), float(tau.max())))


def allan_minimum(result: AllanResult, rate_unit_in_dps: float = 1.0) -> dict:
    """The Allan-deviation minimum and the bias instability read from it as σ_min/0.664 (deg/h).

    This is the conventional reading (IEEE Std 952 C.1). It equals the fitted B only when flicker
    noise dominates at the minimum; otherwise it is an upper bound of it.
    """
    j = int(np.argmin(result.deviation))
    sigma = float(result.deviation[j]) * rate_unit_in_dps * 3600.0
    return {"tau_s": float(result.tau[j]), "deviation": {"value": sigma, "unit": "deg/h"},
            "bias_instability": {"value": sigma / FLICKER_FLOOR, "unit": "deg/h"}}


def noise_in_field_units(fit: NoiseFit, rate_unit_in_dps: float) -> dict:
    """The fit in the field's units, given the data's rate unit in deg/s (1 for deg/s)."""
    k = rate_unit_in_dps
    units = {  # name: (unit, factor from (deg/s)·s^p)
        "quantization": ("deg", k * 1.0),               # Q: angle, r·s
        "angle_random_walk": ("deg/sqrt(h)", k * 60.0),  # r/√Hz = r·√s → deg/√h ×60
        "bias_instability": ("deg/h", k * 3600.0),
        "rate_random_walk": ("deg/h/sqrt(h)", k * 3600.0 * 60.0),
        "rate_ramp": ("deg/h/h", k * 3600.0 * 3600.0),
    }
    out = {}
    for name, (unit, factor) in units.items():
        out[name] = {"value": fit.values[name] * factor, "unit": unit, "sigma": fit.sigmas[name] * factor}
    n = fit.values["angle_random_walk"] * k
    out["angle_random_walk"]["rate_noise_density_one_sided"] = {"value": math.sqrt(2.0) * n, "unit": "deg/s/sqrt(Hz)"}
    out["angle_random_walk"]["rate_noise_density_two_sided"] = {"value": n, "unit": "deg/s/sqrt(Hz)"}
    out["bias_instability"]["allan_floor"] = {"value": FLICKER_FLOOR * fit.values["bias_instability"] * k * 3600,
                                              "unit": "deg/h", "note": "B = floor/0.664"}
    return out
