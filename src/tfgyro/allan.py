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

Speed and memory. ``adev``, ``oadev``, ``hdev`` and ``ohdev`` for all τ come from one pass over the
rate samples in blocks of 4096 (`_block_pass`, compiled, both cores). A factor m below the block size
is summed from the block's own window of phase. A factor that is a multiple of it, m = M·4096, is
summed from per-block numbers: with P_b the phase at block starts and u_b the phase within block b,
D(b·4096 + t) = Σ_j c_j P_{b+jM} + Σ_j c_j u_{b+jM}(t), so Σ_t D² needs only Σ u_b, Σ u_b² and the
products u_b · u_{b+L} for the lags L = M, 2M (3M): one dot product per lag and block, in which
u_b · u_{b+L} = z_b · y_{b+L} with z_b the suffix sums of u_b, so the partner block's samples are read
as they are. The data are read once per lag, not once per offset, and no phase array is stored: peak
memory is the input plus about 20 doubles per block. Every aligned sum carries its condition number
(the terms' magnitudes over the sum); one above `CONDITION_LIMIT` (a sine whose period divides m,
say) and any factor neither below nor a multiple of the block size (the "all" list) are summed from
the phase as a whole (`_phase_sums`, up to 2^20 samples) or by the stream kernel (`_segment_sums`,
bounded memory). ``mdev`` and ``tdev`` are the Hadamard sums of the phase taken as samples (MVAR's
inner sum of m second differences of x is a third difference of the running sum of x), so they
take the same pass over one phase array of the input's size. ``totdev`` is the overlapping Allan sum
away from the ends, from the same pass, plus the terms that reach into the reflected phase, summed
from slices of that phase array in chunks.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from .allan_edf import noise_types
from .allan_gaps import gap_resistant_variance
from .allan_kinds import BLOCK_PASS, DEVIATIONS
from .allan_total import BIASED, EXTENDED, WORK_LIMIT, bias, extended_variance, points_needed, theo1_factors, work
from .errors import TfgyroError
from .time_error import TIME_ERRORS, time_error
from .units import HOUR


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


BLOCK = 4096
"""Positions per block of the stream kernel, and of the block pass unless 2000 serves more factors
(the decade list). Measured faster than 2048 and 8192 (benchmarks/RESULTS.md)."""

CHUNK = 32
"""Blocks per task of the block pass; fixed, so the sums are the same bits whatever the thread count."""

CONDITION_LIMIT = 1e5
"""Largest condition number of the block decomposition accepted for an aligned factor. Its rounding
error measured below 6e-15 × the condition number (white, flicker and random-walk noise, ramps,
sines), so 1e5 keeps every variance within 1e-9 of the exact sum; a factor above it is recomputed
by the stream kernel, whose error is that of the phase itself."""

STREAM_GROUP = 32
"""Factors per pass of the stream kernel, so that its buffers stay small whatever the τ list."""


@njit(cache=True)
def _running_sum(src, centre, dst, slope=0.0):
    """dst[0] = 0 and dst[t + 1] = dst[t] + (src[t] − centre − slope·t) for t < len(src).

    Four chains over the four quarters, then each quarter adds the totals before it: a single
    chain of additions waits on itself and runs at a third of the adder's speed.
    """
    n = src.shape[0]
    q = n // 4
    s0, s1, s2, s3 = src[0:q], src[q:2 * q], src[2 * q:3 * q], src[3 * q:4 * q]
    d0, d1, d2, d3 = dst[1:q + 1], dst[q + 1:2 * q + 1], dst[2 * q + 1:3 * q + 1], dst[3 * q + 1:4 * q + 1]
    e0, e1, e2, e3 = centre, centre + slope * q, centre + slope * 2 * q, centre + slope * 3 * q
    a0 = a1 = a2 = a3 = 0.0
    for t in range(q):
        ramp = slope * t
        a0 += s0[t] - (e0 + ramp)
        a1 += s1[t] - (e1 + ramp)
        a2 += s2[t] - (e2 + ramp)
        a3 += s3[t] - (e3 + ramp)
        d0[t] = a0
        d1[t] = a1
        d2[t] = a2
        d3[t] = a3
    c1 = a0
    c2 = c1 + a1
    c3 = c2 + a2
    for t in range(q):
        d1[t] += c1
        d2[t] += c2
        d3[t] += c3
    total = c3 + a3
    dst[0] = 0.0
    for t in range(4 * q, n):
        total += src[t] - (centre + slope * t)
        dst[t + 1] = total


