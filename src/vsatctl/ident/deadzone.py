"""Static-friction dead zone from closed-loop uncompensated step logs (SPEC 9, thesis 3.2.3).

Method (thesis Fig. 3.12): under P control (no integral action) a step stalls short of target.
The actuator stops where the control input Kp e can no longer overcome static friction, so
the control input **at the moment motion stops**, held while the actuator stays stalled, is the
dead-zone limit in that direction: positive for an upward (extending) step, negative for a
downward one.

* The stall is the final stretch of the log over which the measured position (through a
  9-sample running median, against noise spikes) stays within ``tol_bits`` of its final
  value for at least ``hold_s`` (default 1 s; a creeping actuator,
  one BIT per fraction of a second, is not stalled).
* The stalled control input is the median of the logged ``u_bits`` over that stretch (up to
  its last non-zero value, so that a firmware "stall stop" switching the output off later
  does not count), or, when u
  was not logged, Kp times the final error (``target_bits`` column or ``--target`` minus the
  position, or an ``error_bits`` column).
* Resolution: the integer PWM and the 1-BIT potentiometer make the estimate a bound within
  about max(1, Kp) bits of the breakaway value.  Several logs per direction are averaged.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

from ..errors import ConfigError, DataError
from .io import LogData


@dataclass(frozen=True)
class StallEstimate:
    """The stall of one closed-loop step."""

    source: str
    direction: str  # "up" or "down"
    u_stall_bits: float
    error_final_bits: float
    stall_from_s: float
    stall_hold_s: float
    resolution_bits: float
    from_column: str  # "u_bits" or "kp*error"

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class DeadzoneResult:
    """Dead zone in control-input bits: ``up_bits`` >= 0, ``down_bits`` <= 0 (NaN: no log in
    that direction)."""

    up_bits: float
    down_bits: float
    runs: tuple[StallEstimate, ...]

    def to_dict(self) -> dict:
        return {**asdict(self), "runs": [r.to_dict() for r in self.runs]}

    def profile_updates(self) -> dict[str, dict[str, float]]:
        out = {}
        if np.isfinite(self.up_bits):
            out["deadzone_up_bits"] = self.up_bits
        if np.isfinite(self.down_bits):
            out["deadzone_down_bits"] = self.down_bits
        return {"friction": out}

    def __repr__(self) -> str:
        return f"<DeadzoneResult up={self.up_bits:g} bits down={self.down_bits:g} bits>"


def _tail_noise(x: np.ndarray) -> float:
    """Noise of a (mostly stalled) stretch: RMS first difference / sqrt 2.  Not the MAD, which
    is 0 for integer readings that repeat more often than not."""
    d = np.diff(x)
    return float(np.sqrt(np.mean(d**2) / 2.0)) if d.size else 0.0


def stall_estimate(
    log: LogData,
    *,
    position_col: str = "position_bits",
    u_col: str = "u_bits",
    target_col: str = "target_bits",
    error_col: str = "error_bits",
    kp: float | None = None,
    target_bits: float | None = None,
    hold_s: float = 1.0,
    tol_bits: float | None = None,
) -> StallEstimate:
    """Find the stall of one uncompensated closed-loop step and its control input.

    Parameters
    ----------
    log : LogData
        Needs ``position_col``; ``u_col`` if logged, else ``kp`` and a target (``target_col``,
        ``target_bits``) or ``error_col``.
    hold_s : float
        Shortest stall admitted [s].
    tol_bits : float, optional
        Position band of a stall [BITS]; default 1 BIT plus three times the noise (estimated
        from the last quarter of the log).

    Raises
    ------
    DataError
        The actuator never moved, never stalled for ``hold_s``, or reached the target (no
        dead zone to see); or neither u nor (Kp and a target) are available.
    """
    src = log.source
    t = log.time_s
    y = log[position_col]
    if tol_bits is None:
        tail = y[-max(4, len(y) // 4) :]
        tol_bits = 1.0 + 3.0 * _tail_noise(tail)
    final = float(np.median(y[-max(3, min(len(y) // 10, 20)) :]))
    # a 9-sample running median keeps single noise spikes from breaking the stall
    smooth = signal.medfilt(y, 9) if len(y) >= 9 else y
    inside = np.abs(smooth - final) <= tol_bits
    inside[-4:] = inside[-5] if len(y) > 9 else inside[-4:]  # medfilt's zero-padded edge
    if inside[-1]:
        k = len(y) - 1
        while k > 0 and inside[k - 1]:
            k -= 1
    else:
        k = len(y) - 1
    held = float(t[-1] - t[k])
    if held < hold_s:
        raise DataError(
            f"{src}: the position does not stay within {tol_bits:.3g} BITS for {hold_s:g} s at "
            f"the end of the log (only {held:.3g} s from line {log.line(k)}): the actuator has "
            "not stalled; log longer, or lower --hold"
        )
    start = float(np.median(y[: max(1, min(5, k))]))
    if abs(final - start) <= tol_bits:
        raise DataError(
            f"{src}: the actuator never moved (position stays at {final:.6g} BITS): the step "
            "is inside the dead zone or the log holds no step"
        )
    if log.has(error_col):
        e_final = float(np.median(log[error_col][k:]))
    elif log.has(target_col):
        e_final = float(np.median(log[target_col][k:] - y[k:]))
    elif target_bits is not None:
        e_final = float(target_bits - final)
    else:
        e_final = float("nan")
    if np.isfinite(e_final) and abs(e_final) < 0.5:
        raise DataError(
            f"{src}: the loop reached its target (final error {e_final:g} BITS), so the log "
            "shows no dead zone (use an uncompensated P-control step)"
        )
    u_stall, how, direction, res = _stall_input(
        log, y, k, final > start, u_col=u_col, target_col=target_col, error_col=error_col,
        kp=kp, target_bits=target_bits,
    )  # fmt: skip
    if u_stall == 0:
        raise DataError(
            f"{src}: the control input at the stall is 0: the loop reached its target, so the "
            "log shows no dead zone (use an uncompensated P-control step)"
        )
    if (direction == "up") != (u_stall > 0):
        raise DataError(
            f"{src}: the stalled control input {u_stall:g} bits has the opposite sign of the "
            f"step ({direction}): overshoot past the dead zone; use a smaller Kp"
        )
    return StallEstimate(
        source=src,
        direction=direction,
        u_stall_bits=u_stall,
        error_final_bits=e_final,
        stall_from_s=float(t[k]),
        stall_hold_s=held,
        resolution_bits=res,
        from_column=how,
    )


def _stall_input(log, y, k, moved_up, *, u_col, target_col, error_col, kp, target_bits):
    """The control input during the stall from sample ``k`` on: (u_stall [bits], how it was
    found, the step's direction, the resolution of u [bits]); the logged u, else Kp e."""
    src = log.source
    if log.has(u_col):
        u = log[u_col]
        us = u[k:]
        nz = np.nonzero(us)[0]
        # up to the last non-zero value: a later "stall stop" zeroing u is not the stall
        u_stall = float(np.median(us[: nz[-1] + 1])) if nz.size else 0.0
        how = u_col
        moving_u = u[: max(k, 1)]
        drive = float(moving_u[np.argmax(np.abs(moving_u))])  # the step's own sign, not noise
        direction = "up" if drive > 0 else "down"
        res = 1.0 if kp is None else max(1.0, abs(kp))
    else:
        if kp is None:
            raise DataError(
                f"{src}: no {u_col!r} column; give --kp (and the target) to compute u = Kp e"
            )
        if log.has(error_col):
            e = log[error_col]
        elif log.has(target_col) or target_bits is not None:
            tgt = log[target_col] if log.has(target_col) else np.full(len(y), float(target_bits))
            e = tgt - y
        else:
            raise DataError(
                f"{src}: no {u_col!r}, {target_col!r} or {error_col!r} column; give --target"
            )
        u_stall, how = float(kp * np.median(e[k:])), "kp*error"
        direction = "up" if moved_up else "down"
        res = max(1.0, abs(kp))
    return u_stall, how, direction, res


def identify_deadzone(estimates: Sequence[StallEstimate]) -> DeadzoneResult:
    """Average the stalls of each direction into the dead zone (up >= 0, down <= 0).

    Parameters
    ----------
    estimates : sequence of StallEstimate
        The stall of each closed-loop step (:func:`stall_estimate`), moving "up" or "down":
        the control input at which the actuator stalled [PWM bits].

    Returns
    -------
    DeadzoneResult
        ``up_bits`` (mean of the up stalls, >= 0) and ``down_bits`` (mean of the down stalls,
        <= 0) [PWM bits], NaN for a direction without a log, and the ``runs``;
        ``profile_updates()`` gives the ``[friction]`` fields to write.

    Raises
    ------
    ConfigError
        No estimate.
    """
    if not estimates:
        raise ConfigError("identify_deadzone needs at least one stall estimate")
    up = [e.u_stall_bits for e in estimates if e.direction == "up"]
    down = [e.u_stall_bits for e in estimates if e.direction == "down"]
    return DeadzoneResult(
        up_bits=float(np.mean(up)) if up else float("nan"),
        down_bits=float(np.mean(down)) if down else float("nan"),
        runs=tuple(estimates),
    )
