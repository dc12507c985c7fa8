"""Write tests/vectors/compensation.txt: shared test vectors of the C library from the Python model.

    .venv/bin/python scripts/make_c_vectors.py

Line 1: reference temperature (°C) and the 13 SI coefficients in the order of errormodel.TERMS (the
default device's predicted ones, plus a temperature-rate and an asymmetry term so every coefficient
is exercised). Then 1000 rows "gyro temp_c fx fz dtdt expected_rate" (SI; expected from
errormodel.invert), with |rate| from 1 to 400 deg/s so that float32 keeps 1e-6 relative.
"""

from pathlib import Path

import numpy as np

from tfgyro.device import load_device
from tfgyro.errormodel import TERMS, evaluate, invert
from tfgyro.physics import predict
from tfgyro.units import G, to_si

OUT = Path(__file__).resolve().parents[1] / "tests" / "vectors" / "compensation.txt"


def vectors():
    device = load_device("default")
    c = dict(predict(device, "pll").coefficients)
    c["bias_temp_rate"] = to_si(0.3, "deg/h/(degC/min)")
    c["sf_asym"] = 50e-6
    rng = np.random.default_rng(1431)
    n = 1000
    rate = np.radians(rng.uniform(1, 400, n) * rng.choice([-1, 1], n))
    temp_c = rng.uniform(-40, 85, n)
    fx, fz = rng.uniform(-6, 6, n) * G, rng.uniform(-6, 6, n) * G
    dtdt = rng.uniform(-0.05, 0.05, n)
    gyro = evaluate(c, rate, temp_c - 25.0, fx, fz, dtdt)
    expected = invert(c, gyro, temp_c - 25.0, fx, fz, dtdt)
    return c, np.column_stack([gyro, temp_c, fx, fz, dtdt, expected])


if __name__ == "__main__":
    c, rows = vectors()
    lines = [" ".join(repr(float(v)) for v in [25.0] + [c.get(name, 0.0) for name in TERMS])]
    lines += [" ".join(repr(float(v)) for v in row) for row in rows]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {len(rows)} rows to {OUT}")