@njit(cache=True, fastmath={"reassoc", "contract"})
def _square_sum(v0, v1, v2, v3, coef, count):
    """Σ_{t<count} (Σ_j coef_j · v_j[t])² (vectorised); v3 is read only for four coefficients.

    The operands are views starting at their first element: an index that could be negative
    (x[t + m]) would stop the loop from being vectorised.
    """
    total = 0.0
    c0, c1, c2 = coef[0], coef[1], coef[2]
    if coef.shape[0] == 3:
        for t in range(count):
            d = c0 * v0[t] + c1 * v1[t] + c2 * v2[t]
            total += d * d
    else:
        c3 = coef[3]
        for t in range(count):
            d = c0 * v0[t] + c1 * v1[t] + c2 * v2[t] + c3 * v3[t]
            total += d * d
    return total


@njit(cache=True, fastmath={"reassoc", "contract"})
def _centred_dot(z, y, centre):
    """Σ_q z[q] · (y[q] − centre) over len(z) (vectorised)."""
    total = 0.0
    for q in range(z.shape[0]):
        total += z[q] * (y[q] - centre)
    return total


@njit(cache=True, parallel=True)
def _block_pass(y, block, centre, near, coef, lags, non_overlapping, local=False):
    """One pass over the rate samples in blocks of ``block`` positions, both cores, no carried state.

    For the near factors (m < block): the sums of squared differences, overlapping and (if asked)
    non-overlapping, from the block's own window of phase (phase is defined up to a constant, which
    the differences cancel). For the aligned factors (multiples of block): per block a, with u_a the
    phase within the block (u_a(0) = 0) and z_a(q) = Σ_{t>q} u_a(t):
        S[a] = Σ of the block's centred samples, Q[a] = Σ u_a², U[a] = Σ u_a = z_a(0),
        H[k, a] = u_a · u_{a+lags[k]} = z_a · (centred samples of block a + lags[k]).
    With ``local`` (order 3 only, whose differences also cancel a ramp in the samples), the near
    window is centred on the line through its first and last samples instead: the phase taken as
    samples (MVAR) has a level and a slope that would otherwise cost it digits at small m.
    """
    n = y.shape[0]
    order = coef.shape[0] - 1
    complete = (n + 1) // block  # blocks whose phase u(t) is defined for every t < block
    n_blocks = (n + block - 1) // block
    n_tasks = (n_blocks + CHUNK - 1) // CHUNK
    k_near = near.shape[0]
    window = block + (order * near[-1] if k_near else 0)
    over = np.zeros((n_tasks, k_near))
    non = np.zeros((n_tasks, k_near))
    S = np.zeros(n_blocks)
    Q = np.zeros(complete)
    U = np.zeros(complete)
    H = np.zeros((lags.shape[0], complete))
    for task in prange(n_tasks):
        x = np.empty(window + 1)
        own = np.empty(block + 1 if local else 0)
        zs = np.empty((CHUNK, block + 1))
        first, stop = task * CHUNK, min((task + 1) * CHUNK, n_blocks)
        for a in range(first, stop):
            start = a * block
            length = max(0, min(window, n - start))
            _running_sum(y[start:start + length], centre, x)
            S[a] = x[min(block, length)]
            if local and length > 1:
                own[:] = x[0:block + 1]  # the block's own phase, centred as everywhere else
                src = y[start:start + length]
                _running_sum(src, src[0], x, (src[length - 1] - src[0]) / (length - 1))
            for k in range(k_near):
                m = near[k]
                count = min(block, n - order * m - start + 1)  # positions i with i + order·m ≤ n
                if count <= 0:
                    continue
                v3 = x[3 * m:3 * m + count] if order == 3 else x[0:count]
                over[task, k] += _square_sum(x[0:count], x[m:m + count], x[2 * m:2 * m + count], v3, coef, count)
                if non_overlapping and m == 1:
                    non[task, k] = over[task, k]
                elif non_overlapping:
                    t = (m - start % m) % m  # the positions i that are multiples of m
                    if t < count:
                        c = (count - t + m - 1) // m
                        w = x[t:]
                        v3 = w[3 * m::m] if order == 3 else w[::m]
                        non[task, k] += _square_sum(w[::m], w[m::m], w[2 * m::m], v3, coef, c)
            if a < complete and lags.shape[0]:
                u = own[0:block] if local else x[0:block]
                Q[a] = _centred_dot(u, u, 0.0)
                suffix = zs[a - first]  # suffix[q] = Σ_{t≥q} u(t), suffix[block] = 0
                _running_sum(u[::-1], 0.0, suffix[::-1])
                U[a] = suffix[1]
        for k in range(lags.shape[0]):
            for a in range(first, min(stop, complete - lags[k])):
                partner = (a + lags[k]) * block  # the partner blocks of a task are read in one sweep
                H[k, a] = _centred_dot(zs[a - first, 1:block], y[partner:partner + block - 1], centre)
    return over.sum(axis=0), non.sum(axis=0), S, Q, U, H


