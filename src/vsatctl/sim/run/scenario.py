"""A simulation scenario: one move of the elevation axis under one configuration."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace

from ...control.pid import ControllerSpec
from ...control.shaper import ShaperSpec
from ...control.trajectory import TrajectorySpec
from ...errors import ConfigError, OutOfRangeError, is_number
from ...kinematics import ElevationLinkage
from ...loop import ResolvedLoop, loop_label
from ...plant import PLANTS
from ...plant.disturbances import Disturbances
from ...plant.effects import HardwareEffects


@dataclass(frozen=True)
class Scenario:
    """One closed-loop move of the elevation axis under one configuration.

    Positions are potentiometer BITS (see :meth:`from_degrees` for elevations).  Run it with
    :func:`simulate`, :meth:`Simulator.run` or :func:`simulate_batch`.

    Parameters
    ----------
    start_bits : float, optional
        Initial position [BITS] (default 1000); must lie in the operating range when run.
    target_bits : float, optional
        Commanded position [BITS] (default 4000); same range.
    controller : ControllerSpec, optional
        The control law (default ``ControllerSpec()``: PI Kp 2.4, Ki 5).  The loop's fields
        (controller, trajectory, plant, effects, shaper) default to the "bare" loop of
        :func:`vsatctl.loop.resolve_loop`; a command's move is :meth:`from_loop` of its
        resolved loop (the profile's ``[loop]`` by default).
    trajectory : TrajectorySpec, optional
        The reference trajectory; default None: the target is the set point (a step).
    plant : {"actuator", "linearized", "nonlinear", "flexible"}, optional
        The plant model (default "actuator"; see :func:`make_plant`).
    effects : HardwareEffects, optional
        The hardware effects (default ``HardwareEffects()``, the SF1200 loop of SPEC 10).
    disturbances : Disturbances, optional
        Load, wind and external force (default: none).
    duration_s : float, optional
        Simulated time [s] (0..3600, exclusive of 0; default 15).
    plant_dt_s : float, optional
        Plant integration step [s] (1e-5..0.01).  Default None: the exact one step per
        controller period for the actuator and linearised plants, 1 ms for the nonlinear and
        flexible ones.
    label : str, optional
        A name for tables and reports (default "": :meth:`loop_label`).
    shaper : ShaperSpec, optional
        An input shaper on the reference (its fixed point follows the controller's); default
        None: none.
    plant_params : mapping or tuple of (str, float), optional
        This antenna's own plant parameters over the profile's (names of
        ``vsatctl.sim.kernel.table.PARAM_FIELDS``: moving_mass_kg, antenna_radius_m,
        antenna_mass_kg, coulomb_n, viscous_n_s_per_m, deadzone_up_bits, deadzone_down_bits,
        model_gain_c, model_pole_a_per_s): the true plant of a Monte-Carlo case, while the
        controller (its feed-forward model, the firmware's constants) keeps the profile's
        nominal values.
        Stored as sorted (name, value) pairs.  Default: none.

    Raises
    ------
    ConfigError
        An unknown plant, a duration, plant step, start or target out of range or not a
        number, or a plant parameter that is not a number.
    """

    start_bits: float = 1000.0
    target_bits: float = 4000.0
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    trajectory: TrajectorySpec | None = None
    plant: str = "actuator"
    effects: HardwareEffects = field(default_factory=HardwareEffects)
    disturbances: Disturbances = field(default_factory=Disturbances)
    duration_s: float = 15.0
    plant_dt_s: float | None = None
    label: str = ""
    #: issue 14: an input shaper on the reference (control.shaper.ShaperSpec; its fixed point
    #: follows the controller's)
    shaper: ShaperSpec | None = None
    #: this antenna's own plant parameters over the profile's (names of
    #: ``vsatctl.sim.kernel.table.PARAM_FIELDS``: Mm, Ra, Ma, friction, dead zone, c, a): the true
    #: plant of a Monte-Carlo case, while the controller (its feed-forward model, the firmware's
    #: constants) keeps the profile's nominal values.  A mapping or (name, value) pairs.
    plant_params: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        pp = self.plant_params
        items = pp.items() if isinstance(pp, Mapping) else pp
        try:
            pairs = tuple(sorted((str(k), v) for k, v in items))
        except (TypeError, ValueError):
            raise ConfigError(
                f"plant_params must map parameter names to numbers, got {pp!r}"
            ) from None
        for k, v in pairs:
            if not is_number(v):
                raise ConfigError(f"plant_params[{k!r}] must be a finite number, got {v!r}")
        object.__setattr__(self, "plant_params", tuple((k, float(v)) for k, v in pairs))
        if self.plant not in PLANTS:
            raise ConfigError(f"plant must be one of {', '.join(PLANTS)}; got {self.plant!r}")
        d = self.duration_s
        if not (is_number(d) and 0 < d <= 3600):
            raise ConfigError(f"duration_s must be within 0..3600 s (exclusive of 0), got {d!r}")
        h = self.plant_dt_s
        if h is not None and not (is_number(h) and 1e-5 <= h <= 0.01):
            raise ConfigError(f"plant_dt_s must be within 1e-05..0.01 s, got {h!r}")
        for name in ("start_bits", "target_bits"):
            v = getattr(self, name)
            if not (is_number(v)):
                raise ConfigError(f"{name} must be a finite number, got {v!r}")

    def loop_label(self) -> str:
        """The loop in one line: 'PI Kp=16 Ki=10 conditional FF=1, S-curve V 500 (540 down)
        BITS/s, ... + MZV shaper (2.55 Hz, zeta 0.05)' (controller, trajectory, shaper).

        Returns
        -------
        str
        """
        return loop_label(self.controller, self.trajectory, self.shaper)

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        Scenario
        """
        return replace(self, **changes)

    def check_range(self, linkage: ElevationLinkage) -> None:
        """Check that start and target lie in the operating range of the profile (1e-9 BITS
        tolerance).

        Parameters
        ----------
        linkage : ElevationLinkage
            The profile's linkage.

        Raises
        ------
        OutOfRangeError
            The start or the target lies outside the operating range.
        """
        lo, hi = (s * linkage.units.bits_per_m for s in linkage.operating_stroke_range_m)
        elo, ehi = linkage.operating_range_deg
        for name in ("start_bits", "target_bits"):
            v = getattr(self, name)
            if not lo - 1e-9 <= v <= hi + 1e-9:
                raise OutOfRangeError(
                    f"{name} must be within {lo:.1f}..{hi:.1f} BITS (operating range "
                    f"{elo:g}..{ehi:g} deg of profile {linkage.profile.name}), got {v:g}"
                )

    @classmethod
    def from_degrees(
        cls, start_deg: float, target_deg: float, linkage: ElevationLinkage, **kw
    ) -> Scenario:
        """A move between two elevations (through the inverse kinematics; the positions are not
        rounded).

        Parameters
        ----------
        start_deg, target_deg : float
            Initial and commanded elevation [deg], within the operating range.
        linkage : ElevationLinkage
            The profile's linkage.
        **kw
            Further :class:`Scenario` fields (controller, trajectory, plant, effects, ...).

        Returns
        -------
        Scenario

        Raises
        ------
        OutOfRangeError
            An elevation outside the operating range.
        """
        s0 = linkage.bits_from_elevation(start_deg)
        s1 = linkage.bits_from_elevation(target_deg)
        return cls(start_bits=float(s0), target_bits=float(s1), **kw)

    @classmethod
    def from_loop(cls, loop: ResolvedLoop, **kw) -> Scenario:
        """A move of ``loop``: its controller, trajectory, plant, effects and shaper.

        Parameters
        ----------
        loop : ResolvedLoop
            The resolved loop (:func:`vsatctl.loop.resolve_loop`).
        **kw
            The move's fields (``start_bits``, ``target_bits``, ``disturbances``,
            ``duration_s``, ``label``, ...).

        Returns
        -------
        Scenario
        """
        return cls(**loop.scenario_fields(), **kw)

    def to_dict(self) -> dict:
        """JSON-ready: the fields (the shaper, plant parameters and S-curve settings only where
        set).

        Returns
        -------
        dict
        """
        d = asdict(self)
        d["controller"] = self.controller.to_dict()
        if self.shaper is None:
            d.pop("shaper")
        if self.plant_params:
            d["plant_params"] = dict(self.plant_params)
        else:
            d.pop("plant_params")
        tr = d.get("trajectory")
        if tr is not None:  # the S-curve's fields only on an S-curve
            for k in ("jerk_bits_s3", "vmax_down_bits_s", "governor_bits",
                      "governor_decel_bits_s2"):
                if tr[k] is None:
                    tr.pop(k)
            if tr["shape"] == "trapezoid":
                tr.pop("shape")
        return d
