"""Detector settings (the scenario's `detector:` block).

Defaults are the paper's: a value is accepted once it changed by no more than 6 % over two
consecutive 0.4 s windows, and accepted values are graded in 10 % steps.

A pydantic model on the neutral field types (``ucav_jsb.fields``): the detector imports
nothing of the configuration side, which turns validation errors into key-path messages.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ucav_jsb.fields import Block, Integer, Quantity, StrictModel, SurfaceName, _Range

METHODS = ("paper", "robust", "motion", "fused", "none")

_ModelScale = Annotated[Quantity, _Range(0.2, 5.0)]


class ModelError(StrictModel):
    """Deliberate onboard-model mismatch: the detector's hinge moments are scaled by
    hinge_scale and its motor torque constant by motor_scale (1.0 = a perfect model)."""

    hinge_scale: _ModelScale = Field(
        1.0, description="Factor on the onboard hinge-moment model [-]; 1 = the design tables."
    )
    motor_scale: _ModelScale = Field(
        1.0, description="Factor on the onboard motor torque constant [-]; 1 = the design value."
    )


class RobustConfig(StrictModel):
    """Settings of `method: robust` (ignored by `paper`): in-flight calibration of each
    surface's healthy current ratio, a CUSUM change test, a noise-sized acceptance test and
    saturation gating (README, "The detector")."""

    calibration_s: Annotated[Quantity, _Range(0.1, 60.0, unit="s")] = Field(
        1.0, description="Observable flight time that learns each surface's healthy line "
        "(measured = a model + b + c friction current) before any diagnosis [s], 0.1 to 60."
    )
    calibration_tau_s: Annotated[Quantity, _Range(0.5, 1000.0, unit="s")] = Field(
        10.0, description="Memory with which the calibrated line keeps learning on a quiet, "
        "undamaged surface after calibration [s], 0.5 to 1000."
    )
    calibration_drift: Annotated[Quantity, _Range(0.0, 0.5)] = Field(
        0.03, description="Largest relative drift of the calibrated line's prediction at the "
        "calibration's mean load from its first value (so a slow degradation is not "
        "swallowed) [-], 0 to 0.5."
    )
    calibration_bound: Annotated[Quantity, _Range(0.0, 0.9)] = Field(
        0.4, description="The calibrated slope is clamped to 1 +- this: the largest model "
        "error believed (0.3 clamped a flown aileron of hinge scale 0.67, a 3.3 sigma draw of "
        "sweep_healthy's N(1, 0.1), and graded it 0.1), and the most of a pre-calibration "
        "damage it can absorb [-], 0 to 0.9."
    )
    scale_prior_sd: Annotated[Quantity, _Range(0.001, 1.0)] = Field(
        0.15, description="Prior standard deviation of the onboard model's multiplicative "
        "error (hinge table, torque constant, q-bar), the slope of the calibrated line "
        "measured = a model + b, a ~ N(1, this^2) [-], 0.001 to 1."
    )
    offset_prior_nm: Annotated[Quantity, _Range(0.001, 100.0, unit="N m")] = Field(
        2.0, description="Prior standard deviation of the additive error b (a rigging or tab "
        "hinge offset, which damage does not scale; a current-sensor or potentiometer offset), "
        "as a hinge moment at the surface [N m], 0.001 to 100. With little excitation the "
        "calibration keeps the slope near the model's and the offset takes the difference."
    )
    friction_prior_nm: Annotated[Quantity, _Range(0.0001, 10.0, unit="N m")] = Field(
        0.03, description="Prior standard deviation of the servo shaft's Coulomb friction, "
        "motor side, which the onboard model lacks: the calibrated line carries a term c "
        "tanh(delta' / 0.3 deg/s) for it (current in the direction of motion) [N m], "
        "0.0001 to 10."
    )
    resolve_step: Annotated[Quantity, _Range(0.01, 1.0)] = Field(
        0.1, description="Step of the failure rate a surface must resolve with its usual "
        "change test: while 3 sigma of its measured estimate noise exceeds this, only a "
        "change of twice the allowance is decided [-], 0.01 to 1."
    )
    cusum_drift: Annotated[Quantity, _Range(0.0, 0.5)] = Field(
        0.03, description="CUSUM allowance on the relative deviation of the estimate from "
        "its reference (floor; 3 sigma of the measured deviation noise when larger) [-], "
        "0 to 0.5."
    )
    cusum_threshold_s: Annotated[Quantity, _Range(0.0001, 1.0, unit="s")] = Field(
        0.01, description="CUSUM alarm level, in deviation x seconds [s], 0.0001 to 1."
    )
    accept_s: Annotated[Quantity, _Range(0.005, 2.0, unit="s")] = Field(
        0.04, description="Shortest time the estimate must stay inside the acceptance band "
        "before a detected change is graded (longer when its noise asks for it, see "
        "accept_tau_s) [s], 0.005 to 2."
    )
    accept_band: Annotated[Quantity, _Range(0.001, 0.5)] = Field(
        0.015, description="Half-width of the acceptance band about the stretch's own mean "
        "(floor; 3 sigma of the measured estimate noise when larger) [-], 0.001 to 0.5."
    )
    accept_tau_s: Annotated[Quantity, _Range(0.001, 1.0, unit="s")] = Field(
        0.02, description="Correlation time of the estimate's noise that sizes the acceptance "
        "time: a stretch must last at least accept_tau_s (3 sigma / accept_margin)^2 (at most "
        "1 s), so its mean is within accept_margin at 3 sigma [s], 0.001 to 1."
    )
    accept_margin: Annotated[Quantity, _Range(0.001, 0.5)] = Field(
        0.03, description="Error of the accepted mean allowed at 3 sigma of its noise (sizes "
        "the acceptance time with accept_tau_s) [-], 0.001 to 0.5."
    )
    accept_drift: Annotated[Quantity, _Range(0.001, 0.5)] = Field(
        0.03, description="Largest least-squares drift (slope x length) of an accepted "
        "stretch (floor; 2 sigma of the measured estimate noise when larger): the slow end of "
        "a transient is not level [-], 0.001 to 0.5."
    )
    estimator_tau_s: Annotated[Quantity, _Range(0.001, 5.0, unit="s")] = Field(
        0.03, description="Memory of the fast least-squares estimate [s], 0.001 to 5."
    )
    stop_margin_deg: Annotated[Quantity, _Range(0.0, 10.0, unit="deg")] = Field(
        1.0, description="A surface within this of its travel stop is not diagnosed [deg], "
        "0 to 10."
    )
    voltage_fraction: Annotated[Quantity, _Range(0.1, 1.0)] = Field(
        0.9, description="A loop whose estimated voltage R_a I + C_e N delta' exceeds this "
        "fraction of its supply is saturated and not diagnosed [-], 0.1 to 1."
    )
    suspect_grade: Literal["design", "withhold"] = Field(
        "design", description="A surface whose calibration is suspect (its slope off the "
        "design model's by calibration_bound or by 3 scale_prior_sd, or a step in the "
        "calibration's first half: calibration_suspect in the outputs): 'design', graded from "
        "the design model (the paper's estimate), the priors' 3 sigma its change test's "
        "allowance; 'withhold', no diagnosis from its current."
    )
    no_authority: bool = Field(
        True, description="A surface whose current carries no hinge load (the fault "
        "isolation's floating test, or an accepted failure rate of 0.96 or more) is named "
        "no_authority, with both candidate kinds (floating, loss): the current cannot tell a "
        "floating surface from a loss of all of it, and to the allocator both leave the "
        "surface no authority. false: named floating, as the paper method does."
    )
    gate_holdoff_s: Annotated[Quantity, _Range(0.0, 5.0, unit="s")] = Field(
        0.3, description="Time a surface stays gated after leaving a stop or a voltage "
        "saturation, while the filters forget it [s], 0 to 5."
    )


class MotionConfig(StrictModel):
    """Settings of `method: motion` (ignored by the others): each surface's effectiveness k
    from the moment equations with the onboard aerodynamic model, by exponentially weighted
    least squares that forgets towards a prior (ucav_jsb.detector.motion); its f = 1 - k is
    graded by the paper's stability rule (window_s, max_change, block_samples, grade_step,
    hysteresis)."""

    filter_hz: Annotated[Quantity, _Range(0.5, 100.0, unit="Hz")] = Field(
        10.0, description="Cut-off of the identical second-order low-pass on the gyro rates "
        "(whose filtered derivative is the angular acceleration) and on every moment of the "
        "equation [Hz], 0.5 to 100."
    )
    estimator_tau_s: Annotated[Quantity, _Range(0.001, 10.0, unit="s")] = Field(
        0.5, description="Memory of the weighted least squares: data older than this weigh "
        "1/e, and the prior regains that weight [s], 0.001 to 10."
    )
    prior_sd: Annotated[Quantity, _Range(0.01, 10.0)] = Field(
        0.5, description="Prior standard deviation of each surface's effectiveness about 1 "
        "(healthy): what the estimate returns to where the motion tells nothing [-], "
        "0.01 to 10."
    )
    observable_sd: Annotated[Quantity, _Range(0.001, 1.0)] = Field(
        0.05, description="A surface is observable while the posterior standard deviation of "
        "its effectiveness is at most this (a surface that does not move, or moves only "
        "together with another, is not) [-], 0.001 to 1."
    )
    position_sd_deg: Annotated[Quantity, _Range(0.0, 5.0, unit="deg")] = Field(
        0.1, description="Standard deviation of a measured deflection's error (a "
        "potentiometer's offset): the error it makes of a surface's moment, relative to the "
        "moment, adds to the estimate's variance, so a surface held near zero is not "
        "graded on its offset [deg], 0 to 5."
    )
    noise_tau_s: Annotated[Quantity, _Range(0.01, 100.0, unit="s")] = Field(
        1.0, description="Memory of each axis's residual variance, which weighs the axes "
        "[s], 0.01 to 100."
    )
    warmup_s: Annotated[Quantity, _Range(0.0, 60.0, unit="s")] = Field(
        0.5, description="Time that learns the residual variance before any estimate or "
        "diagnosis [s], 0 to 60."
    )
    change_gate: Annotated[Quantity, _Range(2.0, 1000.0)] = Field(
        6.0, description="A residual beyond this many of its axis's standard deviations "
        "means the motion no longer fits the estimate (a hit): the surface whose moment best "
        "explains the residual loses what was learnt of it, back to the prior, and follows "
        "the new data; the others keep theirs [-], 2 to 1000."
    )
    noise_floor_rad_s2: Annotated[Quantity, _Range(1e-9, 10.0, unit="rad/s^2")] = Field(
        1e-4, description="Floor of each axis's residual standard deviation, in angular "
        "acceleration [rad/s^2], 1e-9 to 10."
    )


class ProbeConfig(StrictModel):
    """Active probing (off unless given): the flight computer adds A sin(2 pi f t) to the
    command of each listed surface while the detector finds its hinge current below the
    gate, so its hinge moment, which depends on its own deflection, becomes measurable."""

    amplitude_deg: Annotated[Quantity, _Range(0.0, 5.0, unit="deg")] = Field(
        1.0, description="Amplitude of the zero-mean excitation added to the command [deg], "
        "0 to 5."
    )
    frequency_hz: Annotated[Quantity, _Range(0.1, 20.0, unit="Hz")] = Field(
        2.0, description="Its frequency [Hz], 0.1 to 20 (keep it inside the servo's ~8.7 Hz "
        "bandwidth and the detector's filter_hz)."
    )
    surfaces: list[SurfaceName] | None = Field(
        None, description="Surfaces that may be probed, by the aircraft's names (default: "
        "with when 'light_load', those its surfaces.yaml declares with axis yaw, the ucav's "
        "rudder: they carry almost no hinge load in coordinated flight; with when 'always', "
        "every surface)."
    )
    roll_pairs: Literal["in_phase", "antiphase"] = Field(
        "in_phase", description="How a left/right pair on the roll axis is probed: "
        "'in_phase' (both trailing edges down together: their rolling moments cancel, a "
        "flap-like input the elevators trim out); 'antiphase', a roll input (measured with "
        "scripts/probe_cost.py, 0.4 deg at 2 Hz on elevators and ailerons: 0.13 deg of bank, "
        "1.6 deg/s) whose yaw the rudder's damper and turn coordination answer, so an "
        "unprobed rudder's command moves too and a jam on it is seen sooner (the jam probe "
        "of sweep_faults_probe.yaml). Pitch pairs are always probed in antiphase."
    )
    grade_from_slope: bool = Field(
        True, description="Method robust: a probed surface waits, after an alarm, for the "
        "post-change slope of measured on model current and is graded from it (the share left "
        "whatever part of the calibrated offset the hit scales). false: graded from the ratio "
        "as an unprobed surface; the jam probe's choice, because under a single-tone probe a "
        "floating surface's missing inertia and a weak winding's extra inertial current are "
        "collinear with the probe's hinge swing and read as slope (measured on "
        "sweep_faults_probe with method robust: 8 floating ailerons and 3 weak windings "
        "graded a loss)."
    )
    when: Literal["light_load", "always"] = Field(
        "light_load", description="'light_load': probe a listed surface only while its hinge "
        "current stays below the gate (with the robust method: also while its estimate does "
        "not resolve a step); 'always': a continuous excitation of every listed surface, so a "
        "surface jammed where the command rests is seen within a fraction of a period (a jam "
        "shows only once the command moves away from it)."
    )


class DetectorConfig(StrictModel):
    """The detector's settings. The method defaults to 'robust' (faster and fewer wrong grades
    than the paper's on the reference sweeps: the Results page); the paper method's own fields
    default to the paper's values (or ours where the paper gives none)."""

    method: Literal[METHODS] = Field(  # type: ignore[valid-type]
        "robust", description="'paper': the paper's current-ratio estimate; 'robust': the same "
        "estimate against an in-flight calibration, with a change test and saturation "
        "gating; 'motion': each surface's effectiveness from the aircraft's motion (rate "
        "gyro, air data, deflections, the onboard aerodynamic model; no current), graded by "
        "the paper's stability rule; 'fused': robust and motion together, per surface the "
        "robust method's diagnosis while its current resolves a grade step and the motion "
        "method's where it does not and the motion is observable "
        "(ucav_jsb.detector.fused); 'none': no detector."
    )
    qbar_source: Literal["isa", "pitot"] = Field(
        "isa", description="Dynamic pressure of the onboard model: 'isa', the standard day's "
        "density at the measured altitude times the measured true airspeed squared (off by "
        "about -Delta T / T on a non-standard day); 'pitot', from the measured static and total "
        "pressure (compressible relation, independent of the day's temperature)."
    )
    window_s: Annotated[Quantity, _Range(0.01, 10.0, unit="s")] = Field(
        0.4, description="Length of each of the two consecutive stability windows [s]."
    )
    max_change: Annotated[Quantity, _Range(0.0, 1.0)] = Field(
        0.06, description="Allowed change of the estimate within/between the windows [-]."
    )
    grade_step: Annotated[Quantity, _Range(0.01, 0.5)] = Field(
        0.1, description="Step of the graded failure-rate output [-]."
    )
    hysteresis: Annotated[Quantity, _Range(0.0, 0.25)] = Field(
        0.02, description="Margin beyond half a grade step before the graded output moves [-]."
    )
    filter_hz: Annotated[Quantity, _Range(0.5, 200.0, unit="Hz")] = Field(
        5.0,
        description="Cut-off of the identical low-pass on measured and model current and on "
        "the deflection [Hz].",
    )
    filter_order: Literal[2, 4] = Field(
        2, description="Low-pass order: 2, or 4 (two sections in cascade, so delta'' noise "
        "rolls off) [-]."
    )
    estimator_tau_s: Annotated[Quantity, _Range(0.001, 5.0, unit="s")] = Field(
        0.05, description="Memory of the exponentially weighted least squares [s]."
    )
    min_current_a: Annotated[Quantity, _Range(0.0, 10.0, unit="A")] = Field(
        0.02, description="Model-current RMS below which the surface is unobservable [A]."
    )
    block_samples: Annotated[Integer, _Range(1, 1000)] = Field(
        10, description="Stability is checked every this many samples [-]."
    )
    robust: Annotated[RobustConfig, Block] = Field(
        default_factory=RobustConfig,  # type: ignore[arg-type]
        description="Settings of method 'robust' and of the current part of 'fused' "
        "(window_s, max_change, block_samples and estimator_tau_s are the paper's and do not "
        "apply to it).",
    )
    motion: Annotated[MotionConfig, Block] = Field(
        default_factory=MotionConfig,  # type: ignore[arg-type]
        description="Settings of method 'motion' and of the motion part of 'fused' (it "
        "reads no current: filter_hz, "
        "filter_order, estimator_tau_s, min_current_a and model_error are the current "
        "methods' and do not apply to it).",
    )
    probe: Annotated[ProbeConfig, Block] | None = Field(
        None, description="Active probing of lightly loaded surfaces (default: off)."
    )
    model_error: Annotated[ModelError, Block] = Field(
        default_factory=ModelError,  # type: ignore[arg-type]
        description="Deliberate onboard-model mismatch (default: none).",
    )

    @model_validator(mode="after")
    def _probe_needs_a_current_method(self) -> DetectorConfig:
        if self.method == "motion" and self.probe is not None:
            raise ValueError("probe is not available with method 'motion' (it gates and "
                             "grades the probe from the hinge current); remove detector.probe "
                             "or choose method paper or robust")
        return self
