"""Comparing the kernel's step metrics with the frozen oracle's (tests/oracle).

The oracle is frozen at its features (issue 28): it knows none of the metrics that came after
it (the boresight's, issue 24), and on a rigid plant it reports the feedhorn figures as 0 where
the kernel now reports NaN (null in JSON, "n/a" in tables: there is no feedhorn).  Every other
metric must agree bit for bit."""

from __future__ import annotations

import math

import numpy as np

#: the feedhorn figures: NaN on a rigid plant (the oracle's 0)
FEEDHORN_KEYS = ("residual_deflection_mm", "feedhorn_residual_mm", "feedhorn_residual_deg")


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return np.array_equal(np.float64(a).view(np.int64), np.float64(b).view(np.int64)) or a == b


def oracle_mismatches(got, ref, plant: str) -> list[str]:
    """The metric names where ``got`` (the kernel's StepMetrics) differs from ``ref`` (the
    oracle's) on ``plant``: every key the oracle has, the feedhorn keys NaN on a rigid one."""
    da, db = got.to_dict(), ref.to_dict()
    bad = [k for k in db if k not in da]
    for k, v in db.items():
        if k not in da:
            continue
        if plant != "flexible" and k in FEEDHORN_KEYS:
            if not math.isnan(da[k]):
                bad.append(k)
        elif not _same(da[k], v):
            bad.append(k)
    return bad
