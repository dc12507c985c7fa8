"""The whole `tfgyro allan` command against allantools' whole process, on 5e7 samples of a `.npy`.

    .venv/bin/python benchmarks/bench_allan_command.py [SAMPLES [DEVIATION]]      (or: make bench)

DEVIATION is oadev (the default), mdev, tdev, … as both name it. Both are whole processes started
from the shell, their start-up and imports included: tfgyro gives the deviation, the intervals, the
noise types and the noise fit (`--json`), allantools the deviation. They run in turn, A B A B …, and
the ratio is taken pair by pair; the median is quoted, with each process's peak resident memory.
"""

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RUNS = 3


def wall(args) -> tuple[float, int]:
    """Return the process's wall time (s) and peak resident memory (bytes)."""
    start = time.perf_counter()
    child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    assert status == 0, args
    return time.perf_counter() - start, usage.ru_maxrss * 1024


def main():
    samples = int(float(sys.argv[1])) if len(sys.argv) > 1 else 50_000_000
    kind = sys.argv[2] if len(sys.argv) > 2 else "oadev"
    python = sys.executable
    with tempfile.TemporaryDirectory() as folder:
        data = Path(folder) / "y.npy"
        np.save(data, np.random.default_rng(0).standard_normal(samples))
        peer = Path(folder) / "peer.py"
        peer.write_text(f"import numpy as np, allantools\nallantools.{kind}(np.load({str(data)!r}), rate=100.0, "
                        "data_type='freq', taus='octave')\n")
        ours = [str(Path(python).parent / "tfgyro"), "allan", str(data), "--fs", "100", "--deviation", kind, "--json"]
        wall(ours)   # warm-up: the page cache and numba's cache
        pairs = [(wall(ours), wall([python, str(peer)])) for _ in range(RUNS)]
    a, b = zip(*pairs, strict=True)
    ratio = statistics.median(y[0] / x[0] for x, y in pairs)
    size = samples * 8
    print(f"{samples:.0e} samples ({size / 1e6:.0f} MB), octave τ, whole processes, median of {RUNS} pairs: "
          f"tfgyro allan --deviation {kind} --json {statistics.median(t for t, _ in a):.2f} s "
          f"(peak {max(m for _, m in a) / 1e6:.0f} MB = {max(m for _, m in a) / size:.2f}× the input), "
          f"allantools.{kind} {statistics.median(t for t, _ in b):.2f} s "
          f"(peak {max(m for _, m in b) / 1e6:.0f} MB = {max(m for _, m in b) / size:.2f}×): {ratio:.1f}× faster")


if __name__ == "__main__":
    main()
