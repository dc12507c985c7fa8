"""Instructions per sample of the C library's tfg_comp_process (valgrind --tool=callgrind).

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
    with tempfile.TemporaryDirectory() as folder:
        for precision, define in (("float64", []), ("float32", ["-DTFG_BENCH_F32"])):
            exe = Path(folder) / f"bench_{precision}"
            subprocess.run(["gcc", "-std=c99", "-O2", *define, f"-I{ROOT / 'c/include'}", str(ROOT / "c/src/tfgcomp.c"),
                            str(ROOT / "c/tests/bench_process.c"), "-o", str(exe)], check=True)
            out = Path(folder) / f"cg_{precision}.out"
            subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe)],
                           check=True, capture_output=True)
            report = subprocess.run(["callgrind_annotate", str(out)], capture_output=True, text=True, check=True).stdout
            suffix = "_f32" if precision == "float32" else "_f64"
            line = next(line for line in report.splitlines() if f"tfg_comp_process{suffix}" in line)
            count = int(re.match(r"\s*([\d,]+)", line).group(1).replace(",", ""))
            print(f"tfg_comp_process, {precision}, gcc -O2: {count / SAMPLES:.1f} instructions per sample")


if __name__ == "__main__":
    main()
