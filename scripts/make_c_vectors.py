"""Write tests/vectors/compensation.txt, triad.txt and temperature_rate.txt: shared test vectors of the C library from the Python model.

    .venv/bin/python scripts/make_c_vectors.py

Line 1: reference temperature (°C) and the 13 SI coefficients in the order of errormodel.TERMS (the
default device's predicted ones, plus a temperature-rate and an asymmetry term so every coefficient
is exercised). Then 1000 rows "gyro temp_c fx fz dtdt expected_rate" (SI; expected from
errormodel.invert), with |rate| from 1 to 400 deg/s so that float32 keeps 1e-6 relative.

triad.txt, line 1: the simulated triad of three default devices (`triad.simulate.truth`, raw units of
100 per deg/s and 102 per m/s²): gyro_scale (9, row-major), gyro_bias (3), g_sensitivity (9),
acc_scale (9), acc_bias (3). Then 1000 rows "acc_raw(3) gyro_raw(3) expected_rate(3)" with the
expected rate, rad/s, from `TriadCalibration.rate`; |ω| from 1 to 400 deg/s, |f| up to 6 g per axis.

temperature_rate.txt, line 1: the sample interval and time constant (s). Then 20000 rows "temp_c
expected_dtdt": a chamber's 2 °C/min ramp read by a 0.0625 °C sensor with noise, at 100 Hz, and its
rate by `errormodel.temperature_rate` (K/s).
"""

from pathlib import Path

import numpy as np

from tfgyro.device import load_device
from tfgyro.errormodel import TERMS, evaluate, invert
from tfgyro.errormodel.temperature_rate import TIME_CONSTANT_S, temperature_rate
from tfgyro.physics.prediction import predict
from tfgyro.triad.simulate import gyro_frames, truth
from tfgyro.units import G, to_si

FOLDER = Path(__file__).resolve().parents[1] / "tests" / "vectors"
OUT = FOLDER / "compensation.txt"
TRIAD_OUT = FOLDER / "triad.txt"
DTDT_OUT = FOLDER / "temperature_rate.txt"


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


def triad_header(cal) -> list[float]:
    """The first line of triad.txt: the triad's matrices and biases, in the order the C test reads them."""
    return [float(v) for v in np.concatenate([cal.gyro_scale.ravel(), cal.gyro_bias, cal.g_sensitivity.ravel(),
                                              cal.acc_scale.ravel(), cal.acc_bias])]


def triad_vectors():
    cal = truth(load_device("default"), gyro_frames())
    rng = np.random.default_rng(1432)
    n = 1000
    direction = rng.normal(size=(n, 3))
    rate = np.radians(rng.uniform(1, 400, (n, 1))) * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    force = rng.uniform(-6, 6, (n, 3)) * G
    acc_raw = force @ cal.acc_scale.T + cal.acc_bias
    gyro_raw = rate @ cal.gyro_scale.T + cal.gyro_bias + force @ cal.g_sensitivity.T
    return cal, np.column_stack([acc_raw, gyro_raw, cal.rate(gyro_raw, acc_raw)])


def temperature_rate_vectors():
    dt = 0.01
    rng = np.random.default_rng(1433)
    t = np.arange(20000) * dt
    ramp = 25.0 + np.where(t > 30.0, (t - 30.0) * 2.0 / 60.0, 0.0)
    sensed = np.round((ramp + rng.normal(0.0, 0.02, t.size)) / 0.0625) * 0.0625
    return [dt, TIME_CONSTANT_S], np.column_stack([sensed, temperature_rate(sensed, dt)])


def write(path: Path, header, rows) -> None:
    lines = [" ".join(repr(float(v)) for v in header)] + [" ".join(repr(float(v)) for v in row) for row in rows]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {len(rows)} rows to {path}")


if __name__ == "__main__":
    c, rows = vectors()
    write(OUT, [25.0] + [c.get(name, 0.0) for name in TERMS], rows)
    cal, triad_rows = triad_vectors()
    write(TRIAD_OUT, triad_header(cal), triad_rows)
    write(DTDT_OUT, *temperature_rate_vectors())
