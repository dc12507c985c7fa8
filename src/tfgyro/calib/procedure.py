"""Calibration from logs: windows of every log, one joint weighted fit, the calibration document.

`calibrate(paths, …)` reads each log (`logs.load_log`), averages it into windows, stacks all windows
and fits the error model (`fit.fit_error_model`) weighted by each window's standard error. ΔT is
counted from ``reference_temperature_c`` (by default the one in the logs' metadata, else 25 °C).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errormodel import regressors
from ..io import read_metadata
from ..units import kelvin_to_celsius
from .calfile import calibration_document
from .fit import Fit, fit_error_model
from .logs import load_log, windows
from .noise_model import whitener, window_covariance


def log_files(inputs) -> list[Path]:
    """Every log named, folders expanded to their .parquet/.csv files (sorted)."""
    out = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            out.extend(sorted(q for q in p.iterdir() if q.suffix in (".parquet", ".csv") and not q.name.startswith(".")))
        else:
            out.append(p)
    return out


def reference_temperature(paths) -> float:
    for p in paths:
        try:
            params = read_metadata(p).get("device_parameters_si", {})
        except (OSError, ValueError):
            continue
        if "reference_temperature" in params:
            return kelvin_to_celsius(params["reference_temperature"])
    return 25.0


def _noise_from_metadata(paths):
    """(N, B, K) in SI from the logs' metadata (the simulated device), or None."""
    for p in paths:
        try:
            meta = read_metadata(p)
        except (OSError, ValueError):
            continue
        params, noise = meta.get("device_parameters_si", {}), meta.get("noise", {})
        if not ({"angle_random_walk", "bias_instability", "rate_random_walk"} <= set(params) and any(noise.values())):
            continue
        white = noise.get("brownian") or noise.get("electronic")  # the components the log was made with
        return (params["angle_random_walk"] if white else 0.0,
                params["bias_instability"] if noise.get("bias_instability") else 0.0,
                params["rate_random_walk"] if noise.get("rate_random_walk") else 0.0)
    return None


def _block_whitener(parts, window_seconds, n_arw, b_instability, k_rrw):
    """Whitening by each log's window covariance (block diagonal over logs)."""
    blocks = []
    for w in parts:
        cov = window_covariance(w.time, window_seconds, n_arw, b_instability, k_rrw, w.duration)
        blocks.append((w.output.size, whitener(cov)))

    def apply(z):
        out, start = np.empty_like(z), 0
        for size, white in blocks:
            out[start:start + size] = white(z[start:start + size])
            start += size
        return out
    return apply


def calibrate(inputs, terms="all", mapping=None, units=None, reference_temperature_c=None,
              window_seconds: float = 1.0, device: str | None = None, noise_figures=None,
              tumble: dict | None = None) -> tuple[Fit, dict]:
    """Fit the error model to the logs ``inputs``; return the fit and the calibration document.

    units : "gyro=…,f=…" (`logs.parse_units`); tumble: compute truth from a position column (`logs.load_log`).
    noise_figures : (N, B, K) in SI for the generalised least-squares fit (`noise_model`); by default
        those in the logs' metadata (simulated logs carry their device's); without any, weighted least
        squares with white noise between windows, whose sigmas are then lower bounds.
    """
    paths = log_files(inputs)
    if not paths:
        raise ValueError("no logs given (or the folders hold no .parquet/.csv logs)")
    t_ref = reference_temperature(paths) if reference_temperature_c is None else reference_temperature_c
    parts = [windows(load_log(p, mapping, units, tumble), window_seconds) for p in paths]
    cat = {k: np.concatenate([getattr(w, k) for w in parts]) for k in ("output", "rate", "fx", "fz", "temperature",
                                                                       "dtdt", "sigma")}
    if cat["output"].size == 0:
        raise ValueError("no steady windows in the logs (every window had changing inputs)")
    dT = cat["temperature"] - (t_ref + 273.15)
    cols = regressors(cat["rate"], dT, cat["fx"], cat["fz"], cat["dtdt"])
    noise = noise_figures if noise_figures is not None else _noise_from_metadata(paths)
    whiten = None
    if noise is not None:
        whiten = _block_whitener(parts, window_seconds, *noise)
    fit = fit_error_model(cols, cat["output"] - cat["rate"], 1.0 / cat["sigma"], terms, whiten=whiten)
    ranges = {"temperature_c": [float(kelvin_to_celsius(cat["temperature"].min())),
                                float(kelvin_to_celsius(cat["temperature"].max()))],
              "rate_dps": [float(np.degrees(cat["rate"].min())), float(np.degrees(cat["rate"].max()))],
              "fx_g": [float(cat["fx"].min() / 9.80665), float(cat["fx"].max() / 9.80665)],
              "fz_g": [float(cat["fz"].min() / 9.80665), float(cat["fz"].max() / 9.80665)]}
    if device is None:
        metas = [read_metadata(p) for p in paths]
        device = next((m.get("device") for m in metas if m.get("device")), "unknown")
    doc = calibration_document(
        device, {n: (fit.values[n], fit.sigmas[n]) for n in fit.names}, ranges, [str(p) for p in paths], t_ref,
        [u.message() for u in fit.unidentifiable],
        fit={"windows": int(cat["output"].size), "window_s": window_seconds, "selection": fit.selection,
             "dropped": fit.dropped, "residual_rms_deg_h": float(np.degrees(fit.residual_rms) * 3600),
             "method": "generalised least squares with the noise covariance (N, B, K)" if whiten else
                       "weighted least squares (white noise between windows: sigmas are lower bounds)",
             "p_values": fit.p_values,
             "correlation": {a: {b: float(fit.correlation[i, j]) for j, b in enumerate(fit.names)}
                             for i, a in enumerate(fit.names)}})
    return fit, doc
