"""Input shapers on the reference (issue 14, item 4): ZV, ZVD, MZV, EI, 2-hump EI.

A shaper is a train of impulses A_i at times t_i (sum A_i = 1) convolved with the reference, so
the lightly damped mode (the feedhorn: damped 16 rad/s, zeta 0.0133, SPEC 2) receives
impulses that cancel.  Amplitudes and times (Td = 2 pi / wd the damped period,
K = exp(-zeta pi / sqrt(1 - zeta^2))):

* ZV:  [1, K] / (1 + K) at [0, Td/2]
* ZVD: [1, 2K, K^2] / (1 + K)^2 at [0, Td/2, Td]
* MZV: [1 - 1/sqrt2, (sqrt2 - 1) k, (1 - 1/sqrt2) k^2] (k = exp(-0.75 zeta pi / sqrt(1 - zeta^2)))
  normalised, at [0, 3 Td/8, 3 Td/4]
* EI (tolerance V = 5 %): [(1 + V)/4, (1 - V) K/2, (1 + V) K^2/4] normalised, at [0, Td/2, Td]
* 2-hump EI (V = 5 %): X = (V^2 (sqrt(1 - V^2) + 1))^(1/3),
  A1 = A4 = (3 X^2 + 2 X + 3 V^2) / (16 X), A2 = A3 = 1/2 - A1, times K^i, at i Td/2.

The residual vibration of a mode (w, zeta) left by a shaper, relative to an unshaped step:
V = exp(-zeta w t_n) |sum A_i exp(zeta w t_i) exp(j w sqrt(1 - zeta^2) t_i)|.

Discrete form (what runs at the controller period T): an impulse at t_i between periods n and
n + 1 (n = floor(t_i / T)) is split between them in proportion (n + 1 - t_i/T, t_i/T - n): a
linear-interpolation fractional delay, which keeps each impulse's amplitude and mean time exact
(plain rounding to the nearest period moves a time by up to T/2 = 5 ms -- 3.7 ms for the
feedhorn's Td/2 = 196 ms -- and leaves about 3 % residual at the nominal frequency).  Every
residual this module reports for a ``dt_s`` uses those discrete taps -- the shaper that runs.
The step primitive :func:`shaper_step` is an FIR over the last n_max + 1 reference samples.

Fixed point (firmware x100): amplitudes are quantised to 0.01 with their sum kept exactly 1 (the
rounding remainder goes to the largest impulse) and the output is rounded to a hundredth of a
BIT (exactly, on the firmware's integer grid: samples in q = 1/rate^2 count, the sum of
integer products, one rounding half away from zero), so a constant reference passes unchanged
and |r_fp - r_float| <= sum|A_i - q(A_i)| max|r| + 0.005 (see :func:`fixed_point_bound`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from ..errors import ConfigError, is_number, one_of
from .fixedpoint import coef_int, div_round, fixed_format, to_grid

KINDS = ("zv", "zvd", "mzv", "ei", "2hump-ei")
EI_TOLERANCE = 0.05
MAX_TAPS = 4096  # periods of history: bounds the state


def continuous_impulses(kind: str, freq_hz: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """(amplitudes, times_s) of the ideal shaper for a mode of damped frequency ``freq_hz``."""
    one_of("shaper", kind, KINDS)
    if not (is_number(freq_hz) and 0.01 <= freq_hz <= 1000):
        raise ConfigError(f"shaper frequency must be within 0.01..1000 Hz, got {freq_hz!r}")
    if not (is_number(zeta) and 0 <= zeta < 1):
        raise ConfigError(
            f"shaper damping ratio must be within 0..1 (exclusive of 1), got {zeta!r}"
        )
    td = 1.0 / freq_hz
    r = math.sqrt(1.0 - zeta * zeta)
    k = math.exp(-zeta * math.pi / r)
    if kind == "zv":
        a, t = [1.0, k], [0.0, 0.5 * td]
    elif kind == "zvd":
        a, t = [1.0, 2 * k, k * k], [0.0, 0.5 * td, td]
    elif kind == "mzv":
        km = math.exp(-0.75 * zeta * math.pi / r)
        a1 = 1.0 - 1.0 / math.sqrt(2.0)
        a, t = [a1, (math.sqrt(2.0) - 1.0) * km, a1 * km * km], [0.0, 0.375 * td, 0.75 * td]
    elif kind == "ei":
        v = EI_TOLERANCE
        a, t = [0.25 * (1 + v), 0.5 * (1 - v) * k, 0.25 * (1 + v) * k * k], [0.0, 0.5 * td, td]
    else:
        v = EI_TOLERANCE
        x = (v * v * (math.sqrt(1 - v * v) + 1)) ** (1.0 / 3.0)
        a1 = (3 * x * x + 2 * x + 3 * v * v) / (16 * x)
        a2 = 0.5 - a1
        a = [a1, a2 * k, a2 * k * k, a1 * k**3]
        t = [0.0, 0.5 * td, td, 1.5 * td]
    a = np.asarray(a, float)
    return a / a.sum(), np.asarray(t, float)


def residual_vibration(amplitudes, times_s, wn_rad_s, zeta):
    """Residual vibration (fraction of the unshaped one) of a mode of *natural* frequency
    ``wn_rad_s`` (vectorised over it) and damping ``zeta`` after the impulse train."""
    w = np.asarray(wn_rad_s, float)[..., None]
    a, t = np.asarray(amplitudes, float), np.asarray(times_s, float)
    wd = w * math.sqrt(1.0 - zeta * zeta)
    e = np.exp(zeta * w * (t - t[-1]))
    c = (a * e * np.cos(wd * t)).sum(-1)
    s = (a * e * np.sin(wd * t)).sum(-1)
    out = np.hypot(c, s)
    return float(out) if out.ndim == 0 else out


@njit(cache=True)
def shaper_step(state, r: float, taps, amps, fx) -> float:
    """One period of the FIR: push reference ``r`` [BITS], return the shaped one.

    ``state``: [head, history of n_max + 1 samples ...] (:func:`shaper_state`); ``taps``:
    integer delays n_i (as floats), ``amps``: A_i (quantised in fixed point); ``fx`` the
    fixed-point format (:func:`.fixedpoint.fixed_format`; scale 0: floating point).  Fixed
    point: the samples on the grid q, sum (A_i x scale) r_q exact, rounded half away from zero
    to 1/scale BIT."""
    size = state.shape[0] - 1
    head = int(state[0])
    state[1 + head] = r
    y = 0.0
    num = 0
    q = int(fx[1] * fx[1])
    for i in range(taps.shape[0]):
        j = head - int(taps[i])
        if j < 0:
            j += size
        if fx[0] == 0.0:
            y += amps[i] * state[1 + j]
        else:
            num += coef_int(amps[i], fx[0]) * to_grid(state[1 + j], q)
    head += 1
    if head >= size:
        head = 0
    state[0] = head
    if fx[0] != 0.0:
        return div_round(num, q) / fx[0]
    return y


def shaper_state(n_max: int, initial_bits: float = 0.0) -> np.ndarray:
    s = np.full(n_max + 2, float(initial_bits))
    s[0] = 0.0
    return s


@dataclass(frozen=True)
class ShaperSpec:
    """Which shaper, for which mode (damped frequency [Hz], damping ratio)."""

    kind: str = "zvd"
    freq_hz: float = 16.0 / (2 * math.pi)
    zeta: float = 0.0133
    fixed_point: bool = False

    def __post_init__(self):
        continuous_impulses(self.kind, self.freq_hz, self.zeta)  # validates

    @classmethod
    def from_profile(cls, profile, kind: str = "zvd", **kw) -> ShaperSpec:
        """Default mode: the profile's identified feedhorn mode (damped wd, zeta at rest)."""
        an = profile.antenna
        kw.setdefault("freq_hz", an.feedhorn_wd_rad_s / (2 * math.pi))
        kw.setdefault("zeta", an.feedhorn_zeta)
        return cls(kind, **kw)

    def impulses(self) -> tuple[np.ndarray, np.ndarray]:
        return continuous_impulses(self.kind, self.freq_hz, self.zeta)

    def discrete(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(taps n_i, amplitudes) at period ``dt_s``; amplitudes quantised in fixed point."""
        if not (is_number(dt_s) and 1e-5 <= dt_s <= 1):
            raise ConfigError(f"dt_s must be within 1e-5..1 s, got {dt_s!r}")
        a, t = self.impulses()
        x = t / dt_s
        lo = np.floor(x + 1e-9)
        frac = np.clip(x - lo, 0.0, 1.0)
        frac[frac < 1e-9] = 0.0
        # each impulse split between its two neighbouring periods (linear interpolation)
        taps = np.concatenate([lo, lo + 1.0])
        amps = np.concatenate([a * (1.0 - frac), a * frac])
        keep = amps > 0
        taps, amps = taps[keep], amps[keep]
        n = np.unique(taps)
        a = np.array([amps[taps == k].sum() for k in n])
        if n[-1] > MAX_TAPS:
            raise ConfigError(
                f"shaper {self.kind} at {self.freq_hz:g} Hz lasts {t[-1]:g} s, more than "
                f"{MAX_TAPS} periods of {dt_s:g} s; use a frequency >= "
                f"{t[-1] * self.freq_hz / (MAX_TAPS * dt_s):g} Hz"
            )
        if self.fixed_point:
            q = np.round(a * 100.0) / 100.0
            q[np.argmax(q)] += 1.0 - q.sum()
            a = np.round(q * 100.0) / 100.0
        return n, a

    def duration_s(self, dt_s: float | None = None) -> float:
        """Time the shaper adds to a move (its last impulse; quantised when ``dt_s`` given)."""
        if dt_s is None:
            return float(self.impulses()[1][-1])
        return float(self.discrete(dt_s)[0][-1] * dt_s)

    def wn_rad_s(self) -> float:
        return 2 * math.pi * self.freq_hz / math.sqrt(1 - self.zeta**2)

    def robustness(self, ratios=None, *, dt_s: float | None = 0.01) -> ShaperRobustness:
        """Residual vibration vs the actual/assumed frequency ratio (default 0.5..1.5)."""
        r = np.linspace(0.5, 1.5, 201) if ratios is None else np.asarray(ratios, float)
        if dt_s is None:
            a, t = self.impulses()
        else:
            n, a = self.discrete(dt_s)
            t = n * dt_s
        res = np.atleast_1d(residual_vibration(a, t, self.wn_rad_s() * r, self.zeta))
        return ShaperRobustness(self.kind, r, res)

    def label(self) -> str:
        """'MZV shaper (2.55 Hz, zeta 0.05)': the kind and the mode it cancels."""
        return f"{self.kind.upper()} shaper ({self.freq_hz:.3g} Hz, zeta {self.zeta:.3g})"

    def to_dict(self) -> dict:
        return {"kind": self.kind, "freq_hz": self.freq_hz, "zeta": self.zeta,
                "fixed_point": self.fixed_point}  # fmt: skip


@dataclass(frozen=True)
class ShaperRobustness:
    """Residual vibration (fraction of unshaped) vs frequency ratio actual/assumed."""

    kind: str
    frequency_ratio: np.ndarray
    residual: np.ndarray

    def to_dict(self) -> dict:
        return {"kind": self.kind, "frequency_ratio": self.frequency_ratio.tolist(),
                "residual": self.residual.tolist()}  # fmt: skip

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        ax = ax or plt.gca()
        ax.plot(self.frequency_ratio, 100 * self.residual, label=self.kind.upper())
        ax.set_xlabel("actual / assumed mode frequency")
        ax.set_ylabel("residual vibration [%]")
        return ax


class InputShaper:
    """``reset(r0)``, ``step(r) -> shaped r`` once per period."""

    def __init__(self, spec: ShaperSpec, dt_s: float = 0.01):
        self.spec, self.dt_s = spec, float(dt_s)
        self.taps, self.amps = spec.discrete(self.dt_s)
        self._fx = fixed_format(100 if spec.fixed_point else 0, self.dt_s)
        self._s = shaper_state(int(self.taps[-1]))
        self.reset(0.0)

    def __repr__(self):
        s = self.spec
        return (
            f"<InputShaper {s.kind} f={s.freq_hz:.4g} Hz zeta={s.zeta:g} "
            f"taps={self.taps.astype(int).tolist()} T={self.dt_s:g} s>"
        )

    def reset(self, initial_bits: float = 0.0) -> None:
        self._s[1:] = float(initial_bits)
        self._s[0] = 0.0

    def step(self, r_bits: float) -> float:
        return float(shaper_step(self._s, float(r_bits), self.taps, self.amps, self._fx))


def fixed_point_bound(spec: ShaperSpec, r_bits, dt_s: float = 0.01):
    """The stated bound on |r_fp - r_float| for references of magnitude |r| (vectorised)."""
    fl = ShaperSpec(spec.kind, spec.freq_hz, spec.zeta).discrete(dt_s)[1]
    fp = ShaperSpec(spec.kind, spec.freq_hz, spec.zeta, True).discrete(dt_s)[1]
    grid = 0.5 / round(1.0 / dt_s) ** 2  # samples off the grid q placed on it
    return np.abs(fl - fp).sum() * np.abs(np.asarray(r_bits, float)) + 0.005 + grid + 1e-9


@dataclass(frozen=True)
class ShaperRow:
    kind: str
    duration_s: float
    residual_pct: float
    residual_minus20_pct: float
    residual_plus20_pct: float
    worst_within_20_pct: float
    impulses: int

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def compare_shapers(
    freq_hz: float, zeta: float, dt_s: float = 0.01, kinds=KINDS
) -> list[ShaperRow]:
    """Per shaper: the time it adds and its residual at 0 and +/-20 % frequency error (and the
    worst within +/-20 %), with the impulse times quantised to ``dt_s``."""
    rows = []
    ratios = np.linspace(0.8, 1.2, 81)
    for k in kinds:
        sp = ShaperSpec(k, freq_hz, zeta)
        res = sp.robustness(ratios, dt_s=dt_s).residual
        rows.append(
            ShaperRow(k, sp.duration_s(dt_s), 100 * float(res[40]), 100 * float(res[0]),
                      100 * float(res[-1]), 100 * float(res.max()), len(sp.impulses()[0]))
        )  # fmt: skip
    return rows
