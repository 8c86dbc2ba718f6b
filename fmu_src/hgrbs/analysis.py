"""Spectral analysis of the responses: amplitude-correct spectra and line identification.

Window choice: a Hann window, scaled by its coherent gain (sum of the window), so a sinusoid of amplitude
A reads A at its bin; the mean is removed first.  Hann leaks little (sidelobes -31 dB, falling 18 dB per
octave) and its scalloping loss (up to 15 %) is removed by reading a line's amplitude as the peak of the
window-corrected spectrum near the line, with parabolic interpolation of the log-amplitude.  A flat-top
window (``window="flattop"``) reads amplitudes within 0.1 % at any frequency, at the price of resolution.
"""
from __future__ import annotations

import numpy as np
import scipy.fft
import scipy.signal


def amplitude_spectrum(x: np.ndarray, dt: float, window: str = "hann"):
    """One-sided amplitude spectrum: returns (f [Hz], amplitude in the unit of x)."""
    x = np.asarray(x, dtype=float)
    n = x.size
    w = scipy.signal.get_window(window, n, fftbins=True)
    X = scipy.fft.rfft((x - x.mean()) * w)
    amp = 2.0 * np.abs(X) / np.sum(w)
    amp[0] *= 0.5
    f = scipy.fft.rfftfreq(n, dt)
    return f, amp


def line_amplitude(f: np.ndarray, a: np.ndarray, f0: float, halfwidth_bins: int = 3) -> tuple[float, float]:
    """Amplitude and frequency of the largest peak within a few bins of f0."""
    df = f[1] - f[0]
    k0 = int(round(f0 / df))
    lo, hi = max(1, k0 - halfwidth_bins), min(a.size - 2, k0 + halfwidth_bins)
    k = lo + int(np.argmax(a[lo:hi + 1]))
    # parabolic interpolation of log amplitude (exact for a Gaussian-like main lobe)
    if 1 <= k < a.size - 1 and a[k - 1] > 0 and a[k + 1] > 0 and a[k] > 0:
        l0, l1, l2 = np.log(a[k - 1]), np.log(a[k]), np.log(a[k + 1])
        den = l0 - 2 * l1 + l2
        p = 0.5 * (l0 - l2) / den if den < 0 else 0.0
        p = float(np.clip(p, -0.5, 0.5))
        return float(np.exp(l1 - 0.25 * (l0 - l2) * p)), float((k + p) * df)
    return float(a[k]), float(k * df)


def local_floor(f: np.ndarray, a: np.ndarray, f0: float, exclude_bins: int = 6, span_hz: float = None) -> float:
    """Median amplitude around f0, excluding the line's own bins: the local spectrum floor."""
    df = f[1] - f[0]
    span = span_hz if span_hz is not None else max(10.0, 0.2 * f0)
    k0 = int(round(f0 / df))
    w = max(exclude_bins + 4, int(span / df))
    idx = np.r_[max(1, k0 - w):max(1, k0 - exclude_bins), k0 + exclude_bins + 1:min(a.size, k0 + w + 1)]
    return float(np.median(a[idx])) if idx.size else float("nan")