@njit(cache=True)
def _tail_square_sum(y, block, centre, phase_at, blocks, coef, count):
    """Σ_{t<count} (Σ_j coef_j · x(blocks_j·block + t))², x from the block-start phases ``phase_at``."""
    order = coef.shape[0] - 1
    x = np.empty((order + 1, count + 1))
    for j in range(order + 1):
        start = blocks[j] * block
        _running_sum(y[start:start + count], centre, x[j])
    total = 0.0
    for t in range(count):
        d = 0.0
        for j in range(order + 1):
            d += coef[j] * (phase_at[j] + x[j, t])
        total += d * d
    return total


def _aligned_sums(y, block, centre, factors, coef, S, Q, U, H, lags, non_overlapping):
    """Overlapping and non-overlapping sums for factors m = M·block from the block pass's results.

    With i = b·block + t and P_b the phase at block starts, D(i) = C_b + w_b(t), where
    C_b = Σ_j c_j P_{b+jM} and w_b = Σ_j c_j u_{b+jM}; so over a block
        Σ_t D² = block·C_b² + 2 C_b Σ_j c_j U_{b+jM} + Σ_j c_j² Q_{b+jM} + 2 Σ_{j<l} c_j c_l H_{(l−j)M}(b + jM).
    Returns the sums and each one's condition number (Σ of the terms' magnitudes over the sum).
    """
    n, order = y.shape[0], coef.shape[0] - 1
    complete = Q.shape[0]
    phase = np.concatenate([[0.0], np.cumsum(S)])  # phase[b] = x(b·block) for b·block ≤ n
    lag_row = {int(d): k for k, d in enumerate(lags)}
    tail = n + 1 - complete * block  # positions left after the last complete block, the same for every m
    over, condition, non = [], [], []
    for m in factors:
        M = int(m) // block
        full = complete - order * M
        at = [slice(j * M, j * M + full) for j in range(order + 1)]
        C = sum(coef[j] * phase[at[j]] for j in range(order + 1))
        CU = C * sum(coef[j] * U[at[j]] for j in range(order + 1))
        q = sum(coef[j] ** 2 * Q[at[j]].sum() for j in range(order + 1))
        total = block * np.dot(C, C) + 2.0 * CU.sum() + q
        size = block * np.dot(C, C) + 2.0 * np.abs(CU).sum() + q
        for j in range(order + 1):
            for l in range(j + 1, order + 1):
                h = H[lag_row[(l - j) * M], at[j]]
                total += 2.0 * coef[j] * coef[l] * h.sum()
                size += 2.0 * abs(coef[j] * coef[l]) * np.abs(h).sum()
        if tail > 0:
            blocks = full + M * np.arange(order + 1)
            total += _tail_square_sum(y, block, centre, phase[blocks], blocks, coef, tail)
        over.append(total)
        condition.append(size / total if total > 0 else (0.0 if size == 0 else math.inf))
        if non_overlapping:  # positions i = 0, m, 2m, …: every phase needed is a block start
            starts = np.arange(0, n - order * int(m) + 1, int(m)) // block
            d = sum(coef[j] * phase[starts + j * M] for j in range(order + 1))
            non.append(np.dot(d, d))
        else:
            non.append(0.0)
    return np.array(over), np.array(condition), np.array(non)


