"""Compensation speed: the compiled kernel against the plain numpy expression of the same model.

    .venv/bin/python benchmarks/bench_compensation.py      (or: make bench)

1e8 samples with every term of the error model non-zero: `errormodel.invert` (numpy, vectorised
Newton) against `calib.kernel.invert_kernel` (numba, both cores), each in its own process, with the
largest difference of their results.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

import numpy as np

N = 100_000_000


def inputs(n):
    from tfgyro.units import G, to_si

    rng = np.random.default_rng(0)
    c = {"bias": to_si(-310, "deg/h"), "bias_temp": to_si(-3.6, "deg/h/degC"), "bias_temp2": to_si(1e-3, "deg/h/degC^2"),
         "bias_fx": to_si(0.5, "deg/h/g"), "bias_fz": to_si(0.04, "deg/h/g"), "bias_fxfz": to_si(0.2, "deg/h/g^2"),
         "sf_error": 1e-4, "sf_temp": 5.4e-5, "sf_temp2": 2e-9, "sf_fz": to_si(88, "ppm/g"),
         "sf_rate2": to_si(1e-2, "ppm/(deg/s)^2"), "sf_asym": 5e-5}
    out = np.radians(rng.uniform(-300, 300, n))
    dT = np.full(n, 12.0)
    fx = np.zeros(n)
    fz = np.full(n, G)
    return c, out, dT, fx, fz, np.zeros(n)


def worker(which):
    c, out, dT, fx, fz, dtdt = inputs(N)
    if which == "kernel":
        from tfgyro.calib.kernel import coefficient_vector, invert_kernel

        rate = np.empty(N)
        invert_kernel(coefficient_vector(c), out[:10], dT[:10], fx[:10], fz[:10], dtdt[:10], rate[:10])
        start = time.perf_counter()
        invert_kernel(coefficient_vector(c), out, dT, fx, fz, dtdt, rate)
    else:
        from tfgyro.errormodel import invert

        start = time.perf_counter()
        rate = invert(c, out, dT, fx, fz, dtdt)
    elapsed = time.perf_counter() - start
    np.save(f"/tmp/tfgyro_bench_comp_{which}.npy", rate[:: N // 1000])
    print(json.dumps({"seconds": elapsed, "peak": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))


def main():
    results = {}
    for which in ("numpy", "kernel"):
        out = subprocess.run([sys.executable, __file__, "--worker", which], capture_output=True, text=True, check=True)
        results[which] = json.loads(out.stdout.strip().splitlines()[-1])
    a, b = np.load("/tmp/tfgyro_bench_comp_numpy.npy"), np.load("/tmp/tfgyro_bench_comp_kernel.npy")
    print(f"compensation of {N:.0e} samples: numpy {results['numpy']['seconds']:.2f} s "
          f"(peak {results['numpy']['peak'] / 1e9:.1f} GB), kernel {results['kernel']['seconds']:.2f} s "
          f"(peak {results['kernel']['peak'] / 1e9:.1f} GB): {results['numpy']['seconds'] / results['kernel']['seconds']:.1f}x; "
          f"largest difference {np.max(np.abs(a - b) / np.maximum(np.abs(a), 1e-300)):.1e} relative")


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--worker":
        worker(sys.argv[2])
    else:
        main()
