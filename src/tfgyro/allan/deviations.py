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

The sums behind adev, oadev, hdev, ohdev, mdev, tdev and totdev come from `tfgyro.allan.sums`: numpy
on a short record, one compiled pass over the data otherwise (`tfgyro.allan.kernels`, whose
docstring says how). numba and the extended statistics' kernels (`tfgyro.allan.total`) load only for
what runs, so a short log's command does not wait for them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..display import html_table, short_repr
from ..exceptions import TfgyroError
from .gaps import gap_resistant_variance
from .kinds import BLOCK_PASS, DEVIATIONS
from .noise_id import noise_types
from .sums import NotFinite, PhaseSlices, difference_sums, drift_free_phase, modified_sums
from .time_error import TIME_ERRORS, time_error


class AllanError(TfgyroError):
    """Input that has no Allan deviation: too short, not finite, a bad τ list. Names the fix."""


@dataclass
class AllanResult:
    """Deviations at each τ, with the number of terms each estimate averages.

    tau (s), deviation (the data's rate unit, or fractional frequency for phase in seconds),
    factor (m = τ/τ0; Theo1's τ is 0.75 m τ0), terms (number of differences, subsequences or windows
    averaged), left_out (τ dropped, with why), rounded ((asked, used) τ pairs of a τ list that were
    not whole multiples of τ0), gaps (NaN samples skipped, ``gradev`` only). MTIE and TIE rms are
    in the phase unit (angle for gyro rate in deg/s: deg).

    Examples
    --------
    >>> from tfgyro import allan_deviation
    >>> r = allan_deviation(np.ones(100), fs=1.0, taus=[1.0])
    >>> r.kind, float(r.deviation[0])
    ('oadev', 0.0)
    """

    kind: str
    tau: np.ndarray
    deviation: np.ndarray
    factor: np.ndarray
    terms: np.ndarray
    tau0: float
    left_out: list = field(default_factory=list)
    rounded: list = field(default_factory=list)
    gaps: int = 0

    def __repr__(self) -> str:
        """Return a short description: the kind, the τ range and the minimum (no arrays)."""
        if not self.tau.size:
            return short_repr("AllanResult", kind=self.kind, taus=0)
        j = int(self.deviation.argmin())
        return short_repr("AllanResult", kind=self.kind, taus=int(self.tau.size),
                          tau_s=f"{self.tau[0]:.3g} … {self.tau[-1]:.3g}",
                          minimum=f"{self.deviation[j]:.3g} at {self.tau[j]:.3g} s")

    def _repr_html_(self) -> str:
        """Return a notebook's table: τ, deviation and terms at each τ."""
        rows = [(f"{t:.4g}", f"{d:.4g}", int(n)) for t, d, n in zip(self.tau, self.deviation, self.terms, strict=True)]
        return html_table(f"{self.kind}", ["τ (s)", self.kind, "terms"], rows)


def tau_list(n_points: int, tau0: float, taus="octave") -> np.ndarray:
    """Averaging factors m (ascending, unique) for ``taus`` = octave | decade | all | sequence of τ in s.

    A τ that is not a whole multiple of τ0 takes m = ⌊τ/τ0⌋, as allantools does (`tau_rounding`
    lists them); a τ below τ0 has no factor and is an error.
    """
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
        raise AllanError(f"τ values must be positive numbers of seconds, not {values.tolist()}", parameter="taus")
    factors = _floor_factors(values, tau0)
    if np.any(factors < 1):
        bad = values[factors < 1][0]
        raise AllanError(f"τ = {bad:g} s is shorter than the sample interval τ0 = {tau0:g} s", parameter="taus")
    return np.unique(factors)


TAU_SLACK = 1e-9
"""Relative slack of ⌊τ/τ0⌋, so that a τ written in decimals (0.3 s at 10 Hz is 2.9999…·τ0 in
binary) takes the factor it names."""


def _floor_factors(values: np.ndarray, tau0: float) -> np.ndarray:
    return np.floor(values / tau0 * (1.0 + TAU_SLACK)).astype(np.int64)


def tau_rounding(taus, tau0: float) -> list[tuple[float, float]]:
    """Return the (asked, used) τ pairs, s, of a τ list whose values are not whole multiples of τ0 (m = ⌊τ/τ0⌋)."""
    if isinstance(taus, str):
        return []
    values = np.asarray(taus, dtype=float)
    used = _floor_factors(values, tau0) * tau0
    return [(float(a), float(u)) for a, u in zip(values, used, strict=True) if abs(a - u) > TAU_SLACK * a]


