"""Setpoint profiles: pure functions of time for the flight-control law's commands.

A profile maps times (s) to setpoints in the unit the user wrote (degrees for attitudes and
heading, m/s for airspeed); the caller converts. ``values(t)`` is vectorised: the lockstep
evaluates a whole run's setpoints once before it flies.

Conventions shared by the periodic kinds (square, sine): before ``start_s`` the profile sits
at ``offset``; from ``start_s`` on it oscillates about ``offset``. Edges belong to the later
segment (a step at ``at_s`` already has its new value at ``t == at_s``).

This module knows nothing about YAML or validation; ``ucav_jsb.config.scenario`` checks the numbers
and builds these objects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

TWO_PI = 2.0 * math.pi

PROFILE_KINDS: tuple[str, ...] = ("constant", "step", "square", "sine", "doublet")


@runtime_checkable
class Profile(Protocol):
    """What the co-simulation needs from a setpoint profile."""

    def values(self, t: np.ndarray) -> np.ndarray:
        """The setpoint at each time in ``t``."""
        ...

    def bounds(self) -> tuple[float, float]:
        """The smallest and largest value the profile ever takes (for range checks)."""
        ...


def _as_float_array(t: np.ndarray) -> np.ndarray:
    return np.asarray(t, dtype=float)


@dataclass(frozen=True, slots=True)
class Constant:
    level: float

    def values(self, t: np.ndarray) -> np.ndarray:
        return np.full_like(_as_float_array(t), self.level)

    def bounds(self) -> tuple[float, float]:
        return (self.level, self.level)


@dataclass(frozen=True, slots=True)
class Step:
    """``initial`` before ``at_s``, ``level`` from ``at_s`` on."""

    level: float
    at_s: float
    initial: float = 0.0

    def values(self, t: np.ndarray) -> np.ndarray:
        t = _as_float_array(t)
        return np.where(t >= self.at_s, self.level, self.initial)

    def bounds(self) -> tuple[float, float]:
        return (min(self.level, self.initial), max(self.level, self.initial))


@dataclass(frozen=True, slots=True)
class _Periodic:
    """The periodic kinds' shared shape: ``offset`` before ``start_s``, then a wave of
    ``amplitude`` about ``offset``."""

    amplitude: float
    period_s: float
    offset: float = 0.0
    start_s: float = 0.0

    def bounds(self) -> tuple[float, float]:
        a = abs(self.amplitude)
        return (self.offset - a, self.offset + a)


@dataclass(frozen=True, slots=True)
class Square(_Periodic):
    """``offset + amplitude`` for the first half period after ``start_s``, then ``offset -
    amplitude`` for the second half, repeating; ``offset`` before ``start_s``."""

    def values(self, t: np.ndarray) -> np.ndarray:
        t = _as_float_array(t)
        phase = np.mod((t - self.start_s) / self.period_s, 1.0)
        wave = np.where(phase < 0.5, self.amplitude, -self.amplitude)
        return np.where(t < self.start_s, self.offset, self.offset + wave)


@dataclass(frozen=True, slots=True)
class Sine(_Periodic):
    """``offset`` before ``start_s``; ``offset + amplitude*sin(2*pi*(t - start_s)/period_s)``
    from ``start_s`` on (so the profile is continuous at the start)."""

    def values(self, t: np.ndarray) -> np.ndarray:
        t = _as_float_array(t)
        wave = self.amplitude * np.sin(TWO_PI * (t - self.start_s) / self.period_s)
        return np.where(t < self.start_s, self.offset, self.offset + wave)


@dataclass(frozen=True, slots=True)
class Doublet:
    """``offset + amplitude`` on [at_s, at_s + width_s), ``offset - amplitude`` on
    [at_s + width_s, at_s + 2*width_s), ``offset`` otherwise."""

    amplitude: float
    at_s: float
    width_s: float
    offset: float = 0.0

    def values(self, t: np.ndarray) -> np.ndarray:
        dt = _as_float_array(t) - self.at_s
        out = np.full_like(dt, self.offset)
        out[(dt >= 0.0) & (dt < self.width_s)] += self.amplitude
        out[(dt >= self.width_s) & (dt < 2.0 * self.width_s)] -= self.amplitude
        return out

    def bounds(self) -> tuple[float, float]:
        a = abs(self.amplitude)
        return (self.offset - a, self.offset + a)
