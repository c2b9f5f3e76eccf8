"""The flight computer's control side: the control-effectiveness matrix B from the onboard
model of the aircraft (its design aerodynamics, never the plant), the constrained
allocation that turns the control law's virtual demands into surface commands through it,
and the generic flight-control law (``control.law: generic``) whose demands it allocates.

Behind the same wall as ``ucav_jsb.detector``: imports nothing of the simulation,
configuration or results side (no jsbsim, no airframe, no scoring); tests check that."""

from __future__ import annotations

import importlib
from typing import Any

# Loaded on first use, so importing the package compiles and parses nothing.
_LAZY = {"WlsAllocator": "allocation", "wls_alloc": "allocation",
         "step_limits": "allocation", "step_box": "allocation", "attainable": "allocation",
         "ControlEffectiveness": "effectiveness", "Controllability": "effectiveness",
         "controllability_of": "effectiveness", "EffectivenessError": "effectiveness",
         "GenericLaw": "law", "LawSchedule": "law", "LawPoint": "law"}

__all__ = list(_LAZY)


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value
