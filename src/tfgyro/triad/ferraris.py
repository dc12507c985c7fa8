"""The Ferraris calibration of an IMU (Ferraris, Grimaldi, Parvis 1995): six static faces and three
rotations of a known angle.

Model, in the log's raw units (counts, or whatever it holds):
    acc_raw  = M_a·f + b_a                 f: specific force, m/s² (the body at rest: +g up)
    gyro_raw = M_g·ω + b_g + G·f           ω: rate, rad/s
Faces "x_p"/"x_a" … have the axis up (f = +g e_i) or down (−g e_i). Then b_a and b_g are the means
over the six faces; M_a's and G's column i are the up-minus-down differences over 2g; M_g's column i
is ∫(gyro_raw − b_g) dt over rotation i divided by the rotation angle (its sign taken so that M_g's
diagonal is positive). Axis-aligned faces never have two specific-force components at once, so no
f_x·f_z (anisoelastic) term can be identified from them: the result says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

FACES = ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a")
ROTATIONS = ("x_rot", "y_rot", "z_rot")


class FerrarisError(ValueError):
    """Sections missing, too short or not static, a rotation not complete: names the section."""


@dataclass
class TriadCalibration:
    """The fitted triad (raw units) with one-sigma uncertainties and per-pose residuals."""

    acc_scale: np.ndarray
    acc_bias: np.ndarray
    gyro_scale: np.ndarray
    gyro_bias: np.ndarray
    g_sensitivity: np.ndarray
    sigmas: dict
    residuals: dict
    not_identifiable: list = field(default_factory=list)

    def rate(self, gyro_raw, acc_raw):
        """Calibrated rate (rad/s) from raw gyro and accelerometer samples, (n, 3) each."""
        f = np.linalg.solve(self.acc_scale, (np.asarray(acc_raw) - self.acc_bias).T)
        return np.linalg.solve(self.gyro_scale, (np.asarray(gyro_raw) - self.gyro_bias).T - self.g_sensitivity @ f).T


def ferraris(acc: np.ndarray, gyro: np.ndarray, fs: float, sections: dict, angle_deg: float = 360.0,
             gravity: float = 9.80665, static_limit: float | None = None) -> TriadCalibration:
    """Calibrate from ``sections`` {name: sample indices} of raw (n, 3) accelerometer and gyro data."""
    for name in FACES + ROTATIONS:
        if name not in sections:
            raise FerrarisError(f"section '{name}' is missing; the Ferraris procedure needs the six faces "
                                f"{', '.join(FACES)} and the rotations {', '.join(ROTATIONS)}")
        if len(sections[name]) < 10:
            raise FerrarisError(f"section '{name}' has {len(sections[name])} samples; at least 10 are needed")
    face_gyro = {}
    face_acc = {}
    for name in FACES:
        idx = sections[name]
        spread = np.std(gyro[idx], axis=0).max()
        limit = static_limit if static_limit is not None else 20.0 * max(np.median(np.std(gyro[sections['x_p']], axis=0)), 1e-12)
        if spread > limit:
            raise FerrarisError(f"section '{name}' is not static: the gyro spread {spread:.3g} is above {limit:.3g} "
                                "(raw units); trim the section to the time the IMU rested")
        face_acc[name], face_gyro[name] = acc[idx], gyro[idx]
    mean = {n: face_acc[n].mean(axis=0) for n in FACES}
    gmean = {n: face_gyro[n].mean(axis=0) for n in FACES}
    sem = {n: face_acc[n].std(axis=0, ddof=1) / math.sqrt(len(face_acc[n])) for n in FACES}
    gsem = {n: face_gyro[n].std(axis=0, ddof=1) / math.sqrt(len(face_gyro[n])) for n in FACES}
    acc_scale = np.column_stack([(mean[f"{a}_p"] - mean[f"{a}_a"]) / (2 * gravity) for a in "xyz"])
    acc_bias = np.mean([mean[n] for n in FACES], axis=0)
    gyro_bias = np.mean([gmean[n] for n in FACES], axis=0)
    g_sens = np.column_stack([(gmean[f"{a}_p"] - gmean[f"{a}_a"]) / (2 * gravity) for a in "xyz"])
    angle = math.radians(angle_deg)
    columns, complete = [], {}
    for k, name in enumerate(ROTATIONS):
        idx = sections[name]
        integral = np.sum(gyro[idx] - gyro_bias, axis=0) / fs
        if abs(integral[k]) < 0.5 * np.abs(integral).max():
            raise FerrarisError(f"section '{name}' turns mostly about another axis (integrated raw "
                                f"{np.round(integral, 1).tolist()}); check the labels")
        columns.append(integral / (angle * np.sign(integral[k])))
    gyro_scale = np.column_stack(columns)
    cal = TriadCalibration(acc_scale, acc_bias, gyro_scale, gyro_bias, g_sens, {}, {})
    # uncertainties: means of the faces; the rotations' integrals carry the bias uncertainty × duration
    bias_sem = np.sqrt(np.sum([gsem[n] ** 2 for n in FACES], axis=0)) / 6
    cal.sigmas = {
        "acc_scale": np.column_stack([np.hypot(sem[f"{a}_p"], sem[f"{a}_a"]) / (2 * gravity) for a in "xyz"]),
        "acc_bias": np.sqrt(np.sum([sem[n] ** 2 for n in FACES], axis=0)) / 6,
        "gyro_bias": bias_sem,
        "g_sensitivity": np.column_stack([np.hypot(gsem[f"{a}_p"], gsem[f"{a}_a"]) / (2 * gravity) for a in "xyz"]),
        "gyro_scale": np.column_stack([bias_sem * len(sections[n]) / fs / angle for n in ROTATIONS]),
    }
    for name in FACES:
        f = np.linalg.solve(acc_scale, (face_acc[name] - acc_bias).T)
        norm = np.linalg.norm(f, axis=0)
        cal.residuals[name] = {"gravity_error_m_s2": float(np.mean(norm) - gravity),
                               "rate_rms_deg_s": float(np.degrees(np.sqrt(np.mean(cal.rate(face_gyro[name],
                                                                                        face_acc[name]) ** 2))))}
    for k, name in enumerate(ROTATIONS):
        idx = sections[name]
        turned = np.degrees(np.sum(cal.rate(gyro[idx], acc[idx]), axis=0) / fs)
        cal.residuals[name] = {"angle_deg": turned.tolist(),
                               "off_axis_deg": float(np.hypot(*np.delete(turned, k)))}
    cal.not_identifiable = ["f_x·f_z (and every product of two specific-force components): the six axis-aligned "
                            "faces never have two components at once; a tumble with 45° positions would separate it"]
    return cal
