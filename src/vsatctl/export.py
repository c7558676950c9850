"""Export for the tools engineers already use: MATLAB ``.mat`` files (scipy.io.savemat) of time
series and tables, and an analysed loop's transfer functions as python-control or MATLAB code.

Coefficients are written with ``repr`` (17 significant digits), so the exported code rebuilds
exactly the transfer functions vsatctl analysed.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError

EXPORT_FORMATS = ("python-control", "matlab")


# --- .mat --------------------------------------------------------------------------------------
def _mat_name(key: str) -> str:
    """A MATLAB variable / field name: letters, digits and _, starting with a letter."""
    name = re.sub(r"\W", "_", str(key))
    if not name or not name[0].isalpha():
        name = "v_" + name
    return name[:63]


def _mat_value(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {_mat_name(k): _mat_value(x) for k, x in v.items()}
    if v is None:
        return np.array([])  # MATLAB []
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, str):
        return v
    if isinstance(v, int | float | np.integer | np.floating):
        return float(v)  # NaN stays NaN: MATLAB's "not reached"
    if isinstance(v, list | tuple):
        if all(isinstance(x, str) for x in v):
            return np.array(v, dtype=object)
        if all(isinstance(x, int | float | np.integer | np.floating) for x in v):
            return np.asarray(v, dtype=float)
        return np.array([_mat_value(x) for x in v], dtype=object)
    if isinstance(v, np.ndarray):
        return v
    if hasattr(v, "to_dict"):
        return _mat_value(v.to_dict())
    return str(v)


def write_mat(path: str | Path, data: Mapping[str, Any]) -> Path:
    """Write ``data`` (name -> array, number, string or nested mapping = struct) to a MATLAB
    v5 .mat file; ``load(path)`` in MATLAB/Octave gives one variable per key."""
    from .fileio import savemat_atomic

    path = Path(path)
    if path.suffix.lower() != ".mat":
        raise ConfigError(f"--mat {path}: the file name must end in .mat")
    savemat_atomic(path, {_mat_name(k): _mat_value(v) for k, v in data.items()}, oned_as="column")
    return path


def sim_result_mat(result) -> dict[str, Any]:
    """A SimResult as .mat variables: every series (a column each) and a ``metrics`` struct."""
    out: dict[str, Any] = {k: np.asarray(v, dtype=float) for k, v in result.series().items()}
    out["metrics"] = result.metrics.to_dict()
    out["scenario"] = {"label": result.scenario.label or "", **_scenario_fields(result)}
    return out


def _scenario_fields(result) -> dict[str, Any]:
    s = result.scenario
    return {
        "start_bits": float(s.start_bits),
        "target_bits": float(s.target_bits),
        "plant": str(s.plant),
        "profile": result.profile_name,
    }


# --- transfer functions as code ----------------------------------------------------------------
def _coeffs(sys) -> tuple[list[float], list[float]]:
    from .analysis.lti import tf_coefficients

    num, den = tf_coefficients(sys)
    return [float(x) for x in np.real(num)], [float(x) for x in np.real(den)]


def _num(x: float) -> str:
    if not math.isfinite(x):
        raise ConfigError(f"cannot export a non-finite coefficient ({x})")
    return repr(float(x))


def _loop_systems(analysis) -> list[tuple[str, str, Any]]:
    """(name, description, transfer function) of the analysed loop, continuous then discrete."""
    a = analysis
    out = [
        ("G", f"plant: {a.plant.label}", a.plant.tf),
        ("C", f"controller: {a.controller.label}", a.controller.tf),
        ("L", "open loop C G", a.open_loop),
        ("T", "closed loop C G / (1 + C G)", a.closed_loop),
    ]
    if a.delay is not None:
        out.append(
            ("T_delay", f"closed loop with a Pade-{a.delay.pade_order} delay", a.delay.closed_loop)
        )
    if a.discrete is not None:
        z = a.discrete
        how = f"{z.spec.plant_method} plant, {z.spec.controller_method} controller"
        out += [
            ("Gz", f"discrete plant ({how})", z.plant_tf),
            ("Cz", "discrete controller", z.controller_tf),
            ("Lz", "discrete open loop", z.open_loop),
            ("Tz", "discrete closed loop", z.closed_loop),
        ]
    return out


def loop_code(analysis, fmt: str) -> str:
    """The loop's transfer functions as a python-control script or a MATLAB script."""
    if fmt not in EXPORT_FORMATS:
        raise ConfigError(f"--export must be one of {', '.join(EXPORT_FORMATS)}; got {fmt!r}")
    systems = _loop_systems(analysis)
    head = f"vsatctl analyze: {analysis.controller.label} on {analysis.plant.label}"
    if fmt == "python-control":
        lines = [f"# {head}", "import control as ct", ""]
        for name, what, sys in systems:
            num, den = _coeffs(sys)
            dt = "" if sys.dt in (None, 0) else f", {_num(sys.dt)}"
            lines.append(f"# {what}")
            lines.append(
                f"{name} = ct.tf([{', '.join(map(_num, num))}], "
                f"[{', '.join(map(_num, den))}]{dt}, name={name!r})"
            )
        return "\n".join(lines) + "\n"
    lines = [f"% {head}"]
    for name, what, sys in systems:
        num, den = _coeffs(sys)
        dt = "" if sys.dt in (None, 0) else f", {_num(sys.dt)}"
        lines.append(f"% {what}")
        n, d = " ".join(map(_num, num)), " ".join(map(_num, den))
        lines.append(f"{name} = tf([{n}], [{d}]{dt});")
    return "\n".join(lines) + "\n"


def mat_data(data: Any) -> dict[str, Any]:
    """The .mat variables of a command's result: a SimResult (its series and metrics), a list of
    SimResults (``runs``, one struct each), a Monte-Carlo result (the per-scenario ``values``
    and its summary), anything with ``to_dict()``, or a mapping as it is."""
    if isinstance(data, list | tuple):
        if len(data) == 1:
            return mat_data(data[0])
        return {"runs": np.array([mat_data(r) for r in data], dtype=object)}
    if hasattr(data, "series") and hasattr(data, "metrics"):
        return sim_result_mat(data)
    if hasattr(data, "values") and hasattr(data, "to_dict") and isinstance(data.values, dict):
        return {**data.to_dict(), "values": {k: np.asarray(v) for k, v in data.values.items()}}
    if hasattr(data, "to_dict"):
        return data.to_dict()
    return dict(data)
