"""The checks of :func:`~.sweep.run_montecarlo`'s arguments, and its loop taken from the
profile's ``[loop]`` where an argument is left at :data:`PROFILE_LOOP`.

Each check raises :class:`~vsatctl.errors.ConfigError` naming the argument that is off.
"""

from __future__ import annotations

from ...control.pid import ControllerSpec
from ...control.shaper import ShaperSpec
from ...control.trajectory import TrajectorySpec
from ...errors import ConfigError
from ...loop import resolve_loop
from ...plant import PLANTS
from ...plant.effects import HardwareEffects
from ...profile import Profile
from .spread import FailureSpecs, SpreadSpec
from .spread import finite as _finite

#: a loop argument of :func:`~.sweep.run_montecarlo` left at this takes the profile's ``[loop]``
PROFILE_LOOP = "profile"
#: the most local threads a run may ask for
MAX_WORKERS = 256
#: the loop's arguments that may be left at "profile" (taken from the profile's ``[loop]``)
LOOP_ARGS = ("controller", "trajectory", "plant", "effects", "shaper")


def check_sample_size(n, seed) -> None:
    """A Monte-Carlo sample's size and seed (ConfigError when off).

    Parameters
    ----------
    n : int
        Samples, 1 .. 10 000 000.
    seed : int
        Random seed, >= 0.
    """
    if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 10_000_000):
        raise ConfigError(f"n must be an integer within 1..10000000, got {n!r}")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
        raise ConfigError(f"seed must be an integer >= 0, got {seed!r}")


def check_run(n, seed, profile) -> None:
    """The run's size, seed and profile (ConfigError when off)."""
    check_sample_size(n, seed)
    if profile is not None and not isinstance(profile, Profile):
        raise ConfigError(f"profile must be a Profile, got {profile!r}")


def check_ranges(plant, settle_window_s, band_pct, workers, n_worst) -> None:
    """The plant's name and the numeric settings' ranges (ConfigError when off)."""
    if plant not in PLANTS:
        raise ConfigError(
            f'plant must be one of {", ".join(PLANTS)} or "{PROFILE_LOOP}"; got {plant!r}'
        )
    if not (_finite(settle_window_s) and 0 < settle_window_s <= 600):
        raise ConfigError(f"settle_window_s must be within 0..600 s, got {settle_window_s!r}")
    if not (_finite(band_pct) and 0 < band_pct <= 50):
        raise ConfigError(f"band_pct must be within 0..50 %, got {band_pct!r}")
    if workers is not None and not (
        isinstance(workers, int) and not isinstance(workers, bool) and 1 <= workers <= MAX_WORKERS
    ):
        raise ConfigError(f"workers must be an integer within 1..{MAX_WORKERS}, got {workers!r}")
    if not (isinstance(n_worst, int) and 0 <= n_worst <= 1000):
        raise ConfigError(f"n_worst must be within 0..1000, got {n_worst!r}")


def check_types(controller, effects, spread, specs, shaper, trajectory) -> None:
    """The loop's parts, the spread and the specs are of their types (ConfigError when not)."""
    own = f'"{PROFILE_LOOP}" (the profile\'s [loop])'
    for name, value, cls in (
        ("controller", controller, ControllerSpec),
        ("effects", effects, HardwareEffects),
        ("spread", spread, SpreadSpec),
        ("specs", specs, FailureSpecs),
    ):
        if not (value is None and name in ("spread", "specs")) and not isinstance(value, cls):
            alt = f" or {own}" if name in LOOP_ARGS else ""
            raise ConfigError(f"{name} must be a {cls.__name__}{alt}, got {value!r}")
    if shaper is not None and not isinstance(shaper, ShaperSpec):
        raise ConfigError(f"shaper must be a ShaperSpec, None or {own}, got {shaper!r}")
    if trajectory is not None and not isinstance(trajectory, TrajectorySpec):
        raise ConfigError(
            f"trajectory must be a TrajectorySpec, None (no trajectory) or {own}, got "
            f"{trajectory!r}"
        )


def check_chunking(chunk_size, duration_s) -> None:
    """The chunk size and the fixed duration (ConfigError when off)."""
    if not (isinstance(chunk_size, int) and not isinstance(chunk_size, bool) and chunk_size >= 1):
        raise ConfigError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
    if duration_s is not None and not (_finite(duration_s) and 0 < duration_s <= 3600):
        raise ConfigError(
            f"duration_s must be within 0..3600 s (exclusive of 0), got {duration_s!r}"
        )


def loop_defaults(prof: Profile, given: dict) -> tuple:
    """The loop's arguments, those left at "profile" from the profile's ``[loop]`` (in
    :data:`LOOP_ARGS` order)."""
    loop = resolve_loop(prof).scenario_fields()
    return tuple(
        loop[k] if isinstance(v, str) and v == PROFILE_LOOP else v
        for k, v in ((k, given[k]) for k in LOOP_ARGS)
    )
