"""The flight computer's side: from sampled current, deflection and flight state alone, how
much of each surface is gone. It produces estimates, grades and observability flags; scoring
them against the truth is the business of whoever runs the simulation.

Imports nothing of the simulation, configuration or results side (no jsbsim, no airframe, no
actuator physics, no sensors, no scoring); tests check that."""

from __future__ import annotations

import importlib
from typing import Any

from .config import DetectorConfig, ModelError
from .jitcache import drop_stale_cache

drop_stale_cache()

__all__ = ["DetectorConfig", "ModelError", "FailureDetector",
           "OnboardModel", "isa", "isa_density"]

# Loaded on first use: the scenario reads DetectorConfig, and validating a file should not pay
# for the estimator's numba and scipy (about 0.3 s).
_LAZY = {"FailureDetector": "estimator", "OnboardModel": "model", "isa": "isa",
         "isa_density": "isa"}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = importlib.import_module(f".{_LAZY[name]}", __name__)
    # Bind every name that module provides: importing ``.isa`` set ``isa`` to the submodule,
    # and the package's ``isa`` is the function.
    for key, source in _LAZY.items():
        if source == _LAZY[name]:
            globals()[key] = getattr(module, key)
    return globals()[name]
