"""Run every benchmark script `benchmarks/bench_*.py` in turn (``make bench``).

Each script measures tfgyro side by side with its peer in the same run and prints its figures;
benchmarks/RESULTS.md records them with the machine they were measured on.
"""

import runpy
import sys
from pathlib import Path

here = Path(__file__).resolve().parent
scripts = sorted(here.glob("bench_*.py"))
if not scripts:
    sys.exit("benchmarks/: no bench_*.py scripts found")
for script in scripts:
    print(f"== {script.name}", flush=True)
    runpy.run_path(str(script), run_name="__main__")
