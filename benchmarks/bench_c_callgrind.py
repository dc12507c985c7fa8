"""Instructions per sample of the C library on the host (valgrind --tool=callgrind): the exact inverse, the fast path, the triad path.

    .venv/bin/python benchmarks/bench_c_callgrind.py      (or: make bench; needs gcc and valgrind)

Instruction counts, unlike seconds, repeat exactly for the same binary and inputs.
"""

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = 100_000


def main():
    if not (shutil.which("gcc") and shutil.which("valgrind") and shutil.which("callgrind_annotate")):
        raise SystemExit("bench_c_callgrind: needs gcc, valgrind and callgrind_annotate")
    runs = (("tfg_comp_process", "float64", []), ("tfg_comp_process", "float32", ["-DTFG_BENCH_F32"]),
            ("tfg_comp_fast", "float64", ["-DTFG_BENCH_FAST"]),
            ("tfg_comp_fast", "float32", ["-DTFG_BENCH_FAST", "-DTFG_BENCH_F32"]),
            ("tfg_triad_fast", "float32", ["-DTFG_BENCH_TRIAD", "-DTFG_BENCH_F32"]))
    with tempfile.TemporaryDirectory() as folder:
        for function, precision, define in runs:
            exe = Path(folder) / "bench"
            subprocess.run(["gcc", "-std=c99", "-O2", *define, f"-I{ROOT / 'c/include'}", str(ROOT / "c/src/tfgcomp.c"),
                            str(ROOT / "c/tests/bench_process.c"), "-o", str(exe)], check=True)
            out = Path(folder) / "cg.out"
            subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe)],
                           check=True, capture_output=True)
            report = subprocess.run(["callgrind_annotate", str(out)], capture_output=True, text=True, check=True).stdout
            name = function + ("_f32" if precision == "float32" else "_f64")
            line = next(line for line in report.splitlines() if re.search(rf"\b{name}\b", line))
            count = int(re.match(r"\s*([\d,]+)", line).group(1).replace(",", ""))
            what = "triad sample" if function == "tfg_triad_fast" else "sample"
            print(f"{function}, {precision}, x86-64 gcc -O2: {count / SAMPLES:.1f} instructions per {what}")

if __name__ == "__main__":
    main()
