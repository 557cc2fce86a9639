"""Signal conditioning: dominant frequency, the automatic zero-phase low-pass, derivatives."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import signal

from vivrig.errors import DataError

FILTER_ORDER = 4
MAX_DISTORTION = 0.005  # the paper: < 0.5 % amplitude distortion at the oscillation frequency
FREQUENCY_MARGIN = 1.25  # room for cycle-to-cycle variation of the oscillation frequency


def dominant_frequency(x: np.ndarray, dt: float) -> float:
    """Spectral peak [rad/s] of a de-meaned signal: Hann window, zero padding (×8, up to
    2²² points), parabolic interpolation of the log magnitude."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = len(x)
    n2 = 1 << math.ceil(math.log2(n))
    nfft = max(n2, min(8 * n2, 1 << 22))
    spec = np.abs(np.fft.rfft(x * np.hanning(n), nfft))
    spec[0] = 0.0
    k = int(np.argmax(spec))
    peak = float(k)
    if 0 < k < len(spec) - 1 and spec[k - 1] > 0 and spec[k + 1] > 0:
        a, b, c = np.log(spec[k - 1 : k + 2])
        denom = a - 2 * b + c
        peak += 0.5 * (a - c) / denom if denom != 0 else 0.0
    return 2.0 * math.pi * peak / (nfft * dt)


def oscillation_fraction(x: np.ndarray, dt: float, omega: float) -> float:
    """Fraction of the de-meaned variance within ±25 % of `omega`."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    p = np.abs(np.fft.rfft(x)) ** 2
    p[0] = 0.0
    w = 2 * np.pi * np.fft.rfftfreq(len(x), dt)
    total = p.sum()
    return float(p[(w > 0.75 * omega) & (w < 1.25 * omega)].sum() / total) if total > 0 else 0.0


def auto_cutoff_hz(f_osc_hz: float) -> float:
    """The stated rule: the lowest cut-off at which a zero-phase (forward–backward)
    Butterworth of order 4 distorts the amplitude at the oscillation frequency by less than
    0.5 %, times 1.25 for frequency variation: |H|² = 1/(1 + (f/f_c)^8) ≥ 0.995 gives
    f_c ≥ f_osc / 0.005^(1/8) = 1.94 f_osc, so f_c = 2.42 f_osc."""
    return FREQUENCY_MARGIN * f_osc_hz / MAX_DISTORTION ** (1.0 / (2 * FILTER_ORDER))


def amplitude_distortion(f_hz: Any, cutoff_hz: float) -> Any:
    """1 − gain of the zero-phase filter at f (a frequency or an array of them):
    1 − 1/(1 + (f/f_c)^(2n))."""
    return 1.0 - 1.0 / (1.0 + (f_hz / cutoff_hz) ** (2 * FILTER_ORDER))


def lowpass_sos(cutoff_hz: float, fs: float) -> np.ndarray:
    """The analysis's Butterworth low-pass at `cutoff_hz` for sample rate `fs` [Hz], as
    second-order sections; a cut-off outside (0, fs/2) is a `DataError`."""
    if not (0 < cutoff_hz < 0.5 * fs):
        raise DataError(
            f"filter cut-off {cutoff_hz:.4g} Hz must lie between 0 and the Nyquist frequency "
            f"{0.5 * fs:.4g} Hz of this record"
        )
    return signal.butter(FILTER_ORDER, cutoff_hz, fs=fs, output="sos")


def zero_phase(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """`x` filtered forwards and backwards through `sos` (no phase shift, squared magnitude)."""
    return signal.sosfiltfilt(sos, x)


def first_derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """Fourth-order central difference (error (ωdt)⁴/30); second order at the ends."""
    d = np.gradient(x, dt)
    d[2:-2] = (-x[4:] + 8.0 * x[3:-1] - 8.0 * x[1:-3] + x[:-4]) / (12.0 * dt)
    return d


def second_derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """Fourth-order central second difference (error (ωdt)⁴/90), second order near the ends.

    The inertial correction adds M_c ÿ, which can exceed the fluid force by orders of
    magnitude in air, so ÿ must be accurate to far better than the force resolution.
    """
    d2 = np.empty_like(x)
    d2[1:-1] = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / dt**2
    d2[0], d2[-1] = d2[1], d2[-2]
    d2[2:-2] = (-x[4:] + 16.0 * x[3:-1] - 30.0 * x[2:-2] + 16.0 * x[1:-3] - x[:-4]) / (12.0 * dt**2)
    return d2


def amplifier_model_sos(cutoff_hz: float, order: int, fs: float) -> np.ndarray:
    """Digital model of an analog Butterworth amplifier: the bilinear transform without
    pre-warping, whose phase matches the analog one to O((ωT)²) at the oscillation frequency
    (pre-warping at the cut-off would cost ~2 % of the lag there)."""
    z, p, k = signal.butter(order, 2 * math.pi * cutoff_hz, analog=True, output="zpk")
    zd, pd, kd = signal.bilinear_zpk(z, p, k, fs)
    return signal.zpk2sos(zd, pd, kd)


def through_amplifier(x: np.ndarray, cutoff_hz: float, order: int, fs: float) -> np.ndarray:
    """A signal as it would come out of the amplifier (causal, started at rest at x[0])."""
    sos = amplifier_model_sos(cutoff_hz, order, fs)
    zi = signal.sosfilt_zi(sos) * x[0]
    return signal.sosfilt(sos, x, zi=zi)[0]
