"""Compile numba's Allan kernels once, at install, for every array a command hands them.

    .venv/bin/python scripts/warm_kernels.py      (make install runs it after the demo)

numba caches a compiled kernel per argument type. The demo covers the in-memory arrays of the
simulator and the calibration; a log read from a file arrives memory-mapped read-only (a `.npy`,
or a streamed Parquet/CSV column), which is another type. So every deviation, on rate and on phase,
is run here once on a writable and once on a read-only array: a user's first `tfgyro allan` then
loads the kernels instead of compiling them (about 15 s otherwise).
"""

import numpy as np

from tfgyro.allan import allan_deviation
from tfgyro.allan_kinds import DEVIATIONS


def main() -> None:
    writable = np.random.default_rng(0).standard_normal(4096)
    readonly = writable.copy()
    readonly.flags.writeable = False
    for data in (writable, readonly):
        for kind in DEVIATIONS:
            for phase in (False, True):
                allan_deviation(data, fs=1.0, kind=kind, phase=phase)


if __name__ == "__main__":
    main()
