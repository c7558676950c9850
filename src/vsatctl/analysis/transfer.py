"""Transfer functions as the loop analysis handles them (SPEC 8): coefficients, roots cleaned
of numerical noise, JSON form, text (polynomial and factored), and parsing a given
'NUM/DEN' with its range checks.  python-control holds the systems; this module only reads,
writes and checks them.
"""

from __future__ import annotations

import re
import warnings
from contextlib import contextmanager
from typing import Any

import numpy as np

from .._lazy import control
from ..errors import ConfigError

_MINREAL_TOL = 1e-6  # rad/s: exact pole-zero cancellations only (the lead's -20)


@contextmanager
def _quiet():
    """python-control/scipy warn about badly conditioned or unstable systems; the analysis
    reports those conditions itself."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def tf_coefficients(sys) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of a SISO transfer function, leading zeros trimmed, den[0] = 1."""
    num = _trim(np.atleast_1d(np.asarray(sys.num[0][0], dtype=float)))
    den = _trim(np.atleast_1d(np.asarray(sys.den[0][0], dtype=float)))
    return num / den[0], den / den[0]


def _trim(c: np.ndarray) -> np.ndarray:
    nz = np.flatnonzero(np.abs(c) > 0)
    return c[nz[0] :] if nz.size else np.zeros(1)


def _tf(num, den, dt=None):
    num, den = np.asarray(num, float), np.asarray(den, float)
    return (
        control.tf(num / den[0], den / den[0])
        if dt is None
        else control.tf(num / den[0], den / den[0], dt)
    )


def is_proper(sys) -> bool:
    num, den = tf_coefficients(sys)
    return len(num) <= len(den)


def _sorted_roots(r) -> np.ndarray:
    """Sorted roots with numerical noise removed: a repeated root, which root-finding splits
    by about eps^(1/m) (the notch's double pole at -20 comes out as -20 ± j2e-4), is replaced
    by its cluster's mean, and imaginary parts below 1e-6 of the magnitude are dropped."""
    r = np.asarray(r, dtype=complex).ravel()
    if r.size == 0:
        return r
    r = r.copy()
    done = np.zeros(r.size, dtype=bool)
    for i in range(r.size):
        if done[i]:
            continue
        near = np.flatnonzero(np.abs(r - r[i]) < 1e-4 * max(1.0, abs(r[i])))
        if near.size > 1:
            r[near] = r[near].mean()
        done[near] = True
    scale = np.maximum(1.0, np.abs(r))
    r = np.where(np.abs(r.imag) < 1e-6 * scale, r.real + 0j, r)
    return np.sort_complex(r)


def _pairs(values) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def tf_to_dict(sys) -> dict:
    num, den = tf_coefficients(sys)
    d: dict[str, Any] = {"num": num.tolist(), "den": den.tolist()}
    if sys.dt not in (None, 0):
        d["dt_s"] = float(sys.dt)
    return d


def format_number(x: float, digits: int = 4) -> str:
    if x == 0:
        return "0"
    return f"{x:.{digits}g}"


def format_poly(coeffs, var: str = "s", digits: int = 4) -> str:
    """'30 s^2 + 12.77 s + 7680' (coefficients high power first)."""
    c = np.asarray(coeffs, dtype=float)
    n = len(c) - 1
    terms: list[str] = []
    for i, a in enumerate(c):
        p = n - i
        if a == 0:
            continue
        mag = abs(a)
        coef = "" if (np.isclose(mag, 1.0) and p > 0) else format_number(mag, digits)
        mono = "" if p == 0 else (var if p == 1 else f"{var}^{p}")
        body = (coef + (" " if coef and mono else "") + mono) or "1"
        sign = "-" if a < 0 else "+"
        terms.append(
            f"- {body}"
            if (not terms and sign == "-")
            else (body if not terms else f"{sign} {body}")
        )
    return " ".join(terms) if terms else "0"


def format_tf(sys, digits: int = 4) -> str:
    """One line: '(30 s^2 + 12.77 s + 7680) / (s^4 + 20.43 s^3 + 265.4 s^2 + 5120 s)'."""
    num, den = tf_coefficients(sys)
    var = "s" if sys.dt in (None, 0) else "z"
    n, d = format_poly(num, var, digits), format_poly(den, var, digits)
    n = n if len(np.flatnonzero(num)) <= 1 else f"({n})"
    return f"{n} / ({d})"


