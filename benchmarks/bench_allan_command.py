"""The whole `tfgyro allan` command against allantools.oadev's whole process, on 5e7 samples of a `.npy`.

    .venv/bin/python benchmarks/bench_allan_command.py [SAMPLES]      (or: make bench)

Both are whole processes started from the shell, their start-up and imports included: tfgyro gives
the deviation, the intervals, the noise types and the noise fit (`--json`), allantools the
deviation. They run in turn, A B A B …, and the ratio is taken pair by pair; the median is quoted.
"""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RUNS = 3


def wall(args) -> float:
    start = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main():
    samples = int(float(sys.argv[1])) if len(sys.argv) > 1 else 50_000_000
    python = sys.executable
    with tempfile.TemporaryDirectory() as folder:
        data = Path(folder) / "y.npy"
        np.save(data, np.random.default_rng(0).standard_normal(samples))
        peer = Path(folder) / "peer.py"
        peer.write_text(f"import numpy as np, allantools\nallantools.oadev(np.load({str(data)!r}), rate=100.0, "
                        "data_type='freq', taus='octave')\n")
        ours = [str(Path(python).parent / "tfgyro"), "allan", str(data), "--fs", "100", "--json"]
        wall(ours)   # warm-up: the page cache and numba's cache
        pairs = [(wall(ours), wall([python, str(peer)])) for _ in range(RUNS)]
    a, b = zip(*pairs, strict=True)
    ratio = statistics.median(y / x for x, y in pairs)
    print(f"{samples:.0e} samples, octave τ, whole processes, median of {RUNS} pairs: tfgyro allan --json "
          f"{statistics.median(a):.2f} s, allantools.oadev {statistics.median(b):.2f} s: {ratio:.1f}× faster")


if __name__ == "__main__":
    main()
