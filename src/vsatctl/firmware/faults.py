"""``vsatctl firmware faults``: fault injection on the emulated controller.

The firmware runs on simavr in closed loop with the simulator's plant (the ``firmware pil``
setup); each run makes one move and injects one fault at a point of it, at the sensor (the
reading the emulated SPI ADC answers), at the plant (a stalled actuator), at the MCU (a hung
control timer, a brown-out reset) or on the command port.  Every period the true position,
the reading, the command on the pins and the firmware's own telemetry record (read from its
RAM, so the service mode stays off) are logged; the run then checks the targets of issue 26:
the drive is 0 within :data:`DRIVE_ZERO_MS` of the fault becoming detectable, the antenna
never goes past an operating limit by more than :data:`LIMIT_OVER_COUNTS` nor within
:data:`LOCK_MARGIN_COUNTS` of the lock, the latched code is the fault's, a normal command is
refused until the explicit reset and accepted after it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..profile import Profile
from .faults_params import CODE_OF, CODES, LOCK_MARGIN_COUNTS, SERVICE_KEY, fault_params
from .pil import EmulatedController, _symbol, pil_scenario, plant_loop, plant_period
from .toolchain import avr_tools
from .wire import FIELDS

DRIVE_ZERO_MS = 50.0
LIMIT_OVER_COUNTS = 5
FLAG_FAULT = 0x80
ADDR_ETIMSK = 0x7D  # ATmega64 (and simavr's atmega128): Timer3's interrupt enables
OCIE3A = 0x10
BORF = 0x04
#: the injected faults: the codes that are right for each (the first is the expected one)
EXPECTED = {
    "open wiper": ("sensor",),
    "shorted wiper": ("sensor",),
    "frozen reading": ("stall", "following"),
    "noise": ("rate",),
    "spike": ("rate",),
    "slipping coupling": ("following", "stall"),
    "stalled actuator": ("stall", "following"),
    "watchdog reset": ("watchdog",),
    "brown-out": ("brown-out",),
    "open-loop timeout": ("timeout",),
    "command flood": ("none",),
    "stray bytes": ("none",),
}
FRACTIONS = (0.25, 0.5, 0.75)  # injection points, as fractions of the move's duration
ONCE = ("open-loop timeout", "command flood", "stray bytes")  # whole-move or one-point runs
NOISE_FAULT_COUNTS = 20  # the noise fault: +-20 counts (the rate check's 13 a period)
SPIKE_COUNTS = 300
SLIP_FRACTION = 0.3  # the slipping coupling passes this fraction of the motion to the pot
POST_S = {"slipping coupling": 3.0}  # observed after the injection (default 1.5 s): the lag
# of a slipping coupling takes its time to reach the following-error bound
REST_SETTLE_S = 12.0  # at rest: measured from this long after the boot's hold
STRAY = (b"XK1\n", b"XT1\n", b"XP200\n", b"XK99999\n", b"XS1234\n", b"XS2625\n", b"XP-255\n",
         b"XS 2626\n", b"X\x00K1\n", b"xk1\n", b"XK1 XT1\n", b"\xa5\x5aXT1\n")  # fmt: skip


@dataclass
class FaultRun:
    fault: str
    at_s: float  # injection, from the move's start
    detect_ms: float | None  # the firmware latched a fault, after the injection
    drive_zero_ms: float | None  # the pins drive 0 for good, after the fault was detectable
    excursion_counts: float  # travel of the antenna from the injection until it rests
    past_limit_counts: float  # beyond an operating limit (0: never)
    lock_margin_counts: float  # closest approach to the lock
    code: str
    passed: bool
    detectable_ms: float = 0.0  # when the fault became detectable, after the injection
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        for k in ("detect_ms", "drive_zero_ms", "detectable_ms"):
            if d[k] is not None:
                d[k] = round(d[k], 1)
        return d


@dataclass
class FaultReport:
    faults: list[FaultRun]
    no_fault_moves: int
    false_trips: int
    rest: dict
    isr_cycles_max: int
    cpu_load_pct: float
    move: dict

    @property
    def passed(self) -> bool:
        quiet = not self.rest or (self.rest["drive_nonzero_periods"] == 0
                                  and self.rest["reversals"] == 0)  # fmt: skip
        return all(r.passed for r in self.faults) and self.false_trips == 0 and quiet

    def to_dict(self) -> dict:
        return {
            "faults": [r.to_dict() for r in self.faults],
            "no_fault_runs": {"moves": self.no_fault_moves, "false_trips": self.false_trips},
            "rest": self.rest,
            "isr_cycles_max": self.isr_cycles_max,
            "cpu_load_pct": round(self.cpu_load_pct, 2),
            "move": self.move,
            "passed": self.passed,
        }

    def table(self) -> list[list[str]]:
        def f(v):
            return "-" if v is None else f"{v:.0f}"

        return [
            [r.fault, f"{r.at_s:.2f}", f(r.detect_ms), f(r.drive_zero_ms),
             f"{r.excursion_counts:.0f}", f"{r.past_limit_counts:.0f}",
             f"{r.lock_margin_counts:.0f}", r.code, "yes" if r.passed else "NO"]
            for r in self.faults
        ]  # fmt: skip


class Bench:
    """One emulated controller over the plant: period by period, with the injections."""

    def __init__(self, elf: Path, fl, profile: Profile, start: int, *, disturbances=None,
                 seed: int = 0, effects=None):  # fmt: skip
        from ..plant.disturbances import Disturbances

        self.fl, self.profile = fl, profile
        self.mcu = EmulatedController(elf, fl)
        nm = avr_tools()["avr-nm"]
        self.addr_tel = _symbol(elf, "telemetry", nm)
        self.addr_faults = _symbol(elf, "faults", nm)
        sc = pil_scenario(fl, start, start, 1.0, stall=False, effects=effects)
        sc = dataclasses.replace(sc, disturbances=disturbances or Disturbances())
        self.loop = plant_loop(profile, sc)
        self.rng = np.random.default_rng(seed)
        self.t = 0
        self.log = {k: [] for k in ("true", "reading", "u", "flags", "error_q", "isr")}
        self.noise = 0
        self.reading_fn = None  # true counts -> reading, when a sensor fault is injected
        self.plant_stuck = False
        self.hung = False

    @property
    def true(self) -> int:
        return int(self.loop.position_bits)

    def reading(self) -> int:
        r = self.true if self.reading_fn is None else int(self.reading_fn(self.true))
        if self.noise:
            r += int(self.rng.integers(-self.noise, self.noise + 1))
        return int(min(max(r, 0), 2**self.fl.adc_bits - 1))

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            r = self.reading()
            if self.hung:
                done = self.mcu.run_cycles(r, self.fl.cycles_per_period)
                u, cyc = self.mcu.drive, 0
                self.hung = done == 0
            else:
                u, cyc = self.mcu.period(r)
            tel = FIELDS.unpack(self.mcu.peek(self.addr_tel, FIELDS.size))
            lg = self.log
            lg["true"].append(self.true)
            lg["reading"].append(r)
            lg["u"].append(u)
            lg["flags"].append(tel[8])
            lg["error_q"].append(tel[4])
            lg["isr"].append(cyc)
            if not self.plant_stuck:
                plant_period(self.loop, u)
            self.t += 1

    def send(self, line: bytes) -> None:
        self.mcu.uart_write(line)

    def code(self) -> str:
        return CODES[self.mcu.peek(self.addr_faults, 1)[0]][0]

    def close(self) -> None:
        self.mcu.close()


def _first(mask: np.ndarray, start: int = 0) -> int | None:
    idx = np.flatnonzero(mask[start:])
    return None if not len(idx) else int(idx[0]) + start


class Suite:
    """The fault-injection suite of one built firmware."""

    def __init__(self, profile: Profile, out_dir: str | Path, *, profile_source="built-in",
                 start: int = 2000, target: int = 3000):  # fmt: skip
        from .build import build
        from .params import firmware_loop

        self.profile = profile
        self.fl = firmware_loop(profile)
        self.fp = fault_params(self.fl)
        for name, v in (("start", start), ("target", target)):
            if not self.fl.limit_lo + 100 <= v <= self.fl.limit_hi - 100:
                raise ConfigError(
                    f"--{name} must be within {self.fl.limit_lo + 100}..{self.fl.limit_hi - 100}"
                    f" counts, got {v}"
                )
        if abs(target - start) < 200:
            raise ConfigError("the move must be at least 200 counts long")
        self.start, self.target = start, target
        self.build = build(self.fl, Path(out_dir), profile_source=profile_source)
        self.T = self.fl.period_s
        self.isr_max = 0
        self.move_s = self._move_duration()

    def bench(self, **kw) -> Bench:
        b = Bench(self.build.elf, self.fl, self.profile, self.start, **kw)
        b.step(10)  # boot and hold
        return b

    def _done(self, b: Bench) -> None:
        self.isr_max = max(self.isr_max, max(b.log["isr"] or [0]))
        b.close()

    def _move_duration(self) -> float:
        """A fault-free move's time to reach the target within 2 counts."""
        b = self.bench()
        b.send(b"XG%d\n" % self.target)
        k0 = b.t
        b.step(int(20 / self.T))
        true = np.asarray(b.log["true"][k0:])
        self._done(b)
        k = _first(np.abs(true - self.target) <= 2)
        if k is None:
            raise ConfigError(f"the fault-free move {self.start} -> {self.target} never arrives")
        return k * self.T

    # --- one injected fault -----------------------------------------------------------------
    def inject(self, b: Bench, kind: str) -> None:
        if kind == "open wiper":
            b.reading_fn = lambda t: 2**self.fl.adc_bits - 1
        elif kind == "shorted wiper":
            b.reading_fn = lambda t: 0
        elif kind == "frozen reading":
            r = b.reading()
            b.reading_fn = lambda t: r
        elif kind == "noise":
            b.noise = NOISE_FAULT_COUNTS
        elif kind == "spike":
            k = b.t
            b.reading_fn = lambda t: t + SPIKE_COUNTS if b.t == k else t
        elif kind == "slipping coupling":
            t0 = b.true
            b.reading_fn = lambda t: t0 + SLIP_FRACTION * (t - t0)
        elif kind == "stalled actuator":
            b.plant_stuck = True
        elif kind == "watchdog reset":
            # the control interrupt no longer runs (a hung control): the main loop goes on,
            # nobody feeds the watchdog
            m = b.mcu.peek(ADDR_ETIMSK, 1)[0]
            b.mcu.poke(ADDR_ETIMSK, bytes([m & ~OCIE3A & 0xFF]))
            b.hung = True
        elif kind == "brown-out":
            b.mcu.reset(BORF)
        elif kind == "command flood":
            b.send(b"AZ EL\nSA\nAZ\n" * 300)
        elif kind == "stray bytes":
            b.send(b"".join(STRAY))

    def clear(self, b: Bench) -> None:
        b.reading_fn, b.noise, b.plant_stuck = None, 0, False

    def detectable(self, b: Bench, kind: str, k_inj: int, k_det: int) -> int:
        """The period the fault became detectable: its signature is in the data."""
        lg = {k: np.asarray(v) for k, v in b.log.items()}
        fp = self.fp
        if kind == "noise":
            step = np.abs(np.diff(lg["reading"]))
            k = _first(step > fp.rate_step, k_inj - 1)
            return k_inj if k is None else k + 1
        if kind in ("frozen reading", "stalled actuator", "slipping coupling"):
            # driven hard over the window before k (the applied drive), the reading within
            # the band over it
            w = fp.stall_periods
            hard = np.abs(lg["u"]) >= fp.u_hard
            cand = []
            for k in range(k_inj + w, len(hard)):
                seg = lg["reading"][k - w : k + 1]
                if hard[k - w : k].all() and np.ptp(seg) <= fp.stall_band:
                    cand.append(k)
                    break
            lag = np.abs(lg["error_q"]) > fp.following_max * self.fl.q
            kf = _first(lag, k_inj)
            cand += [kf] if kf is not None else []
            return min(cand) if cand else k_det
        return k_inj

    def run(self, kind: str, frac: float) -> FaultRun:
        if kind == "open-loop timeout":
            return self._run_timeout()
        b = self.bench()
        T = self.T
        b.send(b"XG%d\n" % self.target)
        k_move = b.t
        b.step(max(1, round(frac * self.move_s / T)))
        k_inj = b.t
        self.inject(b, kind)
        b.step(round((self.move_s + 1.0) / T) if kind in ONCE else round(POST_S.get(kind, 1.5) / T))
        return self._judge(b, kind, k_move, k_inj)

    def _run_timeout(self) -> FaultRun:
        b = self.bench()
        b.send(b"XS%d\nXP120\n" % SERVICE_KEY)
        k_inj = b.t
        b.step(self.fp.open_timeout_periods + 50)
        r = self._judge(b, "open-loop timeout", k_inj, k_inj,
                        k_able=k_inj + self.fp.open_timeout_periods)  # fmt: skip
        r.at_s = self.fp.open_timeout_periods * self.T
        return r

    def _judge(self, b: Bench, kind: str, k_move: int, k_inj: int, k_able=None) -> FaultRun:
        T, fl = self.T, self.fl
        flags = np.asarray(b.log["flags"])
        k_det = _first((flags & FLAG_FAULT) != 0, k_inj)
        if kind == "watchdog reset" and k_det is None:
            k_det = _first(np.asarray(b.log["isr"][k_inj:]) > 0)
            k_det = None if k_det is None else k_det + k_inj
        code = b.code()
        notes: list[str] = []
        ok_code = code in EXPECTED[kind]
        if k_able is None:
            k_able = self.detectable(b, kind, k_inj, b.t - 1 if k_det is None else k_det)
        k_end = b.t
        # a normal command is refused while the fault is latched ...
        refused = accepted = True
        if EXPECTED[kind][0] != "none":
            b.send(b"XG%d\n" % self.start)
            b.step(40)
            refused = not np.any(np.asarray(b.log["u"][k_end:]) != 0)
            self.clear(b)
            b.send(b"RESET\n")
            b.step(10)
            b.send(b"XG%d\n" % self.start)
            k_after = b.t
            b.step(60)
            accepted = b.code() == "none" and bool(np.any(np.asarray(b.log["u"][k_after:]) != 0))
        else:
            b.step(0)
        u = np.asarray(b.log["u"][:k_end])
        true = np.asarray(b.log["true"][:k_end], dtype=float)
        nz = np.flatnonzero(u[k_able:] != 0)
        k_zero = k_able if not len(nz) else k_able + int(nz[-1]) + 1
        zero_ms = None if k_zero >= k_end else (k_zero - k_able) * T * 1000
        if EXPECTED[kind][0] == "none":
            zero_ms, k_det = None, None
            arrived = abs(true[-1] - self.target) <= 2
            ok_state = self._service_clean(b)
            if not arrived:
                notes.append("the move did not arrive")
            if not ok_state:
                notes.append("service state changed")
            passed = ok_code and arrived and ok_state
            exc = 0.0
        else:
            exc = float(np.max(np.abs(true[k_inj:] - true[k_inj])))
            in_time = zero_ms is not None and zero_ms <= DRIVE_ZERO_MS
            if not in_time:
                notes.append(f"drive not 0 within {DRIVE_ZERO_MS:g} ms")
            if not refused:
                notes.append("a command moved the antenna before the reset")
            if not accepted:
                notes.append("no normal command after the reset")
            passed = ok_code and in_time and refused and accepted
        past = float(max(0.0, true.max() - fl.limit_hi, fl.limit_lo - true.min()))
        lock = float(self.fp.lock_counts - true.max())
        passed = passed and past <= LIMIT_OVER_COUNTS and lock >= LOCK_MARGIN_COUNTS
        if not ok_code:
            notes.append(f"code {code}, expected {' or '.join(EXPECTED[kind])}")
        self._done(b)
        return FaultRun(
            fault=kind,
            at_s=(k_inj - k_move) * T,
            detect_ms=None if k_det is None else (k_det - k_inj) * T * 1000,
            drive_zero_ms=zero_ms,
            excursion_counts=exc,
            past_limit_counts=past,
            lock_margin_counts=lock,
            code=code,
            passed=bool(passed),
            detectable_ms=(k_able - k_inj) * T * 1000,
            notes=notes,
        )

    def _service_clean(self, b: Bench) -> bool:
        """Nothing the stray lines could set is set: P control, telemetry, the service mode."""
        nm = avr_tools()["avr-nm"]
        elf = self.build.elf
        kp = int.from_bytes(b.mcu.peek(_symbol(elf, "kp_x100", nm), 4), "little", signed=True)
        tel = b.mcu.peek(_symbol(elf, "telemetry_on", nm), 1)[0]
        svc = b.mcu.peek(_symbol(elf, "service_on", nm), 1)[0]
        out = b.mcu.uart_read()
        return kp == 0 and tel == 0 and svc == 0 and b"\xa5\x5a" not in out

    # --- fault-free runs --------------------------------------------------------------------
    def no_fault(self, noise: int = 3) -> tuple[int, int]:
        """Moves up and down, near both limits, with noise, a load and strong wind, and on the
        slow identified actuator (correction 1, `firmware run`'s plant): (moves, false
        trips)."""
        from ..plant.disturbances import Disturbances

        fl = self.fl
        lo, hi = fl.limit_lo + 60, fl.limit_hi - 60
        load = Disturbances(load_kg=14.0, wind_m_s=15.0)
        slow = fl.loop.effects.replace(correction=1.0, stall_stop_s=None)
        moves = [(self.start, self.target, None, None), (self.target, self.start, None, None),
                 (self.target, hi, load, None),
                 (self.start, lo, Disturbances(load_kg=14.0, wind_m_s=-15.0), None),
                 (hi, lo, load, slow)]  # fmt: skip
        trips = 0
        for i, (a, z, dist, fx) in enumerate(moves):
            b = Bench(self.build.elf, fl, self.profile, a, disturbances=dist, seed=i + 1,
                      effects=fx)  # fmt: skip
            b.noise = noise
            b.step(10)
            b.send(b"XG%d\n" % z)
            b.step(round((abs(z - a) / 300.0 + 3.0) / self.T))
            trips += int(np.any((np.asarray(b.log["flags"]) & FLAG_FAULT) != 0))
            self._done(b)
        return len(moves), trips

    def rest(self, seconds: float, noise: int = 3) -> dict:
        """At rest with +-noise counts on the reading: the drive and its reversals."""
        b = self.bench(seed=99)
        b.noise = noise
        b.step(round(REST_SETTLE_S / self.T))  # the hold settles and the gate parks
        k0 = b.t
        b.step(round(seconds / self.T))
        u = np.asarray(b.log["u"][k0:])
        s = np.sign(u[u != 0])
        out = {
            "seconds": seconds,
            "noise_counts": noise,
            "drive_nonzero_periods": int(np.count_nonzero(u)),
            "reversals": int(np.count_nonzero(np.diff(s) != 0)) if len(s) > 1 else 0,
            "max_abs_u_bits": int(np.max(np.abs(u))) if len(u) else 0,
            "false_trips": int(np.any((np.asarray(b.log["flags"][k0:]) & FLAG_FAULT) != 0)),
        }
        self._done(b)
        return out


