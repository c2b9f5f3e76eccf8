"""The flight computer's side: from sampled current, deflection and flight state alone, how
much of each surface is gone. It produces estimates, grades and observability flags; scoring
them against the truth is the business of whoever runs the simulation.

Imports nothing of the simulation, configuration or results side (no jsbsim, no airframe, no
actuator physics, no sensors, no scoring); tests check that."""

from __future__ import annotations

from .config import DetectorConfig, ModelError
from .estimator import FailureDetector
from .isa import isa, isa_density
from .model import OnboardModel

__all__ = ["DetectorConfig", "ModelError", "FailureDetector",
           "OnboardModel", "isa", "isa_density"]
