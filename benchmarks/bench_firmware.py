"""Instructions per sample of libtfgcomp on a Cortex-M4F, counted under QEMU, beside PX4's cubic per axis.

    .venv/bin/python benchmarks/bench_firmware.py      (or: make bench; needs gcc-arm-none-eabi, newlib,
                                                        qemu-system-arm, cmake: `make firmware` installs them)

Each optimisation level (-Os, -O2, -O3) is a build of the library and of bench_target (c/target/),
whose sections c/target/count_instructions.py counts in QEMU's trace, one traced block per executed
instruction. Counts, unlike seconds, repeat exactly for the same binary and inputs.
"""

import json
import shutil
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LEVELS = ("-Os", "-O2", "-O3")
ROWS = (("fast_f32", "fast path, f32, per sample"), ("update_f32", "slow path, f32, per update"),
        ("process_f32", "exact inverse (tfg_comp_process), f32, per sample"),
        ("triad_fast_f32", "triad fast path, f32, per triad sample"),
        ("triad_update_f32", "triad slow path, f32, per update"),
        ("px4_cubic_f32", "PX4's cubic per axis, f32, per triad sample"),
        ("fast_f64", "fast path, f64 (software double), per sample"),
        ("process_f64", "exact inverse, f64 (software double), per sample"))


def counts(level: str, folder: Path) -> dict:
    build = folder / level
    subprocess.run(["cmake", "-S", str(ROOT / "c"), "-B", str(build),
                    f"-DCMAKE_TOOLCHAIN_FILE={ROOT / 'c/target/arm-none-eabi.cmake'}", f"-DTFGCOMP_OPTIMIZE={level}"],
                   check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(build), "--target", "bench_target"], check=True, capture_output=True)
    out = build / "counts.json"
    subprocess.run(["python3", str(ROOT / "c/target/count_instructions.py"), "--check", "--json", str(out),
                    str(build / "bench_target")], check=True, capture_output=True)
    return json.loads(out.read_text())


def main():
    for tool in ("arm-none-eabi-gcc", "qemu-system-arm", "cmake"):
        if not shutil.which(tool):
            raise SystemExit(f"bench_firmware: needs {tool} (make firmware installs the target's tools)")
    version = subprocess.run(["arm-none-eabi-gcc", "--version"], capture_output=True, text=True).stdout.split("\n")[0]
    with tempfile.TemporaryDirectory() as folder:
        table = {level: counts(level, Path(folder)) for level in LEVELS}
    print(f"Cortex-M4F under QEMU (mps2-an386), {version}, -ffp-contract=fast; instructions executed")
    print("| | " + " | ".join(LEVELS) + " |")
    print("|---|" + "---|" * len(LEVELS))
    for key, label in ROWS:
        print(f"| {label} | " + " | ".join(f"{table[level][key]:.1f}" for level in LEVELS) + " |")
    for level in LEVELS:
        ratio = table[level]["px4_cubic_f32"] / 3 / table[level]["fast_f32"]
        print(f"{level}: PX4's cubic per axis-sample / tfgyro's fast path per sample = {ratio:.2f}")


if __name__ == "__main__":
    main()
