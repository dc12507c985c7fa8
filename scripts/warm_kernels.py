"""Compile numba's kernels once, at install, for every array and path a command hands them.

    .venv/bin/python scripts/warm_kernels.py      (make install runs it after the demo)

numba caches a compiled kernel per argument type. The demo covers the in-memory arrays of the
simulator and the calibration; a log read from a file arrives memory-mapped read-only (a `.npy`,
or a streamed Parquet/CSV column), which is another type. So every deviation, on rate and on phase,
is run here once on a writable and once on a read-only array: a user's first `tfgyro allan` then
loads the kernels instead of compiling them (about 15 s otherwise). The block-pass deviations also
run on every τ of a record three blocks long, once as they are and once with the stream kernel that
records beyond `PHASE_SUMS_LIMIT` take (about 30 s of compiling otherwise, at a user's first long
log). Records short enough for numpy's sums would not reach the kernels, so that limit is set aside
here. The multi-position estimator's rotation kernel is compiled on its own types.
"""

import numpy as np

from tfgyro.allan import kernels as allan_kernels
from tfgyro.allan import sums as allan_sums
from tfgyro.allan.deviations import allan_deviation
from tfgyro.allan.kernels import BLOCK
from tfgyro.allan.kinds import BLOCK_PASS, DEVIATIONS
from tfgyro.triad.multiposition import _rotate


def main() -> None:
    writable = np.random.default_rng(0).standard_normal(3 * BLOCK + 1)
    readonly = writable.copy()
    readonly.flags.writeable = False
    limit = allan_kernels.PHASE_SUMS_LIMIT
    allan_sums.NUMPY_SAMPLES = -1
    for data in (writable, readonly):
        for kind in DEVIATIONS:
            for phase in (False, True):
                allan_deviation(data[:BLOCK], fs=1.0, kind=kind, phase=phase)
        for stream_limit in (limit, 0):
            allan_kernels.PHASE_SUMS_LIMIT = stream_limit
            try:
                for kind in BLOCK_PASS:
                    for phase in (False, True):
                        allan_deviation(data, fs=1.0, kind=kind, phase=phase, taus="all")
            finally:
                allan_kernels.PHASE_SUMS_LIMIT = limit
    _rotate(np.zeros((2, 3)), 0.01, np.array([0.0, 0.0, 1.0]))


if __name__ == "__main__":
    main()
