"""The servo actuator settings: one surface's parameters (``ActuatorParams``, SI) and the
aircraft's actuators file ``aircraft/NAME/actuators.yaml`` (``ActuatorsFile``, travel in
degrees, PID gains optional).

The physics these numbers drive, and the gain rule used when a surface gives no PID gains,
live in ``ucav_jsb.sim.actuator``.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BeforeValidator, Field, create_model, model_validator
from pydantic_core import PydanticCustomError

from ucav_jsb.fields import Block, Quantity, StrictModel, _Range, non_negative, positive
from ucav_jsb.surfaces import SURFACES


# Travel beyond a right angle is not a control surface; it is almost certainly a deg/rad slip.
_MAX_TRAVEL_RAD = 0.5 * math.pi

GearRatio = Annotated[Quantity, positive("")]
Inductance = Annotated[Quantity, positive("H")]
SurfaceInertia = Annotated[Quantity, non_negative("kg m^2")]
SupplyVoltage = Annotated[Quantity, positive("V")]
Kp = Annotated[Quantity, positive("V/rad")]
Ki = Annotated[Quantity, non_negative("V/(rad s)")]
Kd = Annotated[Quantity, non_negative("V s/rad")]
DerivativeTau = Annotated[Quantity, positive("s")]


class MotorConstants(StrictModel):
    """DC torque motor constants, SI. Defaults are the paper's measured rig motor.

    The paper gives C_e and C_m separately and they differ (an ideal SI motor would have them
    equal); both are used as measured.
    """

    ce_v_s_per_rad: Annotated[Quantity, positive("V s/rad")] = Field(
        0.4878, description="Back-EMF constant C_e [V s/rad]."
    )
    cm_nm_per_a: Annotated[Quantity, positive("N m/A")] = Field(
        4.6582, description="Torque constant C_m [N m/A]."
    )
    ra_ohm: Annotated[Quantity, positive("ohm")] = Field(
        13.0, description="Armature resistance R_a [ohm]."
    )
    jm_kgm2: Annotated[Quantity, positive("kg m^2")] = Field(
        0.0059, description="Rotor inertia J_m [kg m^2]."
    )


# The descriptions every surface field shares, in ActuatorParams and in the file.
_DESCRIPTIONS = {
    "gear_ratio": "Gear ratio N, motor angle over surface angle [-].",
    "inductance_h": "Armature inductance L [H].",
    "surface_inertia_kgm2": "Surface inertia about its hinge [kg m^2].",
    "supply_v": "Supply voltage, the armature voltage limit [V].",
    "kp_v_per_rad": "PID proportional gain on the deflection error [V/rad].",
    "ki_v_per_rad_s": "PID integral gain; 0 leaves a steady error under load [V/(rad s)].",
    "kd_v_s_per_rad": "PID derivative gain, on the measured deflection [V s/rad].",
    "derivative_tau_s": "Time constant of the derivative filter [s].",
}


def _described(name: str) -> Any:
    return Field(description=_DESCRIPTIONS[name])


class ActuatorParams(StrictModel):
    """One surface's servo: motor, gear, electrical and mechanical load, supply, stops, PID.

    Gains act on the surface deflection error in rad and produce armature volts. ``ki`` may be
    zero (P-D only, for experiments) but then a constant load leaves a steady-state error.
    """

    motor: Annotated[MotorConstants, Block] = Field(description="The torque motor.")
    gear_ratio: GearRatio = _described("gear_ratio")
    inductance_h: Inductance = _described("inductance_h")
    surface_inertia_kgm2: SurfaceInertia = _described("surface_inertia_kgm2")
    supply_v: SupplyVoltage = _described("supply_v")
    travel_rad: Annotated[
        Quantity,
        _Range(lo=0.0, lo_open=True, hi=_MAX_TRAVEL_RAD,
               text="> 0 and <= pi/2 rad (a degree value?)"),
    ] = Field(description="Travel each side of neutral, to the stops [rad].")
    kp_v_per_rad: Kp = _described("kp_v_per_rad")
    ki_v_per_rad_s: Ki = _described("ki_v_per_rad_s")
    kd_v_s_per_rad: Kd = _described("kd_v_s_per_rad")
    derivative_tau_s: DerivativeTau = _described("derivative_tau_s")

    @property
    def equivalent_inertia_kgm2(self) -> float:
        """Inertia seen at the motor shaft: J_m + J_surface / N^2."""
        return self.motor.jm_kgm2 + self.surface_inertia_kgm2 / self.gear_ratio**2

    @property
    def stall_torque_nm(self) -> float:
        """Surface-side torque with the rotor locked at full supply: N C_m U_max / R_a."""
        m = self.motor
        return self.gear_ratio * m.cm_nm_per_a * self.supply_v / m.ra_ohm

    @property
    def no_load_rate_rad_s(self) -> float:
        """Surface rate at full supply with no load, where back-EMF eats the whole supply."""
        return self.supply_v / (self.motor.ce_v_s_per_rad * self.gear_ratio)

    @property
    def mechanical_time_constant_s(self) -> float:
        """R_a J_eq / (C_e C_m): the motor's speed time constant with the armature shorted."""
        m = self.motor
        return m.ra_ohm * self.equivalent_inertia_kgm2 / (m.ce_v_s_per_rad * m.cm_nm_per_a)


