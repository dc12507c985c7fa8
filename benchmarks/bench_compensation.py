"""Compensation speed: the compiled kernel against the plain numpy expression of the same model.

    .venv/bin/python benchmarks/bench_compensation.py      (or: make bench)

1e8 samples with every term of the error model non-zero: a vectorised numpy Newton (`numpy_inverse`
below, the peer: what the model costs written as array expressions) against `errormodel.kernel.invert_kernel`
(numba, both cores, what every stage of tfgyro runs), each in its own process, with the largest
difference of their results.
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


def numpy_inverse(c, output, dT, fx, fz, dTdt, iterations=8):
    """Newton on Ω·K(Ω) + B = Ω_out over whole arrays (the peer of the compiled kernel)."""
    from tfgyro.errormodel import TERMS, evaluate

    c = {name: c.get(name, 0.0) for name in TERMS}
    base = 1.0 + c["sf_error"] + c["sf_temp"] * dT + c["sf_temp2"] * dT**2 + c["sf_fz"] * fz
    bias = evaluate(c, 0.0, dT, fx, fz, dTdt)
    rate = (output - bias) / base
    for _ in range(iterations):
        slope = base + 0.5 * c["sf_asym"] * np.sign(rate)
        step = (rate * (slope + c["sf_rate2"] * rate**2) + bias - output) / (slope + 3.0 * c["sf_rate2"] * rate**2)
        rate = rate - step
        if np.all(np.abs(step) <= 4 * np.finfo(float).eps * (np.abs(rate) + 1e-300)):
            break
    return rate


def worker(which):
    c, out, dT, fx, fz, dtdt = inputs(N)
    if which == "kernel":
        from tfgyro.errormodel import coefficient_vector
        from tfgyro.errormodel.kernel import invert_kernel

        rate = np.empty(N)
        invert_kernel(coefficient_vector(c), out[:10], dT[:10], fx[:10], fz[:10], dtdt[:10], rate[:10])
        start = time.perf_counter()
        invert_kernel(coefficient_vector(c), out, dT, fx, fz, dtdt, rate)
    else:
        start = time.perf_counter()
        rate = numpy_inverse(c, out, dT, fx, fz, dtdt)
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
