"""Holding simulated time to the wall clock.

Simulated time since the anchor may never exceed wall time since the anchor x speed: before a
state is handed on, the loop sleeps until its wall time. Falling behind is not made up at any
cost: behind by more than ``max_behind_s`` of wall time (the machine cannot keep up, or it
stalled), the clock is re-anchored at the present and the slip counted, so the flight never
races. A pause re-anchors too (``anchor`` on resume): paused wall time is simply not flown.
"""

from __future__ import annotations

import time
from array import array
from collections.abc import Callable

from ucav_jsb.fields import require_positive

DEFAULT_MAX_BEHIND_S = 0.1


class Pacer:
    """``wait(sim_s)`` before each state is handed on; ``lag_s`` keeps every step's lag
    (simulated minus wall time x speed since the anchor: 0 or negative, in simulated s)."""

    def __init__(self, speed: float, max_behind_s: float = DEFAULT_MAX_BEHIND_S,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep):
        self.speed = require_positive("speed", speed)
        self.max_behind_s = require_positive("max_behind_s", max_behind_s)
        self._clock = clock
        self._sleep = sleep
        self._sim0 = 0.0
        self._wall0 = clock()
        self.slips = 0
        self.lag_s = array("d")

    def anchor(self, sim_s: float) -> None:
        """From now on, sim_s is due now."""
        self._sim0 = sim_s
        self._wall0 = self._clock()

    def wait(self, sim_s: float) -> float:
        """Sleep until sim_s is due; returns (and records) the lag."""
        due = self._wall0 + (sim_s - self._sim0) / self.speed
        now = self._clock()
        if now < due:
            self._sleep(due - now)
            now = self._clock()
        lag = (sim_s - self._sim0) - (now - self._wall0) * self.speed
        self.lag_s.append(lag)
        if -lag > self.max_behind_s * self.speed:
            self.anchor(sim_s)
            self.slips += 1
        return lag

    def stats(self) -> dict[str, float | int | None]:
        """Lag percentiles in ms of simulated time, and the slips."""
        n = len(self.lag_s)
        if n == 0:
            return {"steps": 0, "lag_p50_ms": None, "lag_p99_ms": None, "lag_max_ms": None,
                    "ahead_max_ms": None, "slips": self.slips}
        import numpy as np

        behind = -np.frombuffer(self.lag_s, dtype=float) * 1e3
        p50, p99 = np.percentile(behind, [50.0, 99.0])
        return {"steps": n, "lag_p50_ms": float(p50), "lag_p99_ms": float(p99),
                "lag_max_ms": float(behind.max()), "ahead_max_ms": float(max(0.0, -behind.min())),
                "slips": self.slips}


__all__ = ["Pacer", "DEFAULT_MAX_BEHIND_S"]
