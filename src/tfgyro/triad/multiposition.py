"""Multi-position calibration of an IMU from hand-placed static poses (Tedaldi, Pretto, Menegatti,
ICRA 2014: the method of imu_tk), without any rate table.

Model, the accelerometer frame as reference (raw units in, SI out):
    f = T_a K_a (a_raw − b_a)    T_a = [[1, −α_yz, α_zy], [0, 1, −α_zx], [0, 0, 1]], K_a = diag(s_a)
    ω = T_g K_g (g_raw − b_g)    T_g = [[1, −γ_yz, γ_zy], [γ_xz, 1, −γ_zx], [−γ_xy, γ_yx, 1]], K_g = diag(s_g)
1. Static poses: where the accelerometer's moving variance (1 s windows) stays below a multiple of
   that of the initial static period; poses shorter than 1 s are dropped.
2. The accelerometer: the 9 parameters such that |f| = g in every pose (scipy least_squares).
3. The gyro bias b_g: the mean over the initial static period.
4. The gyro: the 9 parameters such that the rotation integrated between two consecutive poses
   carries the first pose's gravity direction onto the second's (scipy least_squares; the rotation
   is integrated sample by sample, compiled).
Returned in the issue's convention: raw = M·(SI) + b, with M = (T K)⁻¹.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit


class MultiPositionError(ValueError):
    """Too few poses, an initial period that is not static, …: says what is missing."""


@dataclass
class MultiPositionCalibration:
    acc_scale: np.ndarray
    acc_bias: np.ndarray
    gyro_scale: np.ndarray
    gyro_bias: np.ndarray
    poses: list
    residuals: dict
    not_identifiable: list = field(default_factory=list)


def _acc_matrix(p):
    t = np.array([[1.0, -p[0], p[1]], [0.0, 1.0, -p[2]], [0.0, 0.0, 1.0]])
    return t @ np.diag(p[3:6])


def _gyro_matrix(p):
    t = np.array([[1.0, -p[0], p[1]], [p[2], 1.0, -p[3]], [-p[4], p[5], 1.0]])
    return t @ np.diag(p[6:9])


@njit(cache=True)
def _rotate(rates, dt, vector):
    """Express a fixed world vector in the body frame after the body turned by ``rates`` (n, 3), rad/s."""
    r = np.eye(3)
    for i in range(rates.shape[0]):
        wx, wy, wz = rates[i, 0] * dt, rates[i, 1] * dt, rates[i, 2] * dt
        angle = math.sqrt(wx * wx + wy * wy + wz * wz)
        if angle > 0:
            kx, ky, kz = wx / angle, wy / angle, wz / angle
            c, s = math.cos(angle), math.sin(angle)
            step = np.array([[c + kx * kx * (1 - c), kx * ky * (1 - c) - kz * s, kx * kz * (1 - c) + ky * s],
                             [ky * kx * (1 - c) + kz * s, c + ky * ky * (1 - c), ky * kz * (1 - c) - kx * s],
                             [kz * kx * (1 - c) - ky * s, kz * ky * (1 - c) + kx * s, c + kz * kz * (1 - c)]])
            r = r @ step
    return r.T @ vector


def static_poses(acc: np.ndarray, fs: float, init_s: float, factor: float = 6.0, min_s: float = 1.0) -> list:
    """(start, end) sample ranges of the static poses after the initial period."""
    w = max(3, int(round(fs)))
    n = acc.shape[0]
    init = int(round(init_s * fs))
    if init < 2 * w or init >= n:
        raise MultiPositionError(f"the initial static period of {init_s:g} s is not inside the log "
                                 f"({n / fs:.1f} s long) or shorter than 2 s")
    kernel = np.ones(w) / w
    var = sum(np.convolve(acc[:, j] ** 2, kernel, "same") - np.convolve(acc[:, j], kernel, "same") ** 2 for j in range(3))
    threshold = factor * float(np.median(var[w:init - w]))
    if threshold <= 0:
        raise MultiPositionError("the initial period shows no accelerometer noise; is the log raw data?")
    still = var < threshold
    still[:init] = False
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    poses = [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_s * fs]
    return poses


def multi_position(t: np.ndarray, acc: np.ndarray, gyro: np.ndarray, init_s: float = 50.0,
                   gravity: float = 9.80665, fs: float | None = None) -> MultiPositionCalibration:
    """Calibrate from raw (n, 3) accelerometer and gyro samples at times ``t`` (s)."""
    from scipy.optimize import least_squares

    fs = fs or 1.0 / float(np.median(np.diff(t)))
    poses = static_poses(acc, fs, init_s)
    if len(poses) < 9:
        raise MultiPositionError(f"{len(poses)} static poses found after the initial period; the accelerometer "
                                 "fit has 9 unknowns and needs at least 9 (better 15 or more) distinct poses")
    means = np.array([acc[a:b].mean(axis=0) for a, b in poses])
    init = int(round(init_s * fs))
    # unsigned 16-bit raw data sit around mid-scale; signed or SI data around zero
    centre = np.full(3, 32768.0) if np.median(acc) > 1000 else np.zeros(3)
    span = np.median(np.linalg.norm(means - centre, axis=1))
    start = np.array([0, 0, 0, gravity / span, gravity / span, gravity / span, *centre])

    def acc_residual(p):
        f = (_acc_matrix(p[:6]) @ (means - p[6:9]).T).T
        return np.linalg.norm(f, axis=1) - gravity
    acc_fit = least_squares(acc_residual, start, x_scale="jac")
    ka, ba = _acc_matrix(acc_fit.x[:6]), acc_fit.x[6:9]
    gravity_dirs = [(ka @ (m - ba)) / np.linalg.norm(ka @ (m - ba)) for m in means]
    edge = int(fs)  # a second at each end of the initial period is left out (settling, first move)
    bg = gyro[edge:init - edge].mean(axis=0)
    moves = [(poses[k][1], poses[k + 1][0], k) for k in range(len(poses) - 1)]
    dt = 1.0 / fs

    def gyro_residual(p):
        m = _gyro_matrix(p)
        out = []
        for a, b, k in moves:
            rates = (m @ (gyro[a:b] - bg).T).T
            out.append(_rotate(np.ascontiguousarray(rates), dt, gravity_dirs[k]) - gravity_dirs[k + 1])
        return np.concatenate(out)
    g0 = np.zeros(9)
    g0[6:9] = _first_guess_gyro_scale(gyro, bg, moves, dt, gravity_dirs)
    gyro_fit = least_squares(gyro_residual, g0, x_scale="jac")
    kg = _gyro_matrix(gyro_fit.x)
    residuals = {f"pose {i + 1}": {"gravity_error_m_s2": float(r)} for i, r in enumerate(acc_residual(acc_fit.x))}
    res = gyro_residual(gyro_fit.x).reshape(-1, 3)
    for (a, b, k), r in zip(moves, res):
        seen = math.degrees(math.acos(np.clip(gravity_dirs[k] @ gravity_dirs[k + 1], -1, 1)))
        predicted = r + gravity_dirs[k + 1]  # the gyro-integrated gravity direction at pose k + 1
        integrated = math.degrees(math.acos(np.clip(gravity_dirs[k] @ predicted / np.linalg.norm(predicted), -1, 1)))
        residuals[f"rotation {k + 1}→{k + 2}"] = {"gravity_turn_deg": seen, "integrated_turn_deg": integrated,
                                                   "direction_error_deg": math.degrees(float(np.linalg.norm(r)))}
    return MultiPositionCalibration(np.linalg.inv(ka), ba, np.linalg.inv(kg), bg, poses, residuals,
                                    ["g_sensitivity (G): hand-held poses give no rate reference under known f",
                                     "the rotation about gravity between poses is unobservable to this method"])


def _first_guess_gyro_scale(gyro, bg, moves, dt, dirs):
    """A scale for each axis from the largest single-axis turns (so least_squares starts close)."""
    total = np.zeros(3)
    for a, b, k in moves:
        total += np.abs((gyro[a:b] - bg).sum(axis=0) * dt)
    turned = sum(math.acos(np.clip(dirs[k] @ dirs[k + 1], -1, 1)) for _, _, k in moves)
    scale = turned / max(total.sum(), 1e-12) * 1.5
    return np.full(3, scale)
