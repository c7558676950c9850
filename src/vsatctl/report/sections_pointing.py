"""Report section: a pointing example, from a site to the elevation move."""

from __future__ import annotations

import math

from ..figures.sim import plot_results
from ..pointing import point, survey
from ..pointing.catalog import slot_text
from ..sim.run.defaults import profile_scenario
from .context import ReportContext
from .model import Figure, Section, Table

#: The example site (Ames, Iowa; the pointing issue's reference) and satellite (101 W).
SITE = (42.0308, -93.6319, 300.0)
SATELLITE_LON_DEG = -101.0
START_BITS = 1000.0


def pointing_section(ctx: ReportContext) -> Section:
    lat, lon, h = SITE
    sol = point(lat, lon, SATELLITE_LON_DEG, h, linkage=ctx.linkage).to_dict()
    rows = []
    reachable = 0
    for r in survey(lat, lon, h, linkage=ctx.linkage).rows():
        reachable += bool(r["in_range"])
        bits = r["bits"]  # only a reachable satellite has a position (no "not reached" BITS)
        rows.append(
            [
                r["satellite"],
                r["satellite_longitude_deg"],
                r["azimuth_deg"],
                r["elevation_deg"],
                r["skew_deg"] if r["visible"] else None,  # no feed skew below the horizon
                bits if r["in_range"] and bits is not None and math.isfinite(bits) else None,
                "yes" if r["in_range"] else (r["reason"] or "no"),
            ]
        )
    start = ctx.thesis_bits(START_BITS)
    # the move `vsatctl point --simulate` makes: the profile's [loop], to a whole count
    prof = ctx.sim.profile
    move = ctx.sim.run(
        profile_scenario(prof, start, float(round(sol["bits"])), label=f"{prof.name} [loop]")
    )
    target = move.scenario.target_bits
    slot = slot_text(SATELLITE_LON_DEG)
    m = move.metrics
    return Section(
        "pointing",
        "Pointing example",
        [
            f"From latitude {lat:.4f} deg, longitude {lon:.4f} deg, {h:g} m (WGS-84) the satellite at {slot} is at "
            f"azimuth {sol['azimuth_deg']:.2f} deg, elevation {sol['elevation_deg']:.2f} deg, "
            f"{sol['range_km']:.0f} km, feed skew {sol['skew_deg']:+.2f} deg; the inverse "
            f"kinematics put the actuator at {sol['stroke_m']:.4f} m = {sol['bits']:.1f} BITS.",
            f"{reachable} of the {len(rows)} catalogue satellites are within the antenna's "
            f"operating range from this site. With the profile's loop (as `vsatctl point "
            f"--simulate`), the elevation move from {start:g} BITS to the {slot} target settles "
            f"in {m.settling_time_s:.1f} s with {m.overshoot_pct:.1f} % overshoot "
            f"({m.overshoot_deg:.3f} deg) and ends {abs(m.final_error_bits):.0f} BITS from it.",
        ],
        tables=[
            Table(
                f"Catalogue satellites from {lat:.4f}, {lon:.4f}",
                [
                    "satellite",
                    "longitude [deg E]",
                    "azimuth [deg]",
                    "elevation [deg]",
                    "skew [deg]",
                    "BITS",
                    "reachable",
                ],
                rows,
            )
        ],
        figures=[
            Figure(
                "pointing_move",
                f"The elevation move to the {slot} satellite.",
                plot_results(
                    [move],
                    linkage=ctx.linkage,
                    title=f"Move to {slot}: {start:g} -> {target:g} BITS "
                    f"({sol['elevation_deg']:.2f} deg)",
                ),
            )
        ],
        data={"site": list(SITE), "solution": sol, "reachable": reachable, "move": m.to_dict()},
    )