# --------------------------------------------------------------------------------------------
# The actuators file
# --------------------------------------------------------------------------------------------

PID_KEYS = ("kp_v_per_rad", "ki_v_per_rad_s", "kd_v_s_per_rad", "derivative_tau_s")


class _GainLeftOut:
    """Stands in for a PID key left out while others were given, so the error is reported at
    that key's own path."""


def _gain_given(v: Any) -> Any:
    if isinstance(v, _GainLeftOut):
        raise PydanticCustomError("pid_keys", "missing (give all four PID keys or none)")
    return v


_OptionalKp = Annotated[Kp | None, BeforeValidator(_gain_given)]
_OptionalKi = Annotated[Ki | None, BeforeValidator(_gain_given)]
_OptionalKd = Annotated[Kd | None, BeforeValidator(_gain_given)]
_OptionalTau = Annotated[DerivativeTau | None, BeforeValidator(_gain_given)]


def _gain_field(name: str) -> Any:
    return Field(None, description=_DESCRIPTIONS[name] + " Default: sized by suggest_gains.")


class SurfaceSpec(StrictModel):
    """One surface's servo in the actuators file; without PID keys, ``suggest_gains`` sizes
    them for this surface."""

    gear_ratio: GearRatio = _described("gear_ratio")
    inductance_h: Inductance = _described("inductance_h")
    surface_inertia_kgm2: SurfaceInertia = _described("surface_inertia_kgm2")
    supply_v: SupplyVoltage = _described("supply_v")
    travel_deg: Annotated[Quantity, _Range(lo=0.0, lo_open=True, hi=90.0, unit="deg")] = Field(
        description="Travel each side of neutral, to the stops [deg]."
    )
    kp_v_per_rad: _OptionalKp = _gain_field("kp_v_per_rad")
    ki_v_per_rad_s: _OptionalKi = _gain_field("ki_v_per_rad_s")
    kd_v_s_per_rad: _OptionalKd = _gain_field("kd_v_s_per_rad")
    derivative_tau_s: _OptionalTau = _gain_field("derivative_tau_s")

    @model_validator(mode="before")
    @classmethod
    def _all_gains_or_none(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        given = [k for k in PID_KEYS if k in data]
        if not given or len(given) == len(PID_KEYS):
            return data
        return {**data, **{k: _GainLeftOut() for k in PID_KEYS if k not in data}}

    @property
    def has_gains(self) -> bool:
        return self.kp_v_per_rad is not None


Surfaces = create_model(  # type: ignore[call-overload]
    "Surfaces",
    __base__=StrictModel,
    __doc__="One servo per control surface, every surface given.",
    **{name: (Annotated[SurfaceSpec, Block], Field(description=f"The {name} servo."))
       for name in SURFACES},
)


class ActuatorsFile(StrictModel):
    """``aircraft/NAME/actuators.yaml``: the motor shared by every surface, and each servo."""

    model_config = {"title": "ucav-jsb actuators file"}

    motor: Annotated[MotorConstants, Block] = Field(
        default_factory=MotorConstants,  # type: ignore[arg-type]
        description="Motor constants; omitted keys take the paper's measured values.",
    )
    surfaces: Annotated[Surfaces, Block] = Field(  # type: ignore[valid-type]
        description="One servo per control surface."
    )


def actuators_json_schema() -> dict[str, Any]:
    """JSON Schema of the actuators file."""
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            **ActuatorsFile.model_json_schema()}
