"""Physical parameters of the elevation axis, in SI, derived once from a profile.

The simulated actuator is its armature circuit and its mass (SPEC 5): one PWM bit at stall
gives KM Kamp / Rm newtons (SF1200: 8.13 N), the moving mass is Jeq and the total damping Beq
(the back-EMF's KM^2 / Rm of it).  The identified first-order model c a / (s (s + a)) is the
LTI design plant (``model_gain_ca``, ``model_pole_a``); for the SF1200 the two agree to 0.2 %
(``physical_gain_ca`` 29.95 against c a = 30).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..kinematics import ElevationLinkage
from ..profile import Profile

G_M_S2 = 9.81


@dataclass(frozen=True)
class AxisParams:
    """Everything the plant models need, as plain floats (SI units, BITS for the sensor)."""

    bits_per_m: float
    adc_max_bits: float
    stroke_min_m: float  # mechanical end stops (never the lock)
    stroke_max_m: float
    mass_kg: float  # Jeq
    damping_n_s_per_m: float  # Beq: the total damping (mechanical + electrical KM^2 / Rm)
    newtons_per_bit: float  # KM Kamp / Rm: the stalled armature's thrust per PWM bit
    volts_per_bit: float
    ohm: float
    current_max_a: float
    u_max_bits: float
    deadzone_up_bits: float
    deadzone_down_bits: float
    viscous_n_s_per_m: float
    coulomb_n: float
    gravity_corr_m_s2: float
    # the identified first-order model c a / (s (s + a)) the LTI design uses
    identified_gain_c: float
    identified_pole_a_per_s: float
    # the armature circuit and the winding's heating
    emf_v_s_per_m: float  # Ke = KM (SI)
    thermal_resistance_c_per_w: float
    thermal_time_constant_s: float
    # antenna / feedhorn
    antenna_mass_kg: float  # Ma
    moving_mass_kg: float  # Mm
    antenna_radius_m: float  # Ra
    feedhorn_wn_rad_s: float
    feedhorn_zeta: float
    feedhorn_zeta_motion: float
    # linkage
    crank_m: float
    lumped_mass_stroke_m: float
    period_s: float

    @property
    def model_gain_ca(self) -> float:
        """The identified model's c a [BITS/(bit s^2)]: the LTI design plant (SPEC 5.1)."""
        return self.identified_gain_c * self.identified_pole_a_per_s

    @property
    def model_pole_a(self) -> float:
        """The identified model's a [1/s]."""
        return self.identified_pole_a_per_s

    @property
    def design_newtons_per_bit(self) -> float:
        """The identified model's force per bit, c a Jeq / BITS_per_m [N/bit] (SF1200: 8.14 N):
        the LTI plant objects' input gain, so that they are the identified model exactly."""
        return self.model_gain_ca * self.mass_kg / self.bits_per_m

    @property
    def physical_gain_ca(self) -> float:
        """c a of the armature circuit and the mass the simulator runs, KM Kamp / Rm x
        BITS_per_m / Jeq [BITS/(bit s^2)] (SF1200: 29.95, the identified 30 to 0.2 %)."""
        return self.newtons_per_bit * self.bits_per_m / self.mass_kg

    @property
    def physical_pole_a(self) -> float:
        """a = Beq / Jeq of the simulated actuator [1/s]."""
        return self.damping_n_s_per_m / self.mass_kg

    @property
    def amps_per_bit(self) -> float:
        """The stalled armature's current per PWM bit, Kamp / Rm [A/bit]."""
        return self.volts_per_bit / self.ohm

    @property
    def electrical_damping_n_s_per_m(self) -> float:
        """The back-EMF's share of the damping, KM Ke / Rm [N s/m] (part of Beq)."""
        return self.newtons_per_bit / self.volts_per_bit * self.emf_v_s_per_m

    @classmethod
    def from_profile(cls, profile: Profile, linkage: ElevationLinkage | None = None) -> AxisParams:
        lk = linkage or ElevationLinkage(profile)
        act, fr, an = profile.actuator, profile.friction, profile.antenna
        bpm = lk.units.bits_per_m
        return cls(
            bits_per_m=bpm,
            adc_max_bits=float(lk.units.adc_max_bits),
            stroke_min_m=lk.mechanical_stroke_range_m[0],
            stroke_max_m=lk.mechanical_stroke_range_m[1],
            mass_kg=act.effective_mass_kg,
            damping_n_s_per_m=act.effective_damping_n_s_per_m,
            newtons_per_bit=(
                act.thrust_constant_n_per_a * profile.amplifier.gain_v_per_bit
                / act.armature_resistance_ohm
            ),  # fmt: skip
            volts_per_bit=profile.amplifier.gain_v_per_bit,
            ohm=act.armature_resistance_ohm,
            current_max_a=profile.limits.current_max_a,
            u_max_bits=float(profile.limits.u_max_bits),
            deadzone_up_bits=fr.deadzone_up_bits,
            deadzone_down_bits=fr.deadzone_down_bits,
            viscous_n_s_per_m=fr.viscous_n_s_per_m,
            coulomb_n=fr.coulomb_n,
            gravity_corr_m_s2=act.gravity_corr_m_s2,
            identified_gain_c=act.model_gain_c,
            identified_pole_a_per_s=act.model_pole_a_per_s,
            emf_v_s_per_m=act.thrust_constant_n_per_a,
            thermal_resistance_c_per_w=act.winding_thermal_resistance_c_per_w,
            thermal_time_constant_s=act.winding_thermal_time_constant_s,
            antenna_mass_kg=an.mass_kg,
            moving_mass_kg=an.moving_mass_kg,
            antenna_radius_m=an.radius_m,
            feedhorn_wn_rad_s=an.feedhorn_wd_rad_s,
            feedhorn_zeta=an.feedhorn_zeta,
            feedhorn_zeta_motion=an.feedhorn_zeta_motion,
            crank_m=profile.linkage.crank_m,
            lumped_mass_stroke_m=profile.linkage.lumped_mass_stroke_m,
            period_s=profile.controller.period_s,
        )

    def feedhorn_spring_n_per_m(self) -> float:
        """Ka = Ma wna^2."""
        return self.antenna_mass_kg * self.feedhorn_wn_rad_s**2

    def feedhorn_damping_n_s_per_m(self, zeta: float | None = None) -> float:
        """Ba = 2 zeta wna Ma."""
        z = self.feedhorn_zeta if zeta is None else zeta
        return 2.0 * z * self.feedhorn_wn_rad_s * self.antenna_mass_kg


def free_speed_bits_s(profile: Profile, correction: float = 1.0) -> float:
    """The actuator's physical maximum speed [BITS/s]: its free speed at full PWM,
    F_bit correction u_max / Beq (the antenna's damping only adds to Beq; the self-locking jack
    cancels any aiding load while moving).  SF1200: 381.9 BITS/s, 572.8 with correction 1.5."""
    from ..kinematics import ElevationLinkage

    ax = AxisParams.from_profile(profile, ElevationLinkage(profile))
    f_max = ax.newtons_per_bit * correction * ax.u_max_bits
    return f_max / ax.damping_n_s_per_m * ax.bits_per_m