CHECK_CHUNK = 1 << 22
"""Samples per chunk of the finiteness check, so that a memory-mapped log is checked in bounded memory."""


def _check(data: np.ndarray, what: str, finite: bool = True) -> np.ndarray:
    """Return the data as one numeric column; with ``finite``, also every sample finite (one pass)."""
    data = np.asarray(data)
    if data.ndim != 1:
        raise AllanError(f"{what}: expected one column of samples, got an array of shape {data.shape}")
    if not np.issubdtype(data.dtype, np.number):
        raise AllanError(f"{what}: the samples are not numbers (dtype {data.dtype})")
    if not finite:
        return data
    count, first = 0, None
    for start in range(0, data.size, CHECK_CHUNK):
        bad = np.flatnonzero(~np.isfinite(data[start:start + CHECK_CHUNK]))
        if bad.size and first is None:
            first = start + int(bad[0])
        count += bad.size
    if count:
        raise AllanError(f"{what}: row {(first or 0) + 1} is {data[first or 0]}; {count} samples are NaN or "
                         "infinite; remove or fill them (a gap changes the statistics, it is not skipped silently), or take "
                         "--deviation gradev, which leaves out the differences that span a NaN")
    return data


EDGE_CHUNK = 1 << 20
"""Positions per chunk of the total deviation's reflected ends, so that their temporaries stay small."""


def _reflected(x: PhaseSlices, k0: int, k1: int) -> np.ndarray:
    """x*(k) for k in [k0, k1): x reflected about both end points, x*(−j) = 2x_0 − x_j and x*(N−1+j) = 2x_{N−1} − x_{N−1−j} (NIST SP 1065 §5.2.11), from slices (1 − N < k0, k1 ≤ 2N − 2)."""
    n = x.size
    parts = []
    if k0 < 0:
        parts.append(2.0 * x.first - x.range(1 - min(k1, 0), 1 - k0)[::-1])
    if k0 < n and k1 > 0:
        parts.append(x.range(max(k0, 0), min(k1, n)))
    if k1 > n:
        first = max(k0, n)
        parts.append(2.0 * x.last - x.range(2 * (n - 1) - k1 + 1, 2 * (n - 1) - first + 1)[::-1])
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _total_edge_sum(x: PhaseSlices, m: int) -> float:
    """Σ (x*_{i−m} − 2x_i + x*_{i+m})² over the positions 1 ≤ i ≤ N−2 where a reflected point is needed: i < m or i > N−1−m (all of them when 2m > N − 1)."""
    n = x.size
    ranges = [(1, m), (n - m, n - 1)] if 2 * m <= n - 1 else [(1, n - 1)]
    total = 0.0
    if x.compiled:  # a long record: the compiled walk along the phase, no temporaries
        from .sums import reflected_edge_sum

        return sum(reflected_edge_sum(x.rate, x.mean, x.tau0, x.stored, x.chunk, lo, hi, m) for lo, hi in ranges)
    for lo, hi in ranges:
        for c0 in range(lo, hi, EDGE_CHUNK):
            c1 = min(c0 + EDGE_CHUNK, hi)
            d = _reflected(x, c0 - m, c1 - m) - 2.0 * x.range(c0, c1) + _reflected(x, c0 + m, c1 + m)
            total += float(np.dot(d, d))
    return total


