"""``vsatctl experiment``: the identification procedures of the thesis (chapter 3) run on the
controller through its serial protocol, logged from its telemetry.

* openloop: from a start low in the operating range (high for a negative PWM), open-loop PWM
  steps at the given amplitudes (``XP``), each ended by the firmware's safe stop before the
  operating limit or after ``step_s``; ``vsatctl.ident.identify_openloop`` on the logs.
* deadzone: P control (``XK``) steps up and down until the actuator stalls; the stall's
  control input is the dead zone (``vsatctl.ident.identify_deadzone``).
* impulse: one short open-loop PWM pulse from rest, logged (the response of the actuator to
  an impulse of drive); identified as an open-loop step over the pulse.

Between runs the antenna returns to the start with the profile's own loop (``XK0``, ``XG``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, DataError
from .params import FirmwareLoop
from .telemetry import LinkError, Recording, SerialLink, frames_to_recording
from .wire import FLAGS, wire_params

RENEW_S = 2.0  # an open-loop drive (XP) is renewed this often (the firmware's timeout: 10 s)
IDX = {"period": 0, "target": 1, "counts": 3, "u_applied": 7, "flags": 8}


@dataclass
class ExperimentResult:
    kind: str
    logs: list[str]
    identified: dict
    updates: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "logs": self.logs, **self.identified}


class Session:
    """Telemetry on for the whole experiment; every step is measured on the firmware's own
    period counter, so the emulator's speed does not matter."""

    def __init__(self, link: SerialLink, fl: FirmwareLoop, timeout_s: float = 120.0):
        self.link, self.fl = link, fl
        self.rate = fl.rate_hz
        self.timeout_periods = int(timeout_s * self.rate)
        link.telemetry(True)
        self.last = self._next_frames(wait_s=10.0)[-1]  # the first frame: a start-up allowance

    def _next_frames(self, wait_s: float = 3.0) -> list[tuple]:
        import time

        t0 = time.monotonic()
        while True:
            new = self.link.poll()
            if new:
                return new
            if time.monotonic() - t0 > wait_s:
                raise LinkError(
                    f"--port {self.link.port}: no telemetry (is the vsatctl firmware on it?)"
                )

    def frames(self, until, max_s: float, renew: str | None = None) -> list[tuple]:
        """Frames until ``until(frames)`` is true or ``max_s`` of firmware time; ``renew``: a
        command sent again every :data:`RENEW_S` of it (an open-loop drive's renewal)."""
        out: list[tuple] = []
        n_max = int(round(max_s * self.rate))
        every = max(1, round(RENEW_S * self.rate))
        while len(out) < n_max:
            new = self._next_frames()
            before = len(out)
            out.extend(new)
            self.last = out[-1]
            if until(out):
                break
            if renew is not None and before // every != len(out) // every:
                self.link.send(renew)  # not once the run has ended (a safe stop stays one)
        return out

    def position(self) -> int:
        return int(self.last[IDX["counts"]])

    def wait(self, s: float) -> list[tuple]:
        return self.frames(lambda f: False, s)

    def move_to(self, counts: int, kp_x100: int = 0, tol: int = 50, hold_s: float = 0.5):
        """Closed-loop move; returns once the antenna has rested ``hold_s`` within ``tol`` of
        the target (the profile's loop may stop a few counts short: dead zone, stall stop)."""
        self.link.send(f"XK{kp_x100}")
        self.link.send(f"XG{int(counts)}")
        need = max(1, int(hold_s * self.rate))

        def settled(fr):
            if len(fr) < need + 5:
                return False
            pos = np.array([f[IDX["counts"]] for f in fr[-need:]])
            return bool(np.ptp(pos) <= 1 and np.all(np.abs(pos - counts) <= tol))

        fr = self.frames(settled, self.timeout_periods / self.rate)
        if not settled(fr):
            raise DataError(
                f"the antenna did not come to rest at {counts} counts within "
                f"{self.timeout_periods / self.rate:g} s (at {self.position()})"
            )

    def stalled(self, hold_s: float):
        need = max(2, int(hold_s * self.rate))

        def f(fr):
            if len(fr) < need + 20:
                return False
            pos = [x[IDX["counts"]] for x in fr[-need:]]
            return max(pos) - min(pos) <= 1

        return f

    def recording(self, frames: list[tuple]) -> Recording:
        return frames_to_recording(frames, self.rate, self.link.decoder.bad_crc)

    def close(self) -> None:
        self.link.send("XP0")
        self.link.send("XK0")
        self.link.send("SE")


def _safe_stopped(frames) -> bool:
    """The firmware's open-loop safe stop (a few periods after the step began)."""
    return len(frames) > 5 and bool(frames[-1][IDX["flags"]] & FLAGS["safe_stop"])


def _start_for(fl: FirmwareLoop, amp: float, frac: float = 0.1) -> int:
    w = wire_params(fl)
    span = w.open_loop_hi - w.open_loop_lo
    return int(w.open_loop_lo + frac * span) if amp > 0 else int(w.open_loop_hi - frac * span)


def _check_pwm(fl: FirmwareLoop, amps) -> list[int]:
    out = []
    for a in amps:
        if a != int(a) or a == 0 or abs(a) > fl.u_max:
            raise ConfigError(
                f"--pwm amplitudes must be whole, non-zero and within ±{fl.u_max} bits, got {a:g}"
            )
        out.append(int(a))
    return out


