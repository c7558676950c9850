"""`vsatctl point`: look angles, skew and the elevation axis's commands for a GEO satellite."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich import box
from rich.table import Table

from ..errors import ConfigError
from ..kinematics import ElevationLinkage
from ..loop import resolve_loop
from ..pointing import (
    BaseAttitude,
    PointingSolution,
    check_site,
    load_catalog,
    parse_longitude_deg,
    slot_text,
    survey,
)
from ..pointing import point as point_at
from ..sim import Simulator
from ..sim.run.scenario import Scenario
from . import loop_options as lo
from .common import (
    F,
    JsonOpt,
    PlotOpt,
    ProfileOpt,
    check_out_path,
    emit_json,
    get_profile,
    kv_table,
    option,
    option_group,
    parse_floats,
    plain_float,
    stdout,
)


def _num(value: Any, decimals: int, undefined: str = "undefined") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return undefined
    return f"{value:.{decimals}f}"


#: the base's attitude options, handed to point as ``attitude`` (for :func:`_base_attitude`)
with_attitude_options = option_group(
    "attitude",
    [
        ("heading", option(F, "--heading", help="Base heading, true [deg]."), None),
        ("pitch", option(F, "--pitch", help="Base pitch, forward end up [deg]."), None),
        ("roll",
         option(F, "--roll", help="Base roll, right side down [deg] (inclinometer reading)."),
         None),
        ("roll_euler",
         option(bool, "--roll-euler", help="--roll is an Euler roll (AHRS), not an inclinometer."),
         False),
    ],
)  # fmt: skip


@with_attitude_options
def point(
    site: Annotated[
        str,
        typer.Option(
            "--site",
            help="Site: geodetic LAT,LON[,H_M] (deg, north and east positive, or 42.03N,93.63W; "
            "height above WGS-84 [m]).",
            show_default=False,
        ),
    ],
    sat: Annotated[
        str | None,
        typer.Option("--sat", help="Satellite longitude [deg east]: -101, 101W, 19.2E."),
    ] = None,
    sat_name: Annotated[
        str | None, typer.Option("--sat-name", help="Satellite name from the catalogue.")
    ] = None,
    all_: Annotated[
        bool, typer.Option("--all", help="Every catalogue satellite, and whether it is reachable.")
    ] = False,
    attitude: dict | None = None,
    declination: Annotated[
        float | None,
        typer.Option("--declination", help="Magnetic declination, east positive [deg]."),
    ] = None,
    refraction: Annotated[
        bool, typer.Option("--refraction", help="Add radio refraction (ITU-R P.834).")
    ] = False,
    catalog: Annotated[
        list[Path] | None,
        typer.Option("--catalog", help="Extra catalogue TOML, merged over the bundled one."),
    ] = None,
    simulate: Annotated[
        bool,
        typer.Option("--simulate", help="Simulate the elevation move with the default controller."),
    ] = False,
    from_bits: Annotated[
        float | None, typer.Option("--from-bits", help="Start of the simulated move [BITS].")
    ] = None,
    plot: PlotOpt = None,
    base: lo.LoopBase = "profile",
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Point at a geostationary satellite: azimuth, elevation, skew, stroke and BITS."""
    _check_choices(sat, sat_name, all_, simulate, from_bits, plot)
    lat, lon, height = parse_site(site)
    attitude = _base_attitude(**attitude)
    cat = load_catalog(*(catalog or []))
    linkage = ElevationLinkage(get_profile(profile))
    kw = dict(
        attitude=attitude, declination_deg=declination, refraction=refraction, linkage=linkage
    )
    if all_:
        if simulate:
            raise ConfigError("--simulate goes with one satellite, not --all")
        sol = survey(lat, lon, height, catalog=cat, **kw)
        _all_output(sol, (lat, lon, height), linkage, json)
        return
    target = parse_longitude_deg(sat) if sat is not None else sat_name
    sol = point_at(lat, lon, target, height, catalog=cat, **kw)
    move = _simulate_move(sol, linkage, from_bits, plot, base) if simulate else None
    if json:
        emit_json(sol.to_dict() if move is None else {**sol.to_dict(), "simulation": move})
        return
    _one_table(sol, (lat, lon, height), attitude)
    if move is not None:
        _move_table(move, plot)


