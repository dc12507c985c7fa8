"""The rest of the Allan family as whole commands: `tfgyro allan --deviation K` against allantools.K.

    .venv/bin/python benchmarks/bench_allan_family.py      (or: make bench)

For each statistic both are whole processes on the same `.npy` of white rate noise at 100 Hz, octave
τ: tfgyro gives the statistic, its intervals and noise types (`--json`), allantools the statistic.
They run in turn, A B A B …, and the ratio is taken pair by pair; the median is quoted. The totals
and Theo1 cost N·m per τ in both, so they run on 1e4 samples (allantools' Python loops take about
3.5 minutes a run there), one pair; so does MTIE, three pairs; TIE rms and gradev on 1e6.
`bench_allan_family.py KIND …` runs only those.
"""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CASES = (("mtotdev", 10_000, 1), ("htotdev", 10_000, 1), ("theo1", 10_000, 1), ("mtie", 10_000, 3),
         ("tierms", 1_000_000, 3), ("gradev", 1_000_000, 3))
"""(statistic, samples, pairs): allantools' totals and Theo1 take minutes a run at 1e4 samples, so one
pair; its MTIE holds a window of every τ at every position (N·m), so 1e4 samples."""


def wall(args) -> float:
    start = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main():
    python = sys.executable
    with tempfile.TemporaryDirectory() as folder:
        for kind, samples, runs in CASES:
            if len(sys.argv) > 1 and kind not in sys.argv[1:]:
                continue
            data = Path(folder) / f"y{samples}.npy"
            if not data.exists():
                np.save(data, np.random.default_rng(0).standard_normal(samples))
            peer = Path(folder) / f"{kind}.py"
            peer.write_text(f"import numpy as np, allantools\nallantools.{kind}(np.load({str(data)!r}), rate=100.0, "
                            "data_type='freq', taus='octave')\n")
            ours = [str(Path(python).parent / "tfgyro"), "allan", str(data), "--fs", "100", "--deviation", kind,
                    "--json"]
            wall(ours)   # warm-up: the page cache and numba's cache
            pairs = [(wall(ours), wall([python, str(peer)])) for _ in range(runs)]
            a, b = zip(*pairs, strict=True)
            ratio = statistics.median(y / x for x, y in pairs)
            print(f"{kind:8s} {samples:.0e} samples, octave τ, whole processes, median of {runs} pairs: tfgyro "
                  f"{statistics.median(a):.2f} s, allantools {statistics.median(b):.2f} s: {ratio:.1f}× faster",
                  flush=True)


if __name__ == "__main__":
    main()