@njit(cache=True)
def _phase_values(y, positions, centre):
    """Phase x(p) = Σ_{q<p} (y_q − centre) at sorted ``positions``, by one chain of additions from x(0) = 0."""
    out = np.empty(positions.shape[0])
    x = 0.0
    q = 0
    for j in range(positions.shape[0]):
        target = min(positions[j], y.shape[0])  # a stream that starts past the end is never read
        while q < target:
            x += y[q] - centre
            q += 1
        out[j] = x
    return out


@njit(cache=True)
def _segment_sums(y, offsets, rows, coef, factors, span, start, stop, centre, non_overlapping):
    """Return the stream kernel: sums of squared phase differences for positions [start, stop), for factors the block pass does not serve (neither below nor a multiple of the block size, or ill-conditioned there).

    Stream s holds the phase at positions i + offsets[s] for the block of i; all streams reach a
    position by the same chain of additions, so their values are those of one cumulative sum.
    """
    n_rate = y.shape[0]
    k_count = factors.shape[0]
    n_streams = offsets.shape[0]
    over = np.zeros(k_count)
    non = np.zeros(k_count)
    non_n = np.zeros(k_count, dtype=np.int64)
    current = _phase_values(y, start + offsets, centre)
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
                    x0 += y[f0 + t] - centre
                    x1 += y[f1 + t] - centre
                    x2 += y[f2 + t] - centre
                    x3 += y[f3 + t] - centre
                current[s], current[s + 1], current[s + 2], current[s + 3] = x0, x1, x2, x3
                s += 4
            while s < n_streams:
                first = block + offsets[s]
                x = current[s]
                row = buf[s]
                for t in range(n):
                    row[t] = x
                    x += y[first + t] - centre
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
                        x += y[first + t] - centre
                current[s] = x
        for k in range(k_count):
            m = factors[k]
            count = min(n, n_rate - span[k] - block + 1)  # positions i with i + span ≤ n_rate
            if count <= 0:
                continue
            r = rows[k]
            over[k] += _square_sum(buf[r[0]], buf[r[1]], buf[r[2]], buf[r[r.shape[0] - 1]], coef, count)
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
def _threaded_sums(y, offsets, rows, coef, factors, span, edges, centre, non_overlapping):
    """`_segment_sums` over the position ranges [edges[q], edges[q+1]), one per thread, summed."""
    n_parts = edges.shape[0] - 1
    k_count = factors.shape[0]
    over = np.zeros((n_parts, k_count))
    non = np.zeros((n_parts, k_count))
    non_n = np.zeros((n_parts, k_count), dtype=np.int64)
    for q in prange(n_parts):
        o, nn, c = _segment_sums(y, offsets, rows, coef, factors, span, edges[q], edges[q + 1], centre,
                                 non_overlapping)
        over[q], non[q], non_n[q] = o, nn, c
    return over.sum(axis=0), non.sum(axis=0), non_n.sum(axis=0)


def _stream_sums(y, factors, coef, centre, non_overlapping, threads: int = 2):
    """Return the stream kernel over ``factors``, `STREAM_GROUP` factors per pass: (overlapping sums, non-overlapping sums)."""
    over, non = np.zeros(factors.size), np.zeros(factors.size)
    order = coef.size - 1
    for g in range(0, factors.size, STREAM_GROUP):
        group = factors[g:g + STREAM_GROUP]
        multiples = np.outer(group, np.arange(order + 1))
        offsets = np.unique(multiples)
        rows = np.searchsorted(offsets, multiples).astype(np.int64)
        span = (order * group).astype(np.int64)
        edges = np.linspace(0, y.shape[0] - int(span.min()) + 1, threads + 1).astype(np.int64)
        over[g:g + group.size], non[g:g + group.size], _ = _threaded_sums(
            y, offsets.astype(np.int64), rows, coef, group, span, edges, centre, non_overlapping)
    return over, non


PHASE_SUMS_LIMIT = 1 << 20
"""Up to this many samples, factors the block pass does not serve are summed from the whole phase
array (a few arrays of this size, 8 MB each): the stream kernel's fixed cost per pass would dominate
a long τ list ("all") on a short record."""


def _phase_sums(y, factors, coef, centre, non_overlapping):
    """Return the same sums as `_stream_sums`, from the whole phase array, one factor at a time."""
    x = np.concatenate([[0.0], np.cumsum(y - centre)])
    order, n = coef.size - 1, y.shape[0]
    over, non = np.zeros(factors.size), np.zeros(factors.size)
    for k, m in enumerate(factors):
        d = sum(coef[j] * x[j * m:n - order * m + 1 + j * m] for j in range(order + 1))
        over[k] = np.dot(d, d)
        if non_overlapping:
            non[k] = np.dot(d[::m], d[::m])
    return over, non


