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
ADDR_TCCR3B = 0x8A  # ATmega64 (and simavr's atmega128): Timer3's clock select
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
STRAY = (b"XK1\n", b"XT1\n", b"XP200\n", b"XK99999\n", b"XS1234\n", b"XS2625\n", b"XP-255\n",
         b"XS 2626\n", b"X\x00K1\n", b"xk1\n", b"XK1 XT1\n", b"\xa5\x5aXT1\n")  # fmt: skip


@dataclass
class FaultRun:
    fault: str
    at_s: float  # injection, from the move's start
    detect_ms: float | None  # the firmware latched a fault, after the injection
    drive_zero_ms: float | None  # the pins drive 0 for good, after the fault was detectable
    excursion_counts: float  # travel of the antenna after the fault became detectable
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
        return all(r.passed for r in self.faults) and self.false_trips == 0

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
                 seed: int = 0):  # fmt: skip
        from ..plant.disturbances import Disturbances

        self.fl, self.profile = fl, profile
        self.mcu = EmulatedController(elf, fl)
        nm = avr_tools()["avr-nm"]
        self.addr_tel = _symbol(elf, "telemetry", nm)
        self.addr_faults = _symbol(elf, "faults", nm)
        sc = pil_scenario(fl, start, start, 1.0, stall=False)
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
