"""Low-pass filtering of contact-force signals (EN 50317).

The standard statistics use a Butterworth low-pass at 20 Hz. pantocat's default is a 5th-order
Butterworth (the filter of seed 001 §4.3.2) applied forward and backward (:func:`scipy.signal.
sosfiltfilt`): zero phase, so that force peaks stay where they happen along the line and the
statistics do not depend on the filter's delay; the magnitude response is the square of the
single-pass one (-6 dB at the cut-off, 10th-order roll-off). A causal single pass
(``zero_phase=False``) is available for comparison with measurement systems that filter online.
"""

from __future__ import annotations

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray


def butterworth_sos(cutoff: float, fs: float, order: int) -> NDArray[np.float64]:
    """Second-order sections of a Butterworth low-pass; cutoff and fs in Hz."""
    if not 0 < cutoff < fs / 2:
        raise ValueError(f"cutoff {cutoff} Hz must be in (0, fs/2 = {fs / 2} Hz)")
    return scipy.signal.butter(order, cutoff, btype="low", fs=fs, output="sos")


def lowpass(signal: ArrayLike, fs: float, cutoff: float = 20.0, order: int = 5,
            zero_phase: bool = True, axis: int = -1) -> NDArray[np.float64]:
    """Butterworth low-pass of ``signal`` sampled at ``fs`` [Hz] with cut-off ``cutoff`` [Hz].

    Parameters
    ----------
    zero_phase
        Filter forward and backward (no delay; squared magnitude response) if true, else a single
        causal pass.
    axis
        Axis of ``signal`` along which time runs.
    """
    sos = butterworth_sos(cutoff, fs, order)
    data = np.asarray(signal, dtype=float)
    if zero_phase:
        return scipy.signal.sosfiltfilt(sos, data, axis=axis)
    return scipy.signal.sosfilt(sos, data, axis=axis)
