"""dT/dt, one definition for calibration, compensation and the certificate (issue 33 item 4, issue 35 item 3).

The definition is a fading-memory filter of degree 1 (`tfgyro.errormodel.temperature_rate`). It is
checked here against its continuous-time limit (derived independently: a double real pole at
−1/τ), against a quantised temperature sensor, and against the stages that use it.
"""

import math

import numpy as np
import pytest

from tfgyro import Calibration, calibrate, load_device
from tfgyro.calib.logs import to_si
from tfgyro.calib.windows import windows
from tfgyro.errormodel.temperature_rate import TIME_CONSTANT_S, TemperatureRate, temperature_rate
from tfgyro.gyrolog import Log
from tfgyro.sim import labtests, simulate

LSB_C = 0.0625
"""°C per count of a common digital temperature sensor (TMP117-class, ADIS16xxx)."""


def test_a_one_count_step_reads_as_the_continuous_limit_h_over_e_tau_not_a_spike():
    # continuous limit of the critically damped tracker: slope(t) = h·t/τ²·exp(−t/τ), peak h/(e·τ) at t = τ
    dt, tau = 0.01, TIME_CONSTANT_S
    step = np.r_[np.zeros(100), np.full(int(10 * tau / dt), LSB_C)]
    rate = temperature_rate(step, dt, tau)
    peak = int(np.argmax(rate))
    assert rate[peak] == pytest.approx(LSB_C / (math.e * tau), rel=0.01)
    assert (peak - 100) * dt == pytest.approx(tau, rel=0.01)
    assert rate[peak] * 60.0 < 0.14                       # °C/min
    assert np.max(np.gradient(step, dt)) * 60.0 == pytest.approx(187.5)   # what a per-sample gradient reads


@pytest.mark.parametrize("fs", [100.0, 1000.0, 10000.0])
def test_a_steady_ramp_is_followed_without_bias_at_any_sample_rate(fs):
    dt = 1.0 / fs
    t = np.arange(int(20 * TIME_CONSTANT_S * fs)) * dt
    rate = temperature_rate(25.0 + 2.0 / 60.0 * t, dt)     # 2 °C/min
    assert rate[-1] * 60.0 == pytest.approx(2.0, rel=1e-6)


def test_a_streamed_log_gives_the_same_bits_as_one_pass():
    rng = np.random.default_rng(3)
    temperature = 25.0 + np.cumsum(rng.normal(0, 0.001, 50000))
    whole = temperature_rate(temperature, 0.01)
    stream = TemperatureRate(0.01)
    parts = np.concatenate([stream.update(temperature[a:a + 7919]) for a in range(0, temperature.size, 7919)])
    assert np.array_equal(whole, parts)


@pytest.fixture(scope="module")
def ramp_logs():
    """A simulated thermal ramp, and the same log as a quantised, noisy sensor reads its temperature."""
    device = load_device("default")
    log = simulate(device, labtests.thermal_ramp(-10.0, 40.0, 5.0, hold=60.0), "envelope", "pll", output_rate=100.0,
                   noise=True, seed=11)
    rng = np.random.default_rng(4)
    sensed = np.round((np.asarray(log["temp_c"]) + rng.normal(0.0, 0.02, len(log))) / LSB_C) * LSB_C
    return log, log.with_columns(temp_c=sensed)


def test_a_quantised_sensor_gives_the_true_temperature_rate_within_a_fraction_of_a_degree_per_minute(ramp_logs):
    log, sensed = ramp_logs
    dt = 1.0 / log.fs
    true = temperature_rate(log["temp_c"], dt)
    read = temperature_rate(sensed["temp_c"], dt)
    settled = slice(int(3 * TIME_CONSTANT_S / dt), None)
    assert np.max(np.abs(read - true)[settled]) * 60.0 < 0.3        # °C/min, on a 5 °C/min ramp
    assert np.max(np.abs(np.gradient(sensed["temp_c"], dt) - np.gradient(log["temp_c"], dt))) * 60.0 > 100.0


def test_calibration_windows_hold_the_window_means_of_the_definition(ramp_logs):
    _, sensed = ramp_logs
    w = windows(to_si(sensed), 1.0)
    per_sample = temperature_rate(np.asarray(sensed["temp_c"]) + 273.15, 1.0 / sensed.fs)
    starts = np.round((w.time - 0.495) * sensed.fs).astype(int)
    expected = np.array([per_sample[s:s + 100].mean() for s in starts])
    assert np.allclose(w.dtdt, expected, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def with_rate(ramp_logs):
    """The ramp's calibration with a bias_temp_rate of 0.3 deg/h/(°C/min) set, so that dT/dt matters."""
    doc = calibrate([ramp_logs[0]], terms=["bias", "bias_temp", "bias_temp_rate"]).to_document()
    doc["coefficients"]["bias_temp_rate"] = {"value": 0.3, "unit": "deg/h/(degC/min)", "sigma": 0.01}
    return Calibration(doc)


def test_compensation_with_a_quantised_sensor_has_no_spike(ramp_logs, with_rate):
    log, sensed = ramp_logs
    doc = with_rate.to_document()
    clean = with_rate.compensate(log)["gyro_comp_dps"]
    quantised = with_rate.compensate(sensed)["gyro_comp_dps"]
    # what the sensor's counts cost: bias_temp × half a count, and 0.3 deg/h/(°C/min) × the filtered rate's error
    bias_temp = abs(doc["coefficients"]["bias_temp"]["value"])
    bound = bias_temp * (LSB_C / 2 + 4 * 0.02) + 0.3 * 0.3
    error = np.abs(quantised - clean)[int(3 * TIME_CONSTANT_S * log.fs):] * 3600.0
    assert np.max(error) < bound
    assert bound < 1.0     # deg/h; a per-sample gradient would put 0.3 × 187.5 = 56 deg/h on each count


def test_a_calibration_file_records_the_definition_it_was_fitted_with(ramp_logs):
    log, _ = ramp_logs
    doc = calibrate([log], terms=["bias", "bias_temp"]).to_document()
    assert doc["temperature_rate"]["time_constant_s"] == TIME_CONSTANT_S
    doc["temperature_rate"]["time_constant_s"] = 30.0
    assert Calibration(doc).temperature_rate_time_constant_s == 30.0


def test_the_certificate_validation_compensates_through_the_kernel(ramp_logs, with_rate):
    from tfgyro.report.validation import validate

    _, sensed = ramp_logs
    compensated = with_rate.compensate(sensed)
    truth = Log({**sensed.columns, "gyro_dps": compensated["gyro_comp_dps"]}, {}, "compensated")
    w = windows(to_si(truth), 1.0)
    at_rest_after = np.degrees(w.output - w.rate) * 3600.0
    result = validate(sensed, with_rate)
    # its 1 s RMS after compensation is that of the compensated samples' windows
    assert result.rms["1 s"][1] == pytest.approx(float(np.sqrt(np.mean(at_rest_after ** 2))), rel=1e-9)
