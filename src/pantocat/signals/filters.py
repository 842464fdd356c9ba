"""Low-pass filtering of contact-force signals (EN 50317).

The standard statistics use a Butterworth low-pass at 20 Hz. pantocat's default is a 5th-order
Butterworth (the filter of seed 001 §4.3.2) applied forward and backward
(:func:`scipy.signal.sosfiltfilt`): zero phase, so that force peaks stay where they happen along
the line and the statistics do not depend on a filter delay.

Filtering twice squares the magnitude response, which would move the -3 dB point below the
stated cut-off (to 18.3 Hz for a 5th-order filter designed at 20 Hz). The zero-phase filter is
therefore designed at a higher cut-off (21.8 Hz for 5th order at 2 kHz sampling, see
:func:`zero_phase_design_cutoff`) so that the applied forward-backward response is -3 dB at the
stated cut-off, as a single-pass Butterworth is; the roll-off beyond it is twice as steep.
A causal single pass (``zero_phase=False``) is available for comparison with measurement systems
that filter online.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def butterworth_sos(cutoff: float, fs: float, order: int) -> NDArray[np.float64]:
    """Second-order sections of a single-pass Butterworth low-pass; cutoff and fs in Hz."""
    if not 0 < cutoff < fs / 2:
        raise ValueError(f"cutoff {cutoff} Hz must be in (0, fs/2 = {fs / 2} Hz)")
    import scipy.signal  # here, not at import: it takes most of a second and runs need it last

    return scipy.signal.butter(order, cutoff, btype="low", fs=fs, output="sos")


def zero_phase_design_cutoff(cutoff: float, order: int, fs: float) -> float:
    """Design cut-off [Hz] whose forward-backward digital Butterworth is -3 dB at ``cutoff``.

    The digital Butterworth (bilinear transform) has |H|² = 1 / (1 + (t / t_d)^(2 order)) with
    t = tan(pi f / fs); filtering forward and backward gives |H|² overall, which is 1 / sqrt(2)
    at f = cutoff when t_d = tan(pi cutoff / fs) / (sqrt(2) - 1)^(1 / (2 order)).
    """
    warped = np.tan(np.pi * cutoff / fs) / (np.sqrt(2.0) - 1.0) ** (1.0 / (2 * order))
    return float(fs / np.pi * np.arctan(warped))


def lowpass(signal: ArrayLike, fs: float, cutoff: float = 20.0, order: int = 5,
            zero_phase: bool = True, axis: int = -1) -> NDArray[np.float64]:
    """Butterworth low-pass of ``signal`` sampled at ``fs`` [Hz], -3 dB at ``cutoff`` [Hz].

    Parameters
    ----------
    zero_phase
        Filter forward and backward (no delay), designed so that the applied response is -3 dB at
        ``cutoff``; else a single causal pass.
    axis
        Axis of ``signal`` along which time runs.
    """
    if not 0 < cutoff < fs / 2:
        raise ValueError(f"cutoff {cutoff} Hz must be in (0, fs/2 = {fs / 2} Hz)")
    design = zero_phase_design_cutoff(cutoff, order, fs) if zero_phase else cutoff
    sos = butterworth_sos(design, fs, order)
    data = np.asarray(signal, dtype=float)
    import scipy.signal

    if zero_phase:
        return scipy.signal.sosfiltfilt(sos, data, axis=axis)
    return scipy.signal.sosfilt(sos, data, axis=axis)
