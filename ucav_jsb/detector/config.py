"""Detector settings (the scenario's `detector:` block).

Defaults are the paper's: a value is accepted once it changed by no more than 6 % over two
consecutive 0.4 s windows, and accepted values are graded in 10 % steps.

A pydantic model on the neutral field types (``ucav_jsb.fields``): the detector imports
nothing of the configuration side, which turns validation errors into key-path messages.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from ucav_jsb.fields import Block, Integer, Quantity, StrictModel, _Range

METHODS = ("paper", "none")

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


class DetectorConfig(StrictModel):
    """The detector's settings; every field has the paper's value (or ours) as default."""

    method: Literal[METHODS] = Field(  # type: ignore[valid-type]
        "paper", description="'paper': the paper's current-ratio estimate; 'none': no detector."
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
    model_error: Annotated[ModelError, Block] = Field(
        default_factory=ModelError,  # type: ignore[arg-type]
        description="Deliberate onboard-model mismatch (default: none).",
    )

