"""Noise of the simulated gyro, with discrete-time scaling correct at any sample rate.

Holds
- `NoiseConfig`: which components are on;
- `electronic_arw`: the pick-off noise's share of the device's angle random walk, so that the total
  equals the device's `angle_random_walk` (the Brownian part follows from the damping);
- `OutputNoise`: rate noise added after the low-pass, at the output rate: bias instability (1/f,
  a sum of Gauss–Markov processes), rate random walk, and quantisation.

Conventions. N (rad/√s) is the angle random walk: white rate noise of two-sided PSD N², so that the
Allan variance is N²/τ. B (rad/s) is the bias instability, the flicker floor of the Allan deviation
divided by 0.664 (two-sided PSD B²/(2π f)). K (rad/s/√s) is the rate random walk (Allan variance
K²τ/3).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.signal import lfilter


@dataclass(frozen=True)
class NoiseConfig:
    """Noise components of a simulation; all on by default."""

    brownian: bool = True
    electronic: bool = True
    bias_instability: bool = True
    rate_random_walk: bool = True
    quantization: bool = True

    @classmethod
    def off(cls) -> NoiseConfig:
        """Return the configuration with every source off."""
        return cls(False, False, False, False, False)

    @property
    def any(self) -> bool:
        """Whether any source is on."""
        return any(asdict(self).values())

    def to_dict(self) -> dict:
        """Return {source: on} for the log's metadata."""
        return asdict(self)


def electronic_arw(total_arw: float, brownian_arw: float) -> float:
    """ARW of the pick-off electronics, rad/√s: sqrt(N_total² − N_Brownian²), or 0 if Brownian is larger."""
    return math.sqrt(max(total_arw**2 - brownian_arw**2, 0.0))


# Gauss–Markov correlation times spanning the flicker band, three per decade. The flicker PSD
# B²/(2πf) is matched between 1/(2π τ_max) and 1/(2π τ_min); outside it the process is white
# (above) or flat (below, so the run's mean stays finite).
_FLICKER_PER_DECADE = 3


class OutputNoise:
    """Bias instability, rate random walk and quantisation at the output rate, state carried across calls.

    Parameters
    ----------
    fs : float
        Output sample rate, Hz.
    bias_instability, rate_random_walk : float
        B (rad/s) and K (rad/s/√s); 0 switches a component off.
    quantization : float
        Output step, rad/s; 0 for none.
    rng : numpy.random.Generator
    duration : float
        Run length, s: the slowest flicker time constant is 10× it.
    """

    def __init__(self, fs, bias_instability, rate_random_walk, quantization, rng, duration):
        self.fs = fs
        self.rng = rng
        self.quantization = quantization
        self.rrw_step = rate_random_walk * math.sqrt(1.0 / fs)
        self.rrw_state = 0.0
        self.poles = np.zeros(0)
        self.gains = np.zeros(0)
        if bias_instability > 0:
            tau_min = 2.0 / fs
            tau_max = max(10.0 * duration, 100.0 * tau_min)
            n = max(2, int(math.ceil(_FLICKER_PER_DECADE * math.log10(tau_max / tau_min))) + 1)
            taus = np.geomspace(tau_min, tau_max, n)
            spacing = math.log(taus[1] / taus[0])
            # A density of Gauss–Markov processes with variance c per e-fold of τ sums to a two-sided
            # PSD c/(2f)·(1/spacing); c = B²·spacing/π gives B²/(2π f).
            variance = bias_instability**2 * spacing / math.pi
            self.poles = np.exp(-1.0 / (fs * taus))
            self.gains = np.sqrt(variance * (1.0 - self.poles**2))
            # start in the stationary state
            self.states = rng.standard_normal(n) * math.sqrt(variance)

    def sample(self, n: int) -> np.ndarray:
        """Return the next ``n`` samples of the summed rate noise, rad/s (quantisation is `quantize`)."""
        total = np.zeros(n)
        for i, (pole, gain) in enumerate(zip(self.poles, self.gains, strict=True)):
            white = self.rng.standard_normal(n)
            y, zf = lfilter([gain], [1.0, -pole], white, zi=[pole * self.states[i]])
            total += y
            self.states[i] = y[-1]
        if self.rrw_step > 0:
            walk = self.rrw_state + np.cumsum(self.rng.standard_normal(n) * self.rrw_step)
            self.rrw_state = float(walk[-1])
            total += walk
        return total

    def quantize(self, rate: np.ndarray) -> np.ndarray:
        """Round to the output step (none when the step is 0)."""
        if self.quantization <= 0:
            return rate
        return np.round(rate / self.quantization) * self.quantization
