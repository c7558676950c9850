"""What every report section shares: the profile, its linkage and simulator, collected results."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from ..control import ControllerSpec, TrajectorySpec
from ..kinematics import ElevationLinkage
from ..plant import HardwareEffects
from ..profile import Profile, load_profile
from ..sim import Scenario, SimResult, Simulator

#: The thesis's candidate controllers, each with trajectory generation (V = A = 350), as the
#: verdict compares them.  Gains: PI 2.4/5 (4.2.3), PI-notch 2.5/4 (5.1.3), PID-LPF 2/3/0.25.
CANDIDATES = {
    "PI": ControllerSpec("pi", kp=2.4, ki=5.0),
    "PI-notch": ControllerSpec("pi-notch"),
    "PID-LPF": ControllerSpec("pid-lpf"),
}
TRAJECTORY = TrajectorySpec(350.0, 350.0)
CORRECTED = HardwareEffects(correction=1.5)
#: the thesis's moves, in the built-in antenna's BITS (another profile moves between the same
#: elevations): the large 1000 -> 4000 and the small 1000 -> 1100
LARGE = (1000.0, 4000.0)
SMALL = (1000.0, 1100.0)


@dataclass
class ReportContext:
    profile: Profile
    sim: Simulator = field(init=False)
    linkage: ElevationLinkage = field(init=False)
    fast: bool = False  # smaller Monte-Carlo sweeps (tests)
    fig_dir: Path = Path(".")  # where sections that draw to files write their PNGs
    cache: dict = field(default_factory=dict)  # read-only results shared between sections

    def __post_init__(self):
        self.sim = Simulator(self.profile)
        self.linkage = self.sim.linkage

    @cached_property
    def thesis_antenna(self) -> bool:
        """True when the profile is the built-in one (the thesis's SF1200): only then are the
        thesis's hardware measurements and printed tables its reference."""
        return self.profile.to_dict() == load_profile().to_dict()

    @cached_property
    def _builtin_linkage(self) -> ElevationLinkage:
        return ElevationLinkage(load_profile())

    def thesis_bits(self, bits: float) -> float:
        """The thesis's position ``bits`` (on the built-in antenna) as a position of this one:
        the same elevation, in this potentiometer's BITS (the same number on the built-in)."""
        if self.thesis_antenna:
            return float(bits)
        el = float(self._builtin_linkage.elevation_from_bits(bits))
        return self.bits(el)

    def run(self, **kw) -> SimResult:
        return self.sim.run(Scenario(**kw))

    def bits(self, elevation_deg: float) -> float:
        return float(round(self.linkage.bits_from_elevation(elevation_deg)))

    def deg(self, bits: float) -> float:
        return float(self.linkage.elevation_from_bits(bits))