def allan_deviation(data, fs: float | None = None, tau0: float | None = None, kind: str = "oadev",
                    taus="octave", phase: bool = False, what: str = "data",
                    bias_removal: bool = False) -> AllanResult:
    """Allan-family deviation of rate samples (default) or phase samples (``phase=True``).

    Parameters
    ----------
    data : array_like
        (n,) rate samples (e.g. gyro output in deg/s; the deviation comes out in the same unit) or
        phase samples (angle, or time error in s); a memory-mapped column is read in blocks.
    fs, tau0 : float, optional
        Sample rate (Hz) or sample interval (s); one of them.
    kind : str
        One of `DEVIATIONS`. ``gradev`` takes NaN samples as gaps; the others refuse them.
    taus : {"octave", "decade", "all"} or array_like
        τ values in s; one that is not a whole multiple of τ0 is rounded down to one (listed in
        ``rounded``). Theo1 takes the even factors at or above them, τ = 0.75 m τ0.
    phase : bool
        The samples are phase, not rate.
    what : str
        Name of the data in messages (file and column).
    bias_removal : bool
        ``htotdev``, ``mtotdev``, ``ttotdev``: divide by their bias at the identified noise type
        (`tfgyro.allan.total.bias`); the other statistics have none to remove.

    Returns
    -------
    AllanResult
        τ (s), deviation, factors and terms. A τ too long for the data is left out and listed in
        ``left_out``; constant data give zeros.

    Raises
    ------
    AllanError
        An unknown kind, no or two sample rates, non-finite samples (by index), too few samples.

    Examples
    --------
    >>> r = allan_deviation(np.random.default_rng(0).normal(size=10_000), fs=1.0, taus=[1.0])
    >>> round(float(r.deviation[0]), 1)
    1.0
    """
    if kind not in DEVIATIONS:
        raise AllanError(f"unknown deviation '{kind}'; choose one of {', '.join(DEVIATIONS)}")
    if (fs is None) == (tau0 is None):
        raise AllanError("give the sample rate (fs, Hz) or the sample interval (tau0, s), one of them")
    tau0 = float(tau0) if tau0 is not None else 1.0 / float(fs)  # type: ignore[arg-type]  # one of them is given
    if not (tau0 > 0 and math.isfinite(tau0)):
        raise AllanError(f"sample interval {tau0:g} s must be a positive number")
    if kind not in BLOCK_PASS:
        result = _other_statistic(kind, data, tau0, taus, phase, what, bias_removal)
        result.rounded = tau_rounding(taus, tau0)
        return result
    data = _check(data, what, finite=False)  # the block pass finds a sample that is not finite
    if phase:
        if data.size < 3:
            raise AllanError(f"{what}: {data.size} phase samples; at least 3 are needed")
        rate = np.diff(data.astype(np.float64)) / tau0
    else:
        if data.size < 2:
            raise AllanError(f"{what}: {data.size} rate samples; at least 2 are needed")
        rate = data if data.dtype == np.float64 else data.astype(np.float64)
    n_rate = rate.size
    windows = {"adev": 2, "oadev": 2, "hdev": 3, "ohdev": 3, "mdev": 3, "tdev": 3, "totdev": 1}[kind]
    factors = tau_list(n_rate, tau0, taus)
    usable = factors[factors * windows <= n_rate]
    if kind == "totdev":
        usable = factors[factors <= n_rate]
    left_out = [(float(m * tau0), f"needs {windows * m} samples, the data have {n_rate}")
                for m in np.setdiff1d(factors, usable)]
    tau = usable * tau0
    samples = np.ascontiguousarray(rate)
    # TOTVAR away from the ends is the overlapping Allan sum; only the ends see the reflection
    summed = usable[2 * usable <= n_rate] if kind == "totdev" else usable
    try:
        if kind in ("mdev", "tdev"):
            over, over_n = modified_sums(samples, tau0, summed.astype(np.int64))
            non, non_n = np.zeros(summed.size), over_n
        else:
            over, over_n, non, non_n = difference_sums(samples, summed.astype(np.int64), 2 if kind == "totdev"
                                                       else windows, kind in ("adev", "hdev"))
    except NotFinite:
        _check(data, what)  # names the first sample that is NaN or infinite
        var = np.full(usable.size, np.inf)  # finite samples whose squares overflow: said below
    else:
        var, terms = _variances(kind, rate, tau0, usable, summed, windows, over, over_n, non, non_n)
    if not np.all(np.isfinite(var)):
        raise AllanError(f"{what}: the sums of the samples overflow (largest magnitude "
                         f"{float(np.max(np.abs(rate))):g}); give the data in a smaller unit")
    return AllanResult(kind=kind, tau=tau, deviation=np.sqrt(np.maximum(var, 0.0)), factor=usable,
                       terms=np.asarray(terms), tau0=tau0, left_out=left_out, rounded=tau_rounding(taus, tau0))


