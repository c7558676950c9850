"""Amplitude spectra and their dominant peaks (SPEC section 9, thesis section 5.2.1).

The thesis chooses the low-pass cutoff of the differentiated error from its FFT (Fig. 5.18):
the low-frequency components are the motion, the high-frequency ones (13 Hz and 24 Hz) noise,
and the cutoff goes at the lowest high-frequency component (13 Hz -> wc = 82 rad/s).

:func:`analyse_spectrum` finds the dominant peaks of a Hann-windowed, zero-padded amplitude
spectrum (scipy.signal.find_peaks, ranked by prominence, plus the spectrum's maximum, which
may sit at the lowest bins), places each one between bins by
parabolic interpolation of the log amplitude, splits them into a low and a high group at the
widest gap in log frequency, and suggests the lowest high-frequency peak as the cutoff.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy import fft, signal

from ..errors import ConfigError, DataError
from .io import uniform_samples

#: Longest record transformed at once.  A longer log (hours at 1 kHz) is cut into segments of
#: this many samples, half-overlapping, whose Hann-windowed amplitude spectra are averaged
#: (Welch's averaging, on amplitudes): a sinusoid keeps its amplitude, the noise floor is
#: smoothed, memory stays bounded, and the resolution is 1 / (SEGMENT_SAMPLES dt), 0.001 Hz
#: at 1 kHz: far finer than any cutoff choice needs.
SEGMENT_SAMPLES = 1 << 20


def differentiate(time_s, x) -> tuple[np.ndarray, np.ndarray]:
    """Backward difference (x(k) - x(k-1)) / T, as the firmware differentiates the error.

    Returns the time stamps of samples 1..n-1 and the derivative [units of x per second].
    """
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(x, dtype=float)
    return t[1:], np.diff(x) / np.diff(t)


def amplitude_spectrum(
    time_s, x, *, pad_factor: int = 4, detrend: str = "linear", source: str = ""
) -> tuple[np.ndarray, np.ndarray, float]:
    """Single-sided amplitude spectrum of a uniformly sampled signal.

    Hann window, scaled so that a sinusoid of amplitude A shows a peak of height A; the record
    is zero-padded to ``pad_factor`` times the next power of two (finer grid, same resolution).

    Returns
    -------
    freqs_hz, amplitude, resolution_hz
        ``resolution_hz`` is the true resolution, 1 / record length.
    """
    t, xu, dt = uniform_samples(time_s, x, source=source)
    if detrend not in ("linear", "constant", "none"):
        raise ConfigError(f"detrend must be one of linear, constant, none; got {detrend!r}")
    del t
    seg = min(xu.size, SEGMENT_SAMPLES)
    w = signal.windows.hann(seg, sym=False)
    nfft = int(pad_factor) * (1 << int(np.ceil(np.log2(seg))))
    scale = 2.0 / np.sum(w)

    def prepared(part):
        return signal.detrend(part, type=detrend) if detrend != "none" else part

    if xu.size <= SEGMENT_SAMPLES:
        spec = np.abs(fft.rfft(prepared(xu) * w, n=nfft)) * scale
    else:  # a long log: average the amplitude spectra of half-overlapping segments,
        # each detrended on its own (as Welch's method does)
        starts = np.arange(0, xu.size - seg + 1, seg // 2)
        spec = np.zeros(nfft // 2 + 1)
        for k in starts:
            spec += np.abs(fft.rfft(prepared(xu[k : k + seg]) * w, n=nfft))
        spec *= scale / starts.size
    f = fft.rfftfreq(nfft, dt)
    return f, spec, 1.0 / (seg * dt)


def interpolate_peak(freqs_hz, amplitude, k: int) -> tuple[float, float]:
    """Frequency and height of the peak at bin ``k``, by a parabola through the log amplitude
    of bins k-1, k, k+1 (exact for a Gaussian; within a small fraction of a bin for Hann)."""
    f = np.asarray(freqs_hz)
    a = np.asarray(amplitude)
    if k <= 0 or k >= a.size - 1:
        return float(f[k]), float(a[k])
    la, lb, lc = np.log(np.maximum(a[k - 1 : k + 2], 1e-300))
    den = la - 2 * lb + lc
    p = 0.5 * (la - lc) / den if den < 0 else 0.0
    p = float(np.clip(p, -0.5, 0.5))
    df = f[1] - f[0]
    return float(f[k] + p * df), float(np.exp(lb - 0.25 * (la - lc) * p))


@dataclass(frozen=True)
class SpectrumResult:
    """Dominant peaks of a spectrum and the cutoff they suggest.

    ``peaks_hz`` are the dominant peaks, ascending; ``low_peaks_hz`` / ``high_peaks_hz`` the
    two groups either side of ``split_hz``; ``suggested_cutoff_hz`` the lowest high peak (NaN
    when every peak is in one group).  ``freqs_hz`` and ``amplitude`` hold the spectrum itself
    (left out of :meth:`to_dict`).
    """

    source: str
    column: str
    differentiated: bool
    sample_rate_hz: float
    resolution_hz: float
    peaks_hz: tuple[float, ...]
    peak_amplitudes: tuple[float, ...]
    low_peaks_hz: tuple[float, ...]
    high_peaks_hz: tuple[float, ...]
    split_hz: float
    suggested_cutoff_hz: float
    freqs_hz: np.ndarray
    amplitude: np.ndarray

    @property
    def suggested_cutoff_rad_s(self) -> float:
        return 2 * np.pi * self.suggested_cutoff_hz

    def to_dict(self) -> dict:
        """The fields but the spectrum itself (tuples as lists), then the cutoff in rad/s."""
        d = {
            f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v
            for f in fields(self)
            if f.name not in ("freqs_hz", "amplitude")
        }
        d["suggested_cutoff_rad_s"] = self.suggested_cutoff_rad_s
        return d

    def __repr__(self) -> str:
        pk = ", ".join(f"{p:.3g}" for p in self.peaks_hz)
        cut = self.suggested_cutoff_hz
        return f"<SpectrumResult {self.column} peaks [{pk}] Hz cutoff {cut:.3g} Hz>"


def analyse_spectrum(
    time_s,
    x,
    *,
    differentiate_first: bool = False,
    n_peaks: int = 6,
    min_prominence: float = 0.05,
    split_hz: float | None = None,
    min_hz: float | None = None,
    source: str = "",
    column: str = "",
) -> SpectrumResult:
    """The dominant frequency components of a signal, for choosing a low-pass cutoff.

    Parameters
    ----------
    time_s, x : array
        The signal; resampled at its median interval when the logging jitters.
    differentiate_first : bool
        Take the backward difference first (the thesis's differentiated error).
    n_peaks : int
        Keep at most this many peaks, the most prominent.
    min_prominence : float
        Peaks less prominent than this fraction of the largest amplitude, or than four times
        the median amplitude (the noise floor), are ignored.
    split_hz : float, optional
        Boundary between the low- (signal) and high-frequency (noise) groups.  Default: the
        geometric middle of the widest gap, in log frequency, between consecutive peaks.
    min_hz : float, optional
        Ignore peaks below this frequency (default: one resolution bin; the trend is removed).
    source : str, optional
        Where the signal came from (a file name), carried into the result for reports.
    column : str, optional
        The signal's name (a log column), carried into the result.

    Returns
    -------
    SpectrumResult
        The dominant peaks [Hz] (ascending) and their amplitudes (in the unit of ``x``), the
        low (signal) and high (noise) groups either side of ``split_hz`` [Hz], and
        ``suggested_cutoff_hz``, the lowest high peak [Hz] (NaN when every peak is in one
        group); the sample rate and resolution [Hz] and the spectrum itself.

    Raises
    ------
    DataError
        Too few samples, a gap in the log, or no peak at all (a constant signal).
    """
    if isinstance(n_peaks, bool) or not isinstance(n_peaks, int) or not 1 <= n_peaks <= 100:
        raise ConfigError(f"n_peaks must be an integer within 1..100, got {n_peaks!r}")
    if split_hz is not None and not (np.isfinite(split_hz) and split_hz > 0):
        raise ConfigError(f"split_hz must be a positive frequency in Hz, got {split_hz!r}")
    t, xs = differentiate(time_s, x) if differentiate_first else (time_s, x)
    xs = np.asarray(xs, dtype=float)
    span = float(np.ptp(xs)) if xs.size else 0.0
    if not span > 1e-12 * max(float(np.max(np.abs(xs), initial=0.0)), 1e-300):
        what = "the derivative of column" if differentiate_first else "column"
        raise DataError(
            f"{source}: {what} {column!r} has no spectral peak: it is constant "
            f"({float(xs[0]):g} throughout)"
        )
    f, amp, res = amplitude_spectrum(t, xs, source=source)
    t_arr = np.asarray(t, dtype=float)
    fs = 1.0 / float(np.median(np.diff(t_arr)))
    if split_hz is not None and not split_hz < fs / 2:
        raise ConfigError(
            f"split_hz must be below the Nyquist frequency {fs / 2:g} Hz of the log, got "
            f"{split_hz:g}"
        )
    if not float(np.max(amp, initial=0.0)) > 1e-9 * max(float(np.max(np.abs(xs))), 1e-300):
        what = "the derivative of column" if differentiate_first else "column"
        raise DataError(
            f"{source}: {what} {column!r} has no spectral peak: once its trend is removed it "
            "is constant (a straight line)"
        )
    lo_hz = res if min_hz is None else float(min_hz)
    floor = max(min_prominence * float(np.max(amp[f >= lo_hz], initial=0.0)), 4 * np.median(amp))
    ks, props = signal.find_peaks(amp, prominence=floor)
    keep = f[ks] >= lo_hz
    ks, prom = ks[keep], props["prominences"][keep]
    if ks.size == 0 and not np.max(amp[f >= lo_hz], initial=0.0) > 4 * np.median(amp):
        raise DataError(
            f"{source}: column {column!r} has no spectral peak above the noise floor "
            "(a constant or pure-noise signal?)"
        )
    # The motion's content is often a broad hump from the lowest bins, not a local maximum
    # find_peaks can see: the spectrum's largest value always counts as a component.
    kmax = int(np.argmax(np.where(f >= lo_hz, amp, -np.inf)))
    if kmax not in ks:
        ks, prom = np.r_[kmax, ks], np.r_[np.inf, prom]
    top = ks[np.argsort(prom)[::-1][:n_peaks]]
    found = sorted(interpolate_peak(f, amp, int(k)) for k in top)
    pf = np.array([p[0] for p in found])
    pa = np.array([p[1] for p in found])
    if split_hz is None:
        if pf.size >= 2:
            ratios = pf[1:] / pf[:-1]
            j = int(np.argmax(ratios))
            split = float(np.sqrt(pf[j] * pf[j + 1]))
        else:
            split = float("nan")
    else:
        split = float(split_hz)
    high = pf[pf > split] if np.isfinite(split) else pf[:0]
    low = pf[pf <= split] if np.isfinite(split) else pf
    return SpectrumResult(
        source=source,
        column=column,
        differentiated=differentiate_first,
        sample_rate_hz=fs,
        resolution_hz=res,
        peaks_hz=tuple(float(v) for v in pf),
        peak_amplitudes=tuple(float(v) for v in pa),
        low_peaks_hz=tuple(float(v) for v in low),
        high_peaks_hz=tuple(float(v) for v in high),
        split_hz=split,
        suggested_cutoff_hz=float(high[0]) if high.size else float("nan"),
        freqs_hz=f,
        amplitude=amp,
    )
