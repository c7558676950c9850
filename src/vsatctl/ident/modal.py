"""Feedhorn mode from a free-vibration (impulse) log (SPEC section 9, thesis section 5.1.1).

The accelerometer on the feedhorn, after an impulse, reads a lightly damped sinusoid
x = A e^(-sigma tau) cos(wd tau + phi) + offset with sigma = zeta wn and wd = wn sqrt(1 - zeta^2).
Three estimates are made, each usable alone:

1. **FFT peak** (the thesis's wd, Fig. 5.3): Hann window, zero padding, parabolic
   interpolation of the log amplitude between bins.
2. **Logarithmic decrement** (the thesis's zeta): the signal is band-passed around the FFT
   peak (zero-phase Butterworth, scipy.signal.sosfiltfilt) so that noise cannot create false
   peaks; positive and negative peaks at least 0.6 periods apart are refined by a parabola;
   ln|peak| is regressed on time over every peak above the noise floor (many cycles, not two
   peaks), giving sigma and delta = sigma Td = 2 pi sigma / wd, zeta = delta / sqrt(4 pi^2 +
   delta^2).  The first and last cycle are dropped (filter edge transients).
3. **Damped-sinusoid fit** (scipy.optimize.curve_fit) of the raw signal, started from 1 and 2,
   with 95 % confidence intervals.

The analysis starts at the largest excursion (the impulse); samples before it are ignored.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from scipy import optimize, signal, stats

from ..errors import ConfigError, DataError
from .io import uniform_samples
from .spectrum import amplitude_spectrum, interpolate_peak

Method = Literal["fit", "thesis"]


def zeta_from_decrement(delta: float) -> float:
    """Damping ratio from the logarithmic decrement per cycle: delta / sqrt(4 pi^2 + delta^2)."""
    return float(delta / np.sqrt(4 * np.pi**2 + delta**2))


def wn_from_wd(wd_rad_s: float, zeta: float) -> float:
    """Natural frequency wn = wd / sqrt(1 - zeta^2)."""
    return float(wd_rad_s / np.sqrt(1.0 - zeta**2))


def fft_peak_rad_s(time_s, x, *, min_rad_s: float | None = None, source: str = "") -> float:
    """Frequency of the largest spectral peak [rad/s], interpolated between bins."""
    f, amp, res = amplitude_spectrum(time_s, x, pad_factor=16, detrend="constant", source=source)
    lo = 2 * res if min_rad_s is None else min_rad_s / (2 * np.pi)
    amp = np.where(f >= lo, amp, 0.0)
    k = int(np.argmax(amp))
    if amp[k] <= 0:
        raise DataError(f"{source}: no spectral peak: is the signal constant?")
    return 2 * np.pi * interpolate_peak(f, amp, k)[0]


@dataclass(frozen=True)
class LogDecrement:
    """Result of the many-cycle logarithmic decrement."""

    delta: float
    zeta: float
    sigma_per_s: float
    n_peaks: int
    cycles: float
    peak_times_s: tuple[float, ...]
    peak_values: tuple[float, ...]

    def to_dict(self) -> dict:
        return asdict(self)


def _noise_sd(x: np.ndarray) -> float:
    """Robust white-noise level from the second difference (MAD), an upper bound when the
    signal itself is well sampled."""
    d2 = np.diff(x, 2)
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


def log_decrement(
    time_s, x, *, wd_rad_s: float, floor_ratio: float = 0.02, source: str = ""
) -> LogDecrement:
    """Logarithmic decrement over every usable cycle of a free decay (see module docstring).

    Parameters
    ----------
    time_s, x : array
        The decay (starting at the impulse), uniformly sampled.
    wd_rad_s : float
        Damped frequency estimate (from :func:`fft_peak_rad_s`) to tune the band-pass and the
        peak spacing.
    floor_ratio : float
        Peaks below this fraction of the largest one, or below five times the in-band noise,
        are not used (noise biases small peaks upwards).

    Raises
    ------
    DataError
        Fewer than three usable peaks (record too short or too noisy).
    """
    t = np.asarray(time_s, dtype=float)
    xs = np.asarray(x, dtype=float) - np.median(x)
    dt = float(np.median(np.diff(t)))
    fd = wd_rad_s / (2 * np.pi)
    nyq = 0.5 / dt
    lo, hi = 0.6 * fd / nyq, min(1.5 * fd / nyq, 0.95)
    if not 0 < lo < hi < 1:
        raise DataError(f"{source}: mode at {wd_rad_s:.3g} rad/s is not below Nyquist")
    sos = signal.butter(2, [lo, hi], btype="band", output="sos")
    y = signal.sosfiltfilt(sos, xs)
    period_n = 2 * np.pi / wd_rad_s / dt
    noise = _noise_sd(xs) * np.sqrt(2 * (hi - lo))  # noise left in the band
    idx = []
    for sgn in (1.0, -1.0):
        k, _ = signal.find_peaks(sgn * y, distance=max(1, int(0.6 * period_n)))
        idx.extend(k.tolist())
    idx = np.array(sorted(idx), dtype=int)
    if idx.size:
        edge = int(np.ceil(period_n))  # drop one period at each end (filter transients)
        idx = idx[(idx > edge) & (idx < t.size - 1 - edge)]
    times, vals = [], []
    for k in idx:
        ym, y0, yp = y[k - 1], y[k], y[k + 1]
        den = ym - 2 * y0 + yp
        p = 0.5 * (ym - yp) / den if den != 0 else 0.0
        p = float(np.clip(p, -0.5, 0.5))
        times.append(t[k] + p * dt)
        vals.append(abs(y0 - 0.25 * (ym - yp) * p))
    times_a, vals_a = np.array(times), np.array(vals)
    if vals_a.size:
        use = vals_a >= max(floor_ratio * vals_a.max(), 5 * noise)
        # keep the contiguous run from the start: once the decay reaches the floor, stop
        stop = np.argmin(use) if not np.all(use) else use.size
        times_a, vals_a = times_a[:stop], vals_a[:stop]
    if vals_a.size < 3:
        raise DataError(
            f"{source}: only {vals_a.size} usable oscillation peaks above the noise; the "
            "logarithmic decrement needs at least 3 (log a longer or less noisy decay)"
        )
    slope = np.polyfit(times_a, np.log(vals_a), 1)[0]
    sigma = float(-slope)
    delta = float(sigma * 2 * np.pi / wd_rad_s)
    return LogDecrement(
        delta=delta,
        zeta=zeta_from_decrement(delta) if delta > 0 else float("nan"),
        sigma_per_s=sigma,
        n_peaks=int(vals_a.size),
        cycles=float((times_a[-1] - times_a[0]) * wd_rad_s / (2 * np.pi)),
        peak_times_s=tuple(float(v) for v in times_a),
        peak_values=tuple(float(v) for v in vals_a),
    )


@dataclass(frozen=True)
class DampedSineFit:
    """x = e^(-sigma tau) (b1 cos wd tau + b2 sin wd tau) + offset, fitted by least squares."""

    wd_rad_s: float
    sigma_per_s: float
    zeta: float
    wn_rad_s: float
    amplitude: float
    phase_rad: float
    offset: float
    t_start_s: float
    mse: float
    wd_ci95: tuple[float, float]
    zeta_ci95: tuple[float, float]

    def model(self, time_s):
        tau = np.asarray(time_s, dtype=float) - self.t_start_s
        return (
            self.amplitude
            * np.exp(-self.sigma_per_s * tau)
            * np.cos(self.wd_rad_s * tau + self.phase_rad)
            + self.offset
        )

    def to_dict(self) -> dict:
        return asdict(self)


def fit_damped_sinusoid(
    time_s, x, *, wd_rad_s: float, sigma_per_s: float, source: str = ""
) -> DampedSineFit:
    """Least-squares damped sinusoid, started at (wd, sigma); 95 % intervals on wd and zeta."""
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(x, dtype=float)
    tau = t - t[0]
    sig0 = max(float(sigma_per_s), 1e-6)
    # linear start for amplitudes and offset at the given (wd, sigma)
    e = np.exp(-sig0 * tau)
    basis = np.column_stack(
        [e * np.cos(wd_rad_s * tau), e * np.sin(wd_rad_s * tau), np.ones_like(t)]
    )
    b1, b2, off = np.linalg.lstsq(basis, x, rcond=None)[0]

    def model(tt, p1, p2, sg, wd, c0):
        ee = np.exp(-sg * tt)
        return ee * (p1 * np.cos(wd * tt) + p2 * np.sin(wd * tt)) + c0

    try:
        popt, pcov = optimize.curve_fit(
            model, tau, x, p0=[b1, b2, sig0, wd_rad_s, off], maxfev=20000
        )
    except (RuntimeError, ValueError) as err:
        raise DataError(f"{source}: damped-sinusoid fit failed ({err})") from None
    p1, p2, sg, wd, c0 = (float(v) for v in popt)
    wd = abs(wd)
    wn = float(np.hypot(sg, wd))
    zeta = sg / wn
    dof = max(x.size - 5, 1)
    q = float(stats.t.ppf(0.975, dof))
    if np.all(np.isfinite(pcov)):
        sd_wd = float(np.sqrt(max(pcov[3, 3], 0)))
        # zeta = sg / sqrt(sg^2 + wd^2): gradient wrt (sg, wd)
        g = np.array([wd**2 / wn**3, -sg * wd / wn**3])
        cov2 = pcov[np.ix_([2, 3], [2, 3])]
        sd_z = float(np.sqrt(max(g @ cov2 @ g, 0)))
        wd_ci, z_ci = (wd - q * sd_wd, wd + q * sd_wd), (zeta - q * sd_z, zeta + q * sd_z)
    else:
        wd_ci = z_ci = (float("nan"), float("nan"))
    resid = x - model(tau, *popt)
    return DampedSineFit(
        wd_rad_s=wd,
        sigma_per_s=sg,
        zeta=float(zeta),
        wn_rad_s=wn,
        amplitude=float(np.hypot(p1, p2)),
        phase_rad=float(np.arctan2(-p2, p1)),
        offset=c0,
        t_start_s=float(t[0]),
        mse=float(np.mean(resid**2)),
        wd_ci95=(float(wd_ci[0]), float(wd_ci[1])),
        zeta_ci95=(float(z_ci[0]), float(z_ci[1])),
    )


#: Longest decay analysed at once [samples].  A longer log (hours at 1 kHz) is first cut
#: where the decay has sunk into the noise (block RMS below twice the noise's, with half as
#: much again kept), and if still longer, decimated with a zero-phase FIR anti-alias filter
#: (scipy.signal.decimate) as long as the mode stays below a fifth of the new Nyquist.  Cut
#: samples hold noise only; the estimates agree with the whole record's within their 95 %
#: intervals (benchmarks/bench_large_logs.py).
MODE_MAX_SAMPLES = 1 << 18
_BLOCK = 256


def _long_decay(t: np.ndarray, x: np.ndarray, source: str):
    """(t, x, FFT-peak wd) of the part of a long record that holds the decay."""
    n = x.size
    if n > MODE_MAX_SAMPLES:
        nb = n // _BLOCK
        xc = x[: nb * _BLOCK] - np.median(x)
        rms = np.sqrt(np.mean(xc.reshape(nb, _BLOCK) ** 2, axis=1))
        del xc
        noise = float(np.median(rms[-max(nb // 4, 1) :]))
        low = np.flatnonzero(rms[1:] < 2 * noise)
        if low.size:
            end = min(n, int(1.5 * (low[0] + 1) * _BLOCK) + _BLOCK)
            t, x = t[:end], x[:end]
    if x.size > MODE_MAX_SAMPLES:
        q = int(np.ceil(x.size / MODE_MAX_SAMPLES))
        xd = signal.decimate(x, q, ftype="fir", zero_phase=True)
        td = t[::q][: xd.size]
        wd = fft_peak_rad_s(td, xd, source=source)
        nyq_rad_s = np.pi / (td[1] - td[0])
        if wd < 0.2 * nyq_rad_s:
            return td, xd, wd
        t, x = t[:MODE_MAX_SAMPLES], x[:MODE_MAX_SAMPLES]
    return t, x, fft_peak_rad_s(t, x, source=source)


@dataclass(frozen=True)
class ModeResult:
    """Identified feedhorn mode.  ``wd_rad_s``, ``wn_rad_s``, ``zeta`` are those of ``method``
    (``fit``: the damped-sinusoid fit; ``thesis``: FFT peak and logarithmic decrement); the
    other estimates are kept beside them."""

    source: str
    column: str
    method: str
    wd_rad_s: float
    wn_rad_s: float
    zeta: float
    fft_wd_rad_s: float
    logdec: LogDecrement
    fit: DampedSineFit
    t_start_s: float
    sample_rate_hz: float

    @property
    def wd_hz(self) -> float:
        return self.wd_rad_s / (2 * np.pi)

    def to_dict(self) -> dict:
        keys = "source column method wd_rad_s wn_rad_s zeta wd_hz t_start_s sample_rate_hz"
        return {
            **{k: getattr(self, k) for k in keys.split()},
            "estimates": {
                "fft_wd_rad_s": self.fft_wd_rad_s,
                "logdec_zeta": self.logdec.zeta,
                "logdec_delta": self.logdec.delta,
                "logdec_peaks": self.logdec.n_peaks,
                "logdec_cycles": self.logdec.cycles,
                "fit_wd_rad_s": self.fit.wd_rad_s,
                "fit_zeta": self.fit.zeta,
                "fit_wd_ci95": list(self.fit.wd_ci95),
                "fit_zeta_ci95": list(self.fit.zeta_ci95),
                "fit_mse": self.fit.mse,
            },
        }

    def profile_updates(self) -> dict[str, dict[str, float]]:
        return {"antenna": {"feedhorn_wd_rad_s": self.wd_rad_s, "feedhorn_zeta": self.zeta}}

    def __repr__(self) -> str:
        return (
            f"<ModeResult {self.method} wd={self.wd_rad_s:.4g} rad/s wn={self.wn_rad_s:.4g} "
            f"rad/s zeta={self.zeta:.3g}>"
        )


def identify_mode(
    time_s, x, *, method: Method = "fit", source: str = "", column: str = ""
) -> ModeResult:
    """Damped natural frequency, natural frequency and damping ratio of a free vibration.

    Parameters
    ----------
    time_s, x : array
        The accelerometer log: time [s] and acceleration (any unit, any offset; the impulse
        anywhere in it).  The analysis starts at the largest excursion, with at least 20
        samples after it; a jittery log is resampled at its median interval.
    method : {"fit", "thesis"}
        Which estimate to report as ``wd_rad_s``/``zeta``: the damped-sinusoid fit (default)
        or the thesis's FFT peak and logarithmic decrement.
    source : str, optional
        Where the log came from (a file name), for messages and the result.
    column : str, optional
        The signal's name (a log column), carried into the result.

    Returns
    -------
    ModeResult
        ``wd_rad_s`` (damped natural frequency [rad/s]), ``wn_rad_s`` [rad/s] and ``zeta``
        of ``method``, with the other estimates beside them (``fft_wd_rad_s``, ``logdec``,
        ``fit``); ``profile_updates()`` gives the ``[antenna]`` fields to write.

    Raises
    ------
    ConfigError
        An unknown ``method``.
    DataError
        Too few samples after the impulse, no spectral peak, a failed fit, or a damping
        ratio outside 0..1 (the signal does not decay like a free vibration).

    Examples
    --------
    >>> from vsatctl.ident import synthetic
    >>> log = synthetic.free_vibration_log(wd_rad_s=16.0, zeta=0.0133)
    >>> r = identify_mode(log.time_s, log["accel"])
    >>> round(r.wd_rad_s, 2), round(r.zeta, 4)
    (16.0, 0.0133)
    """
    if method not in ("fit", "thesis"):
        raise ConfigError(f"method must be one of fit, thesis; got {method!r}")
    t, xu, dt = uniform_samples(time_s, x, source=source)
    k0 = int(np.argmax(np.abs(xu - np.median(xu))))
    t, xu = t[k0:], xu[k0:]
    if xu.size < 20:
        raise DataError(
            f"{source}: only {xu.size} samples after the impulse (the largest excursion); "
            "the mode needs at least 20"
        )
    t, xu, wd_fft = _long_decay(t, xu, source)
    ld = log_decrement(t, xu, wd_rad_s=wd_fft, source=source)
    sig0 = ld.sigma_per_s if np.isfinite(ld.sigma_per_s) and ld.sigma_per_s > 0 else 0.01 * wd_fft
    fit = fit_damped_sinusoid(t, xu, wd_rad_s=wd_fft, sigma_per_s=sig0, source=source)
    if method == "fit":
        wd, zeta = fit.wd_rad_s, fit.zeta
    else:
        wd, zeta = wd_fft, ld.zeta
    if not (np.isfinite(zeta) and 0 < zeta < 1):
        raise DataError(
            f"{source}: the {method} estimate of the damping ratio is {zeta:.3g}, not within "
            "0..1: the signal does not decay like a free vibration"
        )
    return ModeResult(
        source=source,
        column=column,
        method=method,
        wd_rad_s=float(wd),
        wn_rad_s=wn_from_wd(wd, zeta),
        zeta=float(zeta),
        fft_wd_rad_s=float(wd_fft),
        logdec=ld,
        fit=fit,
        t_start_s=float(t[0]),
        sample_rate_hz=1.0 / dt,
    )