def format_factored(sys, digits: int = 4) -> str:
    """Thesis style: '9000 / (s (s + 300))', complex pairs as (s^2 + 2 zeta wn s + wn^2)."""
    var = "s" if sys.dt in (None, 0) else "z"
    num, den = tf_coefficients(sys)
    k = num[0] if num.size else 0.0

    def factors(roots) -> str:
        # s^k first, then real roots, then complex pairs, each by increasing magnitude
        groups: list[tuple[int, float, str]] = []
        for r in _sorted_roots(roots):
            if r.imag < 0:
                continue
            if r.imag > 0:
                groups.append(
                    (2, abs(r), f"({format_poly([1.0, -2 * r.real, abs(r) ** 2], var, digits)})")
                )
            elif abs(r.real) < 1e-12:
                groups.append((0, 0.0, var))
            else:
                sign = "-" if r.real > 0 else "+"
                groups.append(
                    (1, abs(r.real), f"({var} {sign} {format_number(abs(r.real), digits)})")
                )
        groups.sort(key=lambda g: (g[0], g[1]))
        out: list[str] = []
        for g in groups:
            if out and out[-1][0] == g[2]:
                out[-1][1] += 1
            else:
                out.append([g[2], 1])
        return " ".join(f if n == 1 else f"{f}^{n}" for f, n in out)

    top = factors(np.roots(num)) if num.size > 1 else ""
    bottom = factors(np.roots(den)) if den.size > 1 else "1"
    top = f"{format_number(k, digits)} {top}".strip() if not np.isclose(k, 1.0) or not top else top
    if bottom == "1":
        return top
    single = bottom == var or (bottom.startswith("(") and bottom.count("(") == 1)
    return f"{top} / {bottom}" if single else f"{top} / ({bottom})"


def format_complex(z: complex, digits: int = 4) -> str:
    if abs(z.imag) == 0:
        return format_number(z.real, digits)
    return f"{format_number(z.real, digits)} ± j{format_number(abs(z.imag), digits)}"


# --- parsing -----------------------------------------------------------------------------------
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_tf(text: str, *, name: str = "--plant"):
    """Parse 'NUM/DEN' into a continuous transfer function.

    Coefficients are listed highest power first, comma- or space-separated, optionally in
    brackets: ``30/1,20,0`` and ``[30]/[1, 20, 0]`` are both 30/(s^2 + 20 s).  An improper
    transfer function (numerator of higher degree than the denominator) is rejected.
    """
    hint = "NUM/DEN with coefficients highest power first, e.g. '30/1,20,0' or '[30]/[1,20,0]'"
    if not isinstance(text, str) or text.count("/") != 1:
        raise ConfigError(f"{name} must be {hint}; got {text!r}")
    sides = []
    for part in text.split("/"):
        body = part.strip().strip("[]() ")
        tokens = [t for t in re.split(r"[,\s;]+", body) if t]
        if not tokens or not all(re.fullmatch(_NUM, t) for t in tokens):
            raise ConfigError(f"{name} must be {hint}; got {text!r}")
        vals = np.array([float(t) for t in tokens])
        if not np.all(np.isfinite(vals)):
            raise ConfigError(f"{name} coefficients must be finite; got {text!r}")
        mags = np.abs(vals[vals != 0])
        if mags.size and not (mags.max() <= 1e100 and mags.min() >= 1e-100):
            raise ConfigError(
                f"{name} coefficients must be within 1e-100..1e100 in magnitude (or 0); "
                f"got {text!r}"
            )
        sides.append(_trim(vals))
    num, den = sides
    if not np.any(num):
        raise ConfigError(f"{name}: the numerator is zero ({text!r})")
    if not np.any(den):
        raise ConfigError(f"{name}: the denominator is zero ({text!r})")
    if len(num) > len(den):
        raise ConfigError(
            f"{name}: improper transfer function (numerator degree {len(num) - 1} > denominator "
            f"degree {len(den) - 1}) in {text!r}; a physical plant is proper"
        )
    _check_tf_scale(name, num, den, text)
    return _tf(num, den)


#: Largest pole or zero magnitude and gain range of a given transfer function: the loop's
#: polynomials multiply the plant's, and beyond these they overflow double precision.
MAX_ROOT_RAD_S = 1e6
GAIN_RANGE = (1e-30, 1e30)


def _check_tf_scale(name: str, num, den, text: str) -> None:
    gain = abs(num[0] / den[0])
    if not GAIN_RANGE[0] <= gain <= GAIN_RANGE[1]:
        raise ConfigError(
            f"{name}: gain {gain:.3g} (leading numerator over leading denominator) is outside "
            f"{GAIN_RANGE[0]:g}..{GAIN_RANGE[1]:g}; got {text!r}"
        )
    for what, poly in (("zero", num), ("pole", den)):
        roots = np.roots(poly) if len(poly) > 1 else np.zeros(0)
        big = np.abs(roots) > MAX_ROOT_RAD_S
        if not np.all(np.isfinite(roots)) or np.any(big):
            bad = roots[big | ~np.isfinite(roots)][0]
            raise ConfigError(
                f"{name}: {what} at {abs(bad):.3g} rad/s is beyond {MAX_ROOT_RAD_S:g} rad/s; "
                f"got {text!r}"
            )


def _minreal(sys):
    """``sys`` with exact pole-zero cancellations removed (python-control's minreal)."""
    with _quiet():
        return control.minreal(sys, tol=_MINREAL_TOL, verbose=False)
