"""The contact-force low-pass: measured gain against the Butterworth transfer function."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from pantocat.signals.filters import butterworth_sos, lowpass, zero_phase_design_cutoff

FS = 2000.0  # [Hz]


def _gain(frequency: float, fs: float = FS, **kwargs: object) -> float:
    t = np.arange(0, 20.0, 1 / fs)
    signal = np.sin(2 * np.pi * frequency * t)
    out = lowpass(signal, fs, **kwargs)
    steady = slice(len(t) // 4, 3 * len(t) // 4)  # away from the ends (filter start-up)
    return float(np.sqrt(2) * out[steady].std())


@pytest.mark.parametrize("order", [2, 4, 5, 8])
@pytest.mark.parametrize("zero_phase", [True, False])
@pytest.mark.parametrize("fs", [200.0, 2000.0])
def test_gain_is_minus_3_db_at_the_cutoff(order: int, zero_phase: bool, fs: float) -> None:
    # both variants are -3 dB (1/sqrt 2) at the stated cut-off (single-pass Butterworth definition),
    # also at the coarsest sampling the case rules allow (10 samples per cut-off period)
    assert _gain(20.0, fs, cutoff=20.0, order=order, zero_phase=zero_phase) == pytest.approx(
        1 / np.sqrt(2), rel=2e-3)


@pytest.mark.parametrize("frequency", [2.0, 10.0, 30.0, 60.0])
def test_zero_phase_gain_matches_the_squared_transfer_function(frequency: float) -> None:
    order = 5
    sos = butterworth_sos(zero_phase_design_cutoff(20.0, order, FS), FS, order)
    _, response = scipy.signal.sosfreqz(sos, worN=[frequency], fs=FS)
    expected = abs(response[0]) ** 2  # forward-backward: the single pass's gain squared
    assert _gain(frequency, cutoff=20.0, order=order) == pytest.approx(expected, rel=5e-3)


def test_zero_phase_filter_has_no_delay() -> None:
    t = np.arange(0, 10.0, 1 / FS)
    pulse = np.exp(-(((t - 5.0) / 0.05) ** 2))
    out = lowpass(pulse, FS, cutoff=20.0)
    assert abs(t[np.argmax(out)] - 5.0) < 1 / FS
    causal = lowpass(pulse, FS, cutoff=20.0, zero_phase=False)
    assert t[np.argmax(causal)] - 5.0 > 0.005  # a causal filter delays the peak


def test_cutoff_beyond_nyquist_is_refused() -> None:
    with pytest.raises(ValueError, match="fs/2"):
        lowpass(np.zeros(100), 30.0, cutoff=20.0)
