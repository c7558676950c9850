"""Write the example logs of docs/tutorial-own-antenna.md (synthetic, reproducible).

    python examples/logs/make_logs.py [OUT_DIR]      # default: this folder

They stand for the bench logs of an antenna that is *not* the SF1200: its actuator is slower
(c = 1.35 BITS/(bit s), a = 17 1/s), its dead zone wider (+36 / -18 bits), its feedhorn
stiffer and less damped than the built-in profile says (14 rad/s, zeta 0.02). The generators
are vsatctl.ident.synthetic's (noise, integer ADC readings, a 10-ms logging period), so
`vsatctl identify` should find these values again. A real controller's telemetry, recorded with
`vsatctl record`, has the same CSV format.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from vsatctl.ident import synthetic, write_log
from vsatctl.ident.io import LogData

#: the "true" antenna behind the logs (the tutorial identifies these)
C, A_PER_S = 1.35, 17.0  # actuator model c a / (s (s + a)) [BITS/(bit s)], [1/s]
DEADZONE_UP, DEADZONE_DOWN = 36.0, -18.0  # [bits]
WD_RAD_S, ZETA = 14.0, 0.02  # feedhorn mode


def _rounded(log: LogData, digits: int = 4) -> LogData:
    """Fewer digits in the file: time to the millisecond, signals to ``digits`` decimals."""
    cols = {k: np.round(v, digits) for k, v in log.columns.items()}
    return LogData(log.source, np.round(log.time_s, 3), cols)


def main(out_dir: str | None = None) -> None:
    out = Path(out_dir) if out_dir else Path(__file__).resolve().parent
    logs = {}
    for pwm, y0 in ((150, 2600.0), (200, 3150.0)):
        logs[f"step_{pwm}.csv"] = synthetic.openloop_step_log(
            c=C, a_per_s=A_PER_S, pwm_bits=pwm, y0_bits=y0, noise_bits=0.5, seed=pwm
        )
    logs["impulse.csv"] = synthetic.free_vibration_log(
        wd_rad_s=WD_RAD_S, zeta=ZETA, noise=0.02, duration_s=6.0, seed=3
    )
    for name, step in (("stall_up.csv", 100.0), ("stall_down.csv", -100.0)):
        logs[name] = synthetic.p_control_step_log(
            step_bits=step, c=C, a_per_s=A_PER_S, deadzone_up_bits=DEADZONE_UP,
            deadzone_down_bits=DEADZONE_DOWN, duration_s=4.0, seed=int(step > 0),
        )
    logs["tracking.csv"] = synthetic.multitone_log(
        freqs_hz=(0.5, 1.5, 11.0, 24.0), amplitudes=(30.0, 20.0, 8.0, 6.0), noise=1.0,
        duration_s=4.0, seed=5, column="error_bits",
    )
    for name, log in logs.items():
        path = write_log(out / name, _rounded(log))
        print(f"wrote {path} ({len(log)} rows, {path.stat().st_size} bytes)")


if __name__ == "__main__":
    main(*sys.argv[1:2])