def run_faults(profile: Profile, out_dir: str | Path, *, kinds=None, fractions=FRACTIONS,
               rest_s: float = 60.0, profile_source: str = "built-in", progress=None,
               start: int = 2000, target: int = 3000, fault_free: bool = True,
               ) -> FaultReport:  # fmt: skip
    """The fault-injection suite (``kinds``: a subset of :data:`EXPECTED`)."""
    kinds = list(EXPECTED) if kinds is None else list(kinds)
    bad = [k for k in kinds if k not in EXPECTED]
    if bad:
        raise ConfigError(f"unknown fault {bad[0]!r}; one of: {', '.join(EXPECTED)}")
    if not (np.isfinite(rest_s) and 0 <= rest_s <= 600):
        raise ConfigError(f"--rest must be within 0..600 s, got {rest_s:g}")
    s = Suite(profile, out_dir, profile_source=profile_source, start=start, target=target)
    plan = [(k, f) for k in kinds for f in (fractions[1:2] if k in ONCE else fractions)]
    runs = []
    for i, (kind, frac) in enumerate(plan):
        if progress:
            progress("injected faults", i, len(plan))
        runs.append(s.run(kind, frac))
    if progress:
        progress("injected faults", len(plan), len(plan))
    moves, trips = s.no_fault() if fault_free else (0, 0)
    rest = s.rest(rest_s) if rest_s > 0 else {}
    if rest:
        trips += rest["false_trips"]
    return FaultReport(
        faults=runs, no_fault_moves=moves, false_trips=trips, rest=rest,
        isr_cycles_max=int(s.isr_max), cpu_load_pct=100.0 * s.isr_max / s.fl.cycles_per_period,
        move={"start_bits": s.start, "target_bits": s.target, "duration_s": round(s.move_s, 2)},
    )  # fmt: skip


__all__ = ["CODE_OF", "EXPECTED", "FaultReport", "FaultRun", "run_faults"]
