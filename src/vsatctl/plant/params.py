"""Physical parameters of the elevation axis, in SI, derived once from a profile.

The identified actuator model c a / (s (s + a)) (BITS/bits, SPEC 5.1) governs the actuator:
its mass is Jeq, its damping a Jeq, and one PWM bit gives c a Jeq / BITS_per_m newtons
(SF1200: 8.14 N; the electrical chain KM Kamp / Rm gives 8.13 N, within 0.2 %).  Forces of
friction, loads and wind are in newtons on that scale.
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
        """c a = newtons_per_bit bits_per_m / Jeq  [BITS/(bit s^2)]."""
        return self.newtons_per_bit * self.bits_per_m / self.mass_kg

    @property
    def model_pole_a(self) -> float:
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
    cancels any aiding load while moving).  SF1200: 382.5 BITS/s, 573.75 with correction 1.5."""
    from ..kinematics import ElevationLinkage

    ax = AxisParams.from_profile(profile, ElevationLinkage(profile))
    f_max = ax.newtons_per_bit * correction * ax.u_max_bits
    return f_max / ax.damping_n_s_per_m * ax.bits_per_m
