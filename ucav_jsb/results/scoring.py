"""Scoring a run: per damage event, what the detector said and when; and its false alarms.

Rules (documented in the README):
- detection time: from the damage to the first graded output for that surface after it
  (within 5 s, and before the next damage on the same surface);
- `detected` when that grade is the nearest grade step to the true failure rate (either
  neighbour when the truth lies on a half step), `wrong_grade` otherwise;
- `missed` when no output came within 5 s, `unobservable` when none came and the surface
  was observable (enough hinge load to estimate) for less than half of those 5 s;
- a false alarm is any graded output that changes a surface's grade without a damage event
  on that surface in the previous 5 s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ucav_jsb.surfaces import SURFACES

DETECTION_WINDOW_S = 5.0


def expected_grades(failure_rate: float, step: float) -> set[float]:
    x = failure_rate / step
    lo = math.floor(x + 1e-9)
    if abs(x - lo - 0.5) < 1e-6:
        return {round(lo * step, 10), round((lo + 1) * step, 10)}
    return {round(math.floor(x + 0.5) * step, 10)}


def score_events(events: list[dict[str, Any]], outputs: list[tuple[float, int, float, float]],
                 step: float, observable: dict[str, tuple[np.ndarray, np.ndarray]] | None = None
                 ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Returns (events with outcome fields, false_alarms)."""
    scored = []
    for n, ev in enumerate(events):
        s = ev["surface"]
        si = SURFACES.index(s)
        t0 = ev["at_s"]
        later = [e["at_s"] for e in events[n + 1:] if e["surface"] == s and e["at_s"] > t0]
        t_end = min([t0 + DETECTION_WINDOW_S] + later)
        grade_before = 0.0
        for t, i, _, g in outputs:
            if i == si and t <= t0:
                grade_before = g
        first = next(((t, v, g) for t, i, v, g in outputs if i == si and t0 < t <= t_end),
                     None)
        exp = expected_grades(ev["failure_rate"], step)
        out = dict(ev)
        out["expected_grade"] = sorted(exp)
        if first is not None:
            t, v, g = first
            out.update(detected_grade=round(g, 10), detected_failure_rate=v,
                       detection_time_s=t - t0,
                       outcome="detected" if round(g, 10) in exp else "wrong_grade")
        else:
            frac = None
            if observable is not None and s in observable:
                tt, ob = observable[s]
                m = (tt > t0) & (tt <= t_end)
                frac = float(np.mean(ob[m] > 0.5)) if np.any(m) else 0.0
            out.update(detected_grade=None, detected_failure_rate=None, detection_time_s=None)
            if round(grade_before, 10) in exp:
                out["outcome"] = "detected"  # the held grade was already right
                out["detected_grade"] = round(grade_before, 10)
            elif frac is not None and frac < 0.5:
                out["outcome"] = "unobservable"
            else:
                out["outcome"] = "missed"
            out["observable_fraction"] = frac
        scored.append(out)
    false_alarms = []
    for t, i, v, g in outputs:
        s = SURFACES[i]
        if not any(e["surface"] == s and t - DETECTION_WINDOW_S <= e["at_s"] <= t
                   for e in events):
            false_alarms.append({"surface": s, "time_s": t, "grade": round(g, 10),
                                 "failure_est": v})
    return scored, false_alarms


def score_run(result, outputs, config) -> None:
    """Fill result.events with outcomes and result.extra with false alarms and outputs."""
    obs = {}
    if len(result.data):
        t = result["time_s"]
        for s in SURFACES:
            col = f"{s}_observable"
            if col in result.columns:
                obs[s] = (t, result[col])
    # outputs after the end of the record (a failed run) are dropped with it
    end = result.data[-1, 0] if len(result.data) else 0.0
    outputs = [o for o in outputs if o[0] <= end + 1e-9]
    result.events, fa = score_events(result.events, outputs, config.grade_step, obs)
    result.extra["false_alarms"] = fa
    result.extra["detector_outputs"] = [
        {"time_s": t, "surface": SURFACES[i], "failure_est": v, "grade": round(g, 10)}
        for t, i, v, g in outputs]
    result.extra["detector"] = config.model_dump(mode="json")