def _record_runs(link: SerialLink, fl: FirmwareLoop, out_dir: Path, prefix: str, runs):
    """One session for the ``(name, frames)`` that ``runs(session)`` yields: each run's frames
    written to ``out_dir/{prefix}_{name}.csv`` as it ends; the session closed at the end."""
    s = Session(link, fl)
    paths = []
    try:
        for name, fr in runs(s):
            p = out_dir / f"{prefix}_{name}.csv"
            s.recording(fr).write_csv(p)
            paths.append(p)
    finally:
        s.close()
    return paths


def run_openloop(
    link: SerialLink, fl: FirmwareLoop, amps, out_dir: Path, *, pre_s=0.5, step_s=3.0
) -> list[Path]:
    """Open-loop PWM steps; one CSV per amplitude in ``out_dir``."""
    amps = _check_pwm(fl, amps)
    if not (0 < step_s <= 60):
        raise ConfigError(f"--step-duration must be within 0..60 s, got {step_s:g}")

    def steps(s):
        for a in amps:
            s.move_to(_start_for(fl, a))
            link.send("XP0")  # motor off: the step starts from rest with u = 0
            s.wait(0.1)
            fr = s.wait(pre_s)
            link.send(f"XP{a}")
            fr += s.frames(_safe_stopped, step_s + 0.05, renew=f"XP{a}")
            link.send("XP0")
            fr += s.wait(0.2)
            link.send("SE")
            yield a, fr

    return _record_runs(link, fl, out_dir, "openloop", steps)


def run_impulse(
    link: SerialLink, fl: FirmwareLoop, amp: int, width_s: float, out_dir: Path, *, after_s=2.0
) -> list[Path]:
    """One open-loop PWM pulse of ``width_s`` from rest, logged ``after_s`` beyond it."""
    (amp,) = _check_pwm(fl, [amp])
    if not (0 < width_s <= 10):
        raise ConfigError(f"--width must be within 0..10 s, got {width_s:g}")

    def pulse(s):
        s.move_to(_start_for(fl, amp, 0.3))
        link.send("XP0")
        s.wait(0.1)
        fr = s.wait(0.5)
        link.send(f"XP{amp}")
        fr += s.frames(lambda f: False, width_s, renew=f"XP{amp}")
        link.send("XP0")
        fr += s.wait(after_s)
        link.send("SE")
        yield amp, fr

    return _record_runs(link, fl, out_dir, "impulse", pulse)


def run_deadzone(
    link: SerialLink,
    fl: FirmwareLoop,
    kp: float,
    step_bits: int,
    out_dir: Path,
    *,
    hold_s: float = 2.0,
    max_s: float = 30.0,
) -> list[Path]:
    """P-control steps up and down from the middle of the range until they stall."""
    kp_x100 = round(kp * 100)
    if not (0 < kp_x100 <= 10_000) or abs(kp * 100 - kp_x100) > 1e-9:
        raise ConfigError(f"--kp must be within 0.01..100 in steps of 0.01, got {kp:g}")
    mid = (fl.limit_lo + fl.limit_hi) // 2
    if not (1 <= step_bits <= (fl.limit_hi - fl.limit_lo) // 3):
        raise ConfigError(
            f"--step must be within 1..{(fl.limit_hi - fl.limit_lo) // 3} BITS, got {step_bits}"
        )

    def steps(s):
        for name, start, target in (
            ("up", mid - step_bits // 2, mid + step_bits // 2),
            ("down", mid + step_bits // 2, mid - step_bits // 2),
        ):
            s.move_to(start)
            fr = s.wait(0.3)
            link.send(f"XK{kp_x100}")
            link.send(f"XG{target}")
            fr += s.frames(s.stalled(hold_s), max_s)
            link.send("XK0")
            yield name, fr

    return _record_runs(link, fl, out_dir, "deadzone", steps)


# --- identification of the logs (vsatctl.ident's public functions) -------------------------
def identify_openloop_logs(paths, profile, method: str = "lsq", *, deadzone=None):
    """c, a of the actuator model from open-loop step logs.  With ``deadzone`` = (up, down)
    [bits] the steps' drive is the PWM beyond the dead zone (Amp - up, or Amp - down for a
    negative step): the model c a / (s (s + a)) then sees the input that moves the actuator.
    Without it (the thesis's Table 3-3), c absorbs the dead zone: c (1 - dead zone / Amp)."""
    import dataclasses

    from ..ident import identify_openloop, read_log, step_from_log

    steps = []
    for p in paths:
        st = step_from_log(
            read_log(p, ["position_bits"], optional=["u_bits"], purpose="open-loop identification")
        )
        if deadzone is not None:
            dz = deadzone[0] if st.amp_bits > 0 else deadzone[1]
            if abs(dz) >= abs(st.amp_bits):
                raise ConfigError(
                    f"{p}: the step of {st.amp_bits:g} bits is inside the dead zone {dz:g}"
                )
            st = dataclasses.replace(st, amp_bits=st.amp_bits - dz)
        steps.append(st)
    return identify_openloop(steps, profile, method=method)


def identify_deadzone_logs(paths, hold_s: float = 1.0):
    from ..ident import identify_deadzone, read_log, stall_estimate

    runs = []
    for p in paths:
        log = read_log(
            p,
            ["position_bits"],
            optional=["u_bits", "target_bits", "error_bits"],
            purpose="dead-zone identification",
        )
        runs.append(stall_estimate(log, hold_s=hold_s))
    return identify_deadzone(runs)