class NotFinite(ArithmeticError):
    """The sums met a NaN or an infinity: a sample is not finite, or the data overflow."""


def _difference_sums(y, factors, order, non_overlapping, local=False):
    """Overlapping and non-overlapping sums of squared phase differences of ``order`` (2: Allan, 3: Hadamard) for every averaging factor (ascending), in one pass over the rate samples.

    Factors below the block size and multiples of it come from `_block_pass` (the octave and decade
    lists at any length: the data are read once for all of them); any other factor, and an aligned one
    whose condition number exceeds `CONDITION_LIMIT`, from the phase array (`_phase_sums`) or, for
    records longer than `PHASE_SUMS_LIMIT`, the stream kernel. The block pass centres the samples on
    the mean of 16 stretches of 2^16 spread over the record (a memory-mapped log is not read twice
    for it; the differences do not depend on the centre, only their rounding does); the other paths,
    which carry one phase through the record, on the mean. Returns (overlapping sums,
    their counts, non-overlapping sums, their counts). Raises `NotFinite` when a block's sum or a
    result is not finite.
    """
    coef = np.array([1.0, -2.0, 1.0]) if order == 2 else np.array([-1.0, 3.0, -3.0, 1.0])
    n = y.shape[0]
    with np.errstate(over="ignore", invalid="ignore"):  # a sample that is not finite is found below
        centre = float(np.mean([y[s:s + (1 << 16)].mean() for s in range(0, n, max(1, n // 16))]))
    block = max((BLOCK, 2000), key=lambda b: np.count_nonzero((factors < b) | (factors % b == 0)))
    near = factors[factors < block]
    aligned = factors[(factors >= block) & (factors % block == 0)]
    lags = np.unique(np.outer(aligned // block, np.arange(1, order + 1))).astype(np.int64)
    near_over, near_non, S, Q, U, H = _block_pass(y, block, centre, near.astype(np.int64), coef, lags,
                                                  non_overlapping, local)
    if not np.all(np.isfinite(S)):
        raise NotFinite
    over, non = np.zeros(factors.size), np.zeros(factors.size)
    served = np.isin(factors, near)
    over[served], non[served] = near_over, near_non
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is found below, once
        if aligned.size:
            a_over, condition, a_non = _aligned_sums(y, block, centre, aligned, coef, S, Q, U, H, lags,
                                                     non_overlapping)
            good = condition <= CONDITION_LIMIT
            at = np.searchsorted(factors, aligned[good])
            over[at], non[at] = a_over[good], a_non[good]
            served[at] = True
        if not served.all():
            rest = _phase_sums if n <= PHASE_SUMS_LIMIT else _stream_sums
            # these carry the phase across the whole record, so its drift must be nil: the true mean
            over[~served], non[~served] = rest(y, factors[~served], coef, float(np.mean(y)), non_overlapping)
    if not (np.all(np.isfinite(over)) and np.all(np.isfinite(non))):
        raise NotFinite
    over_n = n - order * factors + 1
    non_n = (n - order * factors) // factors + 1
    return over, over_n, non, non_n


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


def _drift_free_phase(rate: np.ndarray, tau0: float) -> np.ndarray:
    """Phase x_0 = 0, x_{p+1} = x_p + τ0 (y_p − ȳ) of the rate samples, its mean frequency removed (MVAR does not see it, and its rounding would); one new array, a temporary file when the rate is memory-mapped, so that memory stays bounded for a log larger than memory."""
    n = rate.size
    with np.errstate(over="ignore", invalid="ignore"):  # a sample that is not finite is found later
        mean = float(np.mean(rate))
    x: np.ndarray
    if isinstance(rate, np.memmap):
        with tempfile.TemporaryFile(prefix="tfgyro-phase-") as handle:  # the map outlives the handle
            x = np.memmap(handle, dtype=np.float64, mode="w+", shape=(n + 1,))
    else:
        x = np.empty(n + 1)
    _running_sum(rate, mean, x)
    with np.errstate(over="ignore", invalid="ignore"):
        x *= tau0
    return x


EDGE_CHUNK = 1 << 20
"""Positions per chunk of the total deviation's reflected ends, so that their temporaries stay small."""


def _reflected(x: np.ndarray, k0: int, k1: int) -> np.ndarray:
    """x*(k) for k in [k0, k1): x reflected about both end points, x*(−j) = 2x_0 − x_j and x*(N−1+j) = 2x_{N−1} − x_{N−1−j} (NIST SP 1065 §5.2.11), from slices (1 − N < k0, k1 ≤ 2N − 2)."""
    n = x.size
    parts = []
    if k0 < 0:
        parts.append(2.0 * x[0] - x[-k0:-min(k1, 0):-1])
    if k0 < n and k1 > 0:
        parts.append(x[max(k0, 0):min(k1, n)])
    if k1 > n:
        first = max(k0, n)
        parts.append(2.0 * x[n - 1] - x[2 * (n - 1) - first:2 * (n - 1) - k1:-1])
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _total_edge_sum(x: np.ndarray, m: int) -> float:
    """Σ (x*_{i−m} − 2x_i + x*_{i+m})² over the positions 1 ≤ i ≤ N−2 where a reflected point is needed: i < m or i > N−1−m (all of them when 2m > N − 1)."""
    n = x.size
    ranges = [(1, m), (n - m, n - 1)] if 2 * m <= n - 1 else [(1, n - 1)]
    total = 0.0
    for lo, hi in ranges:
        for c0 in range(lo, hi, EDGE_CHUNK):
            c1 = min(c0 + EDGE_CHUNK, hi)
            d = _reflected(x, c0 - m, c1 - m) - 2.0 * x[c0:c1] + _reflected(x, c0 + m, c1 + m)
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
        (`tfgyro.allan_total.bias`); the other statistics have none to remove.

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
    # MVAR's inner sum of m second differences of x is the third difference of the running sum
    # of x: the Hadamard sums of the phase taken as samples, divided by 2 m² τ² instead of 6 m²
    samples = np.ascontiguousarray(rate) if kind not in ("mdev", "tdev") else _drift_free_phase(rate, tau0)
    # TOTVAR away from the ends is the overlapping Allan sum; only the ends see the reflection
    summed = usable[2 * usable <= n_rate] if kind == "totdev" else usable
    try:
        over, over_n, non, non_n = _difference_sums(samples, summed.astype(np.int64), 2 if kind == "totdev"
                                                    else windows, kind in ("adev", "hdev"),
                                                    kind in ("mdev", "tdev"))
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
        x = _drift_free_phase(rate, tau0)  # a frequency offset, like the centre, cancels in x*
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
            x = data.astype(np.float64) if phase else _drift_free_phase(np.asarray(data, dtype=np.float64), tau0)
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
        var = var / bias(kind, usable, noise_types(data, usable, phase, d_max=3 if kind == "htotdev" else 2))
    tau = usable * tau0 * (0.75 if kind == "theo1" else 1.0)
    return AllanResult(kind=kind, tau=tau, deviation=np.sqrt(np.maximum(var, 0.0)), factor=usable,
                       terms=np.asarray(terms, dtype=np.int64), tau0=tau0, left_out=left_out, gaps=gaps)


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

    Each τ is weighted by its estimate's inverse variance, edf/(2σ̂⁴), with σ̂² the measured value
    and edf per τ (`allan_edf.intervals`, Greenhall–Riley)
    (weighting by the model instead lets an overshoot lower its own weight and run away). The
    coefficients c_j ≥ 0 (scipy.optimize.nnls, on unit-norm columns: they span many decades); a term
    the data do not show comes out 0, with its one-sigma room as its sigma.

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
    from scipy.optimize import nnls

    tau, avar = result.tau, result.deviation**2
    low, high = tau_range if tau_range is not None else (FIT_MIN_FACTOR * result.tau0, math.inf)
    keep = (avar > 0) & (tau >= low * (1 - 1e-9)) & (tau <= high * (1 + 1e-9))
    if keep.sum() < 2:
        raise AllanError(f"fewer than 2 non-zero Allan variances with τ in [{low:g}, {high:g}] s to fit the noise "
                         "terms; widen the fit's τ range or use a longer log", parameter="fit_taus")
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
                    (float(tau.min()), float(tau.max())), int(tau.size))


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