def _variances(kind, rate, tau0, usable, summed, windows, over, over_n, non, non_n):
    """Each variance of ``kind`` and the number of terms it averages, from the block pass's sums."""
    tau, n_rate = usable * tau0, rate.size
    if kind == "totdev":
        x = PhaseSlices(rate, tau0)  # a frequency offset, like the centre, cancels in x*
        middle = np.zeros(usable.size)
        middle[:summed.size] = over * tau0**2
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is said by the caller
            edges = np.array([_total_edge_sum(x, int(m)) for m in usable])
        var, terms = (middle + edges) / (2.0 * tau**2 * (n_rate - 1)), np.full(usable.size, n_rate - 1)
    elif kind in ("mdev", "tdev"):
        var, terms = over / (2.0 * usable**2 * tau**2 * over_n), over_n
        if kind == "tdev":
            var = var * tau**2 / 3.0
    elif kind.startswith("o"):
        var, terms = over / ((2.0 if windows == 2 else 6.0) * usable**2 * over_n), over_n
    else:
        var, terms = non / ((2.0 if windows == 2 else 6.0) * usable**2 * non_n), non_n
    return var, terms


def _gap_checked(data: np.ndarray, what: str) -> tuple[np.ndarray, int]:
    """Return the samples as float64 and the number of NaN among them; an infinite sample is an error, not a gap."""
    values = np.asarray(data, dtype=np.float64)
    infinite = np.flatnonzero(np.isinf(values))
    if infinite.size:
        raise AllanError(f"{what}: row {int(infinite[0]) + 1} is {values[infinite[0]]}; {infinite.size} samples "
                         "are infinite (a gap is NaN); remove or mark them NaN")
    return values, int(np.count_nonzero(np.isnan(values)))


def _other_statistic(kind, data, tau0, taus, phase, what, bias_removal) -> AllanResult:
    """Compute the statistics outside the block pass: Howe's total deviations, Theo1, gradev, MTIE and TIE rms."""
    from .total import BIASED, EXTENDED, WORK_LIMIT, bias, extended_variance, points_needed, theo1_factors, work

    data = _check(data, what, finite=kind != "gradev")
    gaps = 0
    if kind == "gradev":
        x, gaps = _gap_checked(data, what)
        if gaps == x.size:
            raise AllanError(f"{what}: every sample is NaN")
        points = x.size + (0 if phase else 1)
    else:
        if data.size < (3 if phase else 2):
            raise AllanError(f"{what}: {data.size} samples; at least {3 if phase else 2} are needed")
        # rate is integrated about its mean, as allantools does: the statistics see the angle's wander
        with np.errstate(over="ignore", invalid="ignore"):
            x = data.astype(np.float64) if phase else drift_free_phase(np.asarray(data, dtype=np.float64), tau0)
        if not np.all(np.isfinite(x)):
            raise AllanError(f"{what}: the sums of the samples overflow (largest magnitude "
                             f"{float(np.max(np.abs(data))):g}); give the data in a smaller unit")
        points = x.size
    factors = tau_list(points - 1, tau0, taus)
    if kind == "theo1":
        factors = theo1_factors(factors)
    values, terms, kept, left_out = [], [], [], []
    spent = 0.0
    for m in (int(f) for f in factors):
        need = 2 * m + 1 if kind == "gradev" else (m + 1 if kind in TIME_ERRORS else points_needed(kind, m))
        if need > points:
            left_out.append((float(m * tau0), f"needs {need} phase points (τ = {m} τ0), the data give {points}"))
            continue
        cost = work(kind, points, m) if kind in EXTENDED else 0.0
        if spent + cost > WORK_LIMIT:
            left_out.append((float(m * tau0), f"would take {cost:.2g} operations, past the limit of "
                             f"{WORK_LIMIT:.0e} for this τ list; use a shorter log or fewer τ"))
            continue
        spent += cost
        if kind == "gradev":
            value, count = gap_resistant_variance(x, m, phase, tau0)
            if count == 0:
                left_out.append((float(m * tau0), "every difference at this τ spans a gap"))
                continue
        elif kind in TIME_ERRORS:
            value, count = time_error(kind, x, m)
            value = value**2
        else:
            value, count = extended_variance(kind, x, m, tau0)
        values.append(value)
        terms.append(count)
        kept.append(m)
    usable = np.asarray(kept, dtype=np.int64)
    var = np.asarray(values, dtype=float)
    if bias_removal and kind in BIASED and usable.size:
        alphas = noise_types(data, usable, phase, d_max=3 if kind == "htotdev" else 2, kind=kind, terms=terms)
        var = var / bias(kind, usable, alphas)
    tau = usable * tau0 * (0.75 if kind == "theo1" else 1.0)
    return AllanResult(kind=kind, tau=tau, deviation=np.sqrt(np.maximum(var, 0.0)), factor=usable,
                       terms=np.asarray(terms, dtype=np.int64), tau0=tau0, left_out=left_out, gaps=gaps)