def _check_choices(sat, sat_name, all_: bool, simulate: bool, from_bits, plot) -> None:
    """The options that go together: one target, and --from-bits/--plot only with --simulate."""
    if (from_bits is not None or plot is not None) and not simulate:
        raise ConfigError("--from-bits and --plot go with --simulate")
    if simulate and from_bits is None:
        raise ConfigError("--simulate needs --from-bits N (the elevation axis's start position)")
    given = [n for n, v in (("--sat", sat), ("--sat-name", sat_name)) if v is not None]
    if all_:
        given.append("--all")
    if len(given) != 1:
        raise ConfigError("give exactly one of --sat LON, --sat-name NAME or --all")


def _base_attitude(heading, pitch, roll, roll_euler: bool) -> BaseAttitude | None:
    """The base's attitude when any of --heading/--pitch/--roll/--roll-euler is given."""
    if heading is None and pitch is None and roll is None and not roll_euler:
        return None
    return BaseAttitude(
        heading_deg=heading or 0.0,
        pitch_deg=pitch or 0.0,
        roll_deg=roll or 0.0,
        roll_source="euler" if roll_euler else "inclinometer",
    )


def _move_table(move: dict, plot) -> None:
    """The simulated move's summary table (and the figure written, if any)."""
    band = f"{move['settling_band_pct']:g} % band"
    rows = [
        (label, move[k], u)
        for label, k, u in (
            ("start", "start_bits", "BITS"),
            ("target", "target_bits", "BITS"),
            ("overshoot", "overshoot_pct", "%"),
            (f"settling time ({band})", "settling_time_s", "s"),
            ("steady-state error", "steady_state_error_bits", "BITS"),
            ("final position", "final_bits", "BITS"),
            ("peak calculated input", "peak_u_bits", "bits"),
        )
    ]
    stdout.print(kv_table(f"elevation move ({move['label']})", rows))
    if plot is not None:
        stdout.print(f"wrote {plot}")


def _coordinate(text: str, hemispheres: str, flag: str) -> float:
    """'42.03', '42.03N' or '42.03S' (``hemispheres`` = the positive and negative letters)."""
    t = text.strip().upper().replace("°", "")
    sign = 1.0
    if t[-1:] and t[-1] in hemispheres and not t[-2:-1].isalpha():  # "NAN" is not "NA" + N
        sign = 1.0 if t[-1] == hemispheres[0] else -1.0
        t = t[:-1].strip()
        if t.startswith(("-", "+")):
            t = "?"  # "-42N" is ambiguous
    try:
        v = plain_float(t)
    except ValueError:
        raise ConfigError(
            f"{flag} must be LAT,LON[,H_M] in degrees (42.03,-93.63 or 42.03N,93.63W), got {text!r}"
        ) from None
    if not math.isfinite(v):
        raise ConfigError(f"{flag} must be finite numbers, got {text!r}")
    return sign * v


def parse_site(text: str) -> tuple[float, float, float]:
    """--site LAT,LON[,H_M]: numbers (north/east positive) or with N/S and E/W letters."""
    parts = [p for p in text.split(",")]
    if len(parts) not in (2, 3):
        raise ConfigError(
            f"--site must be LAT,LON[,H_M] (42.03,-93.63 or 42.03N,93.63W,300), got {text!r}"
        )
    lat = _coordinate(parts[0], "NS", "--site")
    lon = _coordinate(parts[1], "EW", "--site")
    height = parse_floats("--site height", parts[2], (1,))[0] if len(parts) == 3 else 0.0
    check_site(lat, lon, height)
    return lat, lon, height


def _simulate_move(sol, linkage: ElevationLinkage, from_bits: float, plot, base: str) -> dict:
    """Run the elevation move to the pointing target with ``--loop``'s loop (the profile's
    [loop] by default, as every command), commanded in whole potentiometer counts as the
    firmware commands it, until settled (the planned move + the settle window, extended)."""
    d = sol.to_dict()
    if not d["in_range"]:
        raise ConfigError(f"cannot simulate the move: {d['reason']}")
    sim = Simulator(linkage.profile)
    loop = resolve_loop(linkage.profile, base)
    label = "the profile's loop" if base == "profile" else f"the {base} loop"
    sc = Scenario.from_loop(loop, start_bits=float(from_bits),
                            target_bits=float(round(d["bits"])), label=label)  # fmt: skip
    res = sim.run_until_settled(sc)
    if plot is not None:
        from ..figures.sim import write_results_figure

        check_out_path(plot, "--plot")
        write_results_figure(
            [res], plot, f"Elevation move to {d['elevation_deg']:.2f} deg", linkage=linkage
        )
    return res.summary()


