"""The units chain of SPEC section 4: stroke <-> potentiometer BITS, PWM bits -> V -> A -> N.

BITS = Kin * Kpot * LS  (Kin = 100/2.54 in/m; SF1200: 40 315 BITS per metre).
V = Kamp * u_bits, I = V / Rm, F = KM * I  (SF1200: about 8.13 N per PWM bit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import require_finite
from .profile import Profile

IN_PER_M = 100.0 / 2.54  #: Kin, inches per metre


def _out(x):
    """Scalar in -> float out; array in -> array out."""
    return float(x) if np.ndim(x) == 0 else x


def _conversion(param: str, param_doc: str, returns: str, *, quantize: bool = False):
    """Decorator: completes the one-line docstring of a conversion that broadcasts with its
    numpydoc sections (``param`` a float or array_like, optionally a ``quantize`` flag; a
    float or ndarray returned)."""
    rounding = (
        "\nquantize : bool, optional\n    Round the command to an integer first (default False)."
    )

    def document(f):
        f.__doc__ = (
            f"{f.__doc__}\n\nParameters\n----------\n{param} : float or array_like\n"
            f"    {param_doc}{rounding if quantize else ''}\n\n"
            f"Returns\n-------\nfloat or ndarray\n    {returns}\n"
        )
        return f

    return document


@dataclass(frozen=True)
class UnitChain:
    """Conversions for one profile's sensor and drive electronics (SPEC 4).

    BITS = ``bits_per_m`` * stroke [m]; V = ``volts_per_bit`` * u [bits];
    I = V / ``ohm``; F = ``newtons_per_amp`` * I.  Build it with :meth:`from_profile`.  Every
    conversion broadcasts over numpy arrays (a scalar in gives a float out) and rejects NaN and
    infinite values.

    Parameters
    ----------
    bits_per_m : float
        Potentiometer counts per metre of stroke [BITS/m], Kin * Kpot (SF1200: 40 315).
    adc_max_bits : int
        The largest ADC reading [BITS], 2^n - 1 (SF1200: 8191 for 13 bits).
    volts_per_bit : float
        Amplifier gain Kamp [V per PWM bit].
    ohm : float
        Armature resistance Rm [ohm].
    newtons_per_amp : float
        Thrust constant KM of the actuator [N/A].
    """

    bits_per_m: float
    adc_max_bits: int
    volts_per_bit: float
    ohm: float
    newtons_per_amp: float

    @classmethod
    def from_profile(cls, profile: Profile) -> UnitChain:
        """The unit chain of a profile's ``[sensor]``, ``[amplifier]`` and ``[actuator]``.

        Parameters
        ----------
        profile : Profile
            The antenna profile (``sensor.counts_per_in``, ``sensor.adc_resolution_bits``,
            ``amplifier.gain_v_per_bit``, ``actuator.armature_resistance_ohm``,
            ``actuator.thrust_constant_n_per_a``).

        Returns
        -------
        UnitChain
        """
        return cls(
            bits_per_m=IN_PER_M * profile.sensor.counts_per_in,
            adc_max_bits=2**profile.sensor.adc_resolution_bits - 1,
            volts_per_bit=profile.amplifier.gain_v_per_bit,
            ohm=profile.actuator.armature_resistance_ohm,
            newtons_per_amp=profile.actuator.thrust_constant_n_per_a,
        )

    # --- sensor -----------------------------------------------------------------------------
    def stroke_to_bits(self, stroke_m, *, quantize: bool = False):
        """Potentiometer reading for an actuator stroke.

        Parameters
        ----------
        stroke_m : float or array_like
            Actuator stroke [m].
        quantize : bool, optional
            Round to the integer ADC count and saturate at 0 .. ``adc_max_bits``, as the
            hardware reads it (default False: the exact, unbounded value).

        Returns
        -------
        float or ndarray
            The reading [BITS].

        Raises
        ------
        ConfigError, OutOfRangeError
            ``stroke_m`` is not a number, or is NaN or infinite.
        """
        b = require_finite("stroke_m", stroke_m) * self.bits_per_m
        if quantize:
            b = np.clip(np.rint(b), 0, self.adc_max_bits)
        return _out(b)

    @_conversion(
        "position_bits", "Potentiometer reading [BITS] (not range-checked).", "Stroke [m]."
    )
    def bits_to_stroke_m(self, position_bits):
        """Actuator stroke for a potentiometer reading."""
        return _out(require_finite("position_bits", position_bits) / self.bits_per_m)

    # --- drive ------------------------------------------------------------------------------
    @_conversion(
        "u_bits",
        "PWM command [bits]; not saturated here (the drive's range is +-255).",
        "Voltage [V], Kamp * u.",
        quantize=True,
    )
    def pwm_to_volts(self, u_bits, *, quantize: bool = False):
        """Motor voltage for a PWM command."""
        u = require_finite("u_bits", u_bits)
        if quantize:
            u = np.rint(u)
        return _out(u * self.volts_per_bit)

    @_conversion("volts", "Voltage [V].", "Current [A].")
    def volts_to_amps(self, volts):
        """Armature current for a motor voltage (I = V / Rm, no back-EMF)."""
        return _out(require_finite("volts", volts) / self.ohm)

    @_conversion("amps", "Current [A].", "Force [N].")
    def amps_to_newtons(self, amps):
        """Actuator force for an armature current (F = KM I)."""
        return _out(require_finite("amps", amps) * self.newtons_per_amp)

    @property
    def newtons_per_bit(self) -> float:
        """Actuator force per PWM bit, KM Kamp / Rm [N/bit] (SF1200: about 8.13)."""
        return self.volts_per_bit / self.ohm * self.newtons_per_amp

    @_conversion("u_bits", "PWM command [bits]; not saturated here.", "Force [N].", quantize=True)
    def pwm_to_newtons(self, u_bits, *, quantize: bool = False):
        """Actuator force for a PWM command: KM Kamp u / Rm (no back-EMF, no current limit)."""
        return _out(
            np.asarray(self.pwm_to_volts(u_bits, quantize=quantize))
            * (self.newtons_per_bit / self.volts_per_bit)
        )

    @_conversion("force_n", "Force [N].", "PWM command [bits], neither rounded nor saturated.")
    def newtons_to_pwm(self, force_n):
        """PWM command for an actuator force (the inverse of :meth:`pwm_to_newtons`)."""
        return _out(require_finite("force_n", force_n) / self.newtons_per_bit)