def _one_table(sol: PointingSolution, site, attitude: BaseAttitude | None) -> None:
    d = sol.to_dict()
    slot = slot_text(d["satellite_longitude_deg"])
    title = f"point {d['satellite'] + ' (' + slot + ')' if d['satellite'] else slot}"
    rows: list[tuple[str, Any, str]] = [
        ("site", f"{site[0]:g}, {site[1]:g}, {site[2]:g} m", "lat, lon deg"),
        ("azimuth (true)", _num(d["azimuth_deg"], 2), "deg"),
    ]
    if "azimuth_magnetic_deg" in d:
        rows.append(("azimuth (magnetic)", _num(d["azimuth_magnetic_deg"], 2), "deg"))
    rows += [
        ("elevation", _num(d["elevation_deg"], 2), "deg"),
        ("range", _num(d["range_km"], 1), "km"),
        ("skew", _num(d["skew_deg"], 2), "deg, + = feed clockwise from behind"),
        ("visible", d["visible"], ""),
    ]
    if "refraction_deg" in d:
        rows.insert(3, ("refraction (included)", _num(d["refraction_deg"], 3), "deg"))
    if attitude is not None:
        rows += [
            ("azimuth command", _num(d["azimuth_cmd_deg"], 2), "deg from the base's forward axis"),
            ("elevation command", _num(d["elevation_cmd_deg"], 2), "deg above the base"),
            ("skew command", _num(d["skew_cmd_deg"], 2), "deg"),
        ]
    rows += [
        ("stroke", _num(d["stroke_m"], 5, "-"), "m"),
        ("bits", _num(d["bits"], 1, "-"), "BITS"),
        ("in_range", d["in_range"], f"operating range of {d['profile']}"),
    ]
    stdout.print(kv_table(title, rows))
    if d["reason"]:
        stdout.print(d["reason"])
    if d["skew_deg"] is None or not math.isfinite(d["skew_deg"]):
        stdout.print("skew undefined: the satellite is at the zenith (sub-satellite point)")


def _all_output(sol: PointingSolution, site, linkage: ElevationLinkage, json: bool) -> None:
    rows = sol.rows()
    status = [str(s) for s in sol.axis.status]
    for r, s in zip(rows, status, strict=True):
        r["status"] = s
    reachable = sum(bool(r["in_range"]) for r in rows)
    if json:
        emit_json(
            {
                "site": {"latitude_deg": site[0], "longitude_deg": site[1], "height_m": site[2]},
                "profile": linkage.profile.name,
                "count": len(rows),
                "reachable": reachable,
                "satellites": rows,
            }
        )
        return
    lo, hi = linkage.operating_range_deg
    words = {
        "ok": "reachable",
        "below": f"< {lo:g}°",
        "above": f"> {hi:g}°",
        "not visible": "not visible",
    }
    based = "elevation_cmd_deg" in rows[0]
    t = Table(
        title=f"satellites from {site[0]:g}, {site[1]:g}, {site[2]:g} m "
        f"({linkage.profile.name}; angles in deg)",
        caption="az / el / skew cmd: in the base's frame" if based else None,
        header_style="bold",
        box=box.SIMPLE_HEAD,
        pad_edge=False,
        collapse_padding=True,
    )
    # On a tilted base the commands in the base's frame replace the level angles.
    cols = ["satellite", "slot"]
    cols += ["az cmd", "el cmd", "skew cmd"] if based else ["az", "el", "skew"]
    cols += ["BITS", "status"]
    for c in cols:
        left = c in ("satellite", "status")
        t.add_column(c, justify="left" if left else "right", no_wrap=True)
    for r in rows:
        cells = {
            "satellite": r["satellite"],
            "slot": slot_text(r["satellite_longitude_deg"]),
            "az": _num(r["azimuth_deg"], 1),
            "el": _num(r["elevation_deg"], 1),
            "skew": _num(r["skew_deg"], 1),
            "az cmd": _num(r.get("azimuth_cmd_deg"), 1),
            "el cmd": _num(r.get("elevation_cmd_deg"), 1),
            "skew cmd": _num(r.get("skew_cmd_deg"), 1),
            "BITS": _num(r["bits"], 0, "-"),
            "status": words[r["status"]],
        }
        t.add_row(*(cells[c] for c in cols))
    stdout.print(t)
    stdout.print(
        f"{reachable} of {len(rows)} reachable by {linkage.profile.name} ({lo:g}..{hi:g}°)"
    )
