"""Scoring a run strictly: per damage event, what the detector said and when, judged against
the truth; and its false alarms. The detector's own gates and settings decide nothing here.

Rules (documented in the README, a test per rule in tests/test_metrics.py):

- An event's *window* runs from the damage to 5 s later, the next damage on the same
  surface or the fault's ``end_s``, whichever is first. Its *first output* is the first
  diagnosis change (kind or, for loss, grade) on that surface inside the window.
- An event has a ``kind`` (default ``loss``). A loss event's right output is kind loss (or
  none, at grade 0) with the nearest grade step to the true failure rate (either neighbour
  when the truth lies on a half step); any other kind's right output names that kind.
  ``no_authority`` (the detector's class for a surface whose current shows no hinge load,
  with the candidates floating and loss) is right for a floating event and for a loss whose
  right grade is within one grade step of 1: to the allocator both are a surface with no
  authority left, which it takes out of the allocation.
- The detection time runs from the damage to the first output in the window that is right
  (None when none is); ``first_output_s`` to the first output, right or not;
  ``kind_time_s`` to the first output that names the event's kind (for loss: kind loss,
  whatever the grade).
- First output right and no further change on that surface until its next event (or the end
  of the record): ``detected``. First right, later changed: ``unstable`` (the paper asks for
  the right output "once in place"). First output of a loss event with kind loss (or none)
  but a wrong grade: ``wrong_grade``; first output naming another kind than the event's:
  ``wrong_kind``. Every change after the first output up to the next event is a *regrade*
  (``regrades`` counts them).
- No output in the window: ``below_resolution`` when the event is a loss and the grade
  already held is a right grade (e.g. f = 0.04 on a healthy surface: nothing to report);
  ``unobservable`` when, for loss and motor, the *true* hinge current |H|/(N C_m) had a
  running RMS below 20 mA for more than half of the flown window (the surface carried too
  little load for any current-based detector), or, for stuck, hardover and floating, the
  true tracking error |delta_cmd - delta| (command clipped to the travel) stayed below 1 deg
  over the window (a surface that stays where the command wants it looks healthy to any
  detector); ``missed`` otherwise (an oscillatory fault is never unobservable).
- ``not_flown``: the event was scheduled but the record ended at or before it (the run failed
  first). Left out of every rate, like ``below_resolution``.
- A false alarm is a diagnosis change on a surface that no event owns: before the
  surface's first damage, on an undamaged surface, or after a window that had no first
  output.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ucav_jsb.faults import DIAGNOSIS_CODE, DIAGNOSIS_KINDS, FAULT_CODE

DETECTION_WINDOW_S = 5.0
# The truth's observability test: a running RMS of the true hinge current over this window,
# below this level, for more than this fraction of the event window.
TRUTH_RMS_WINDOW_S = 0.5
TRUTH_MIN_CURRENT_A = 0.02
TRUTH_UNOBSERVABLE_FRACTION = 0.5

# Kinds a current-based test can only see under hinge load, and kinds seen in the tracking:
# a jam, a runaway or a floating surface shows only once the command is away from where the
# surface is (a surface jammed where the command stays is, to every detector, healthy).
LOAD_KINDS = ("loss", "motor")
TRACKING_KINDS = ("stuck", "hardover", "floating")
TRUTH_MIN_ERROR_DEG = 1.0

OUTCOMES = ("detected", "unstable", "wrong_grade", "wrong_kind", "missed", "unobservable",
            "below_resolution", "not_flown")
# Outcomes that count in detection rates and detection-time statistics.
FLOWN_OUTCOMES = ("detected", "unstable", "wrong_grade", "wrong_kind", "missed",
                  "unobservable")

_NO_AUTHORITY = DIAGNOSIS_CODE["no_authority"]


def no_authority_right(kind: str, expected: set[float], step: float) -> bool:
    """Whether a no_authority diagnosis is right for an event of ``kind`` whose right grades
    (a loss) are ``expected``: floating, or a loss within one grade step of all of it."""
    if kind == "floating":
        return True
    return kind == "loss" and bool(expected) and max(expected) >= 1.0 - step - 1e-9


# time_s, surface index, accepted value, grade[, kind code]
Output = tuple[float, int, float, float] | tuple[float, int, float, float, int]


def expected_grades(failure_rate: float, step: float) -> set[float]:
    x = failure_rate / step
    lo = math.floor(x + 1e-9)
    if abs(x - lo - 0.5) < 1e-6:
        return {round(lo * step, 10), round((lo + 1) * step, 10)}
    return {round(math.floor(x + 0.5) * step, 10)}


def running_rms(t: np.ndarray, x: np.ndarray, window_s: float) -> np.ndarray:
    """Trailing RMS of x over window_s at every sample (fewer samples at the start)."""
    if len(t) == 0:
        return np.zeros(0)
    c = np.concatenate([[0.0], np.cumsum(np.asarray(x, dtype=float) ** 2)])
    start = np.searchsorted(t, t - window_s + 1e-12, side="left")
    idx = np.arange(len(t))
    return np.sqrt((c[idx + 1] - c[start]) / (idx + 1 - start))


def truth_low_fraction(t: np.ndarray, i_true_a: np.ndarray, t0: float, t_end: float) -> float:
    """Fraction of the flown part of (t0, t_end] where the true hinge current's running RMS
    is below TRUTH_MIN_CURRENT_A."""
    m = (t > t0) & (t <= t_end)
    if not np.any(m):
        return 0.0
    rms = running_rms(t, np.abs(i_true_a), TRUTH_RMS_WINDOW_S)
    return float(np.mean(rms[m] < TRUTH_MIN_CURRENT_A))


def _kind_of(o: tuple) -> int:
    """An output's kind code: its fifth field, or (a bare estimator output) loss when graded
    above 0 and none at 0."""
    if len(o) > 4:
        return int(o[4])
    return FAULT_CODE["loss"] if o[3] > 0.0 else FAULT_CODE["none"]


def score_events(events: list[dict[str, Any]], outputs: list[Output], step: float,
                 truth_current: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
                 record_end_s: float | None = None,
                 truth_error: dict[str, tuple[np.ndarray, np.ndarray]] | None = None, *,
                 surfaces: Sequence[str]
                 ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Returns (events with outcome fields, false_alarms). ``truth_current`` maps a surface to
    (time_s, true hinge current |H|/(N C_m) in A); ``truth_error`` to (time_s, true tracking
    error |delta_cmd - delta| in deg, the command clipped to the travel); ``record_end_s`` is
    the last recorded time (None: the record covers every event). An event's ``kind``
    defaults to loss; outputs are (time_s, surface index, value, grade[, kind code]).
    ``surfaces``: the aircraft's, in the order the detector's output indices count them."""
    scored = []
    owned: set[int] = set()  # indices into outputs that belong to an event
    loss_like = (FAULT_CODE["loss"], FAULT_CODE["none"])
    for n, ev in enumerate(events):
        s = ev["surface"]
        si = surfaces.index(s)
        t0 = ev["at_s"]
        kind = ev.get("kind") or "loss"
        code = FAULT_CODE[kind]
        later = [e["at_s"] for e in events[n + 1:] if e["surface"] == s and e["at_s"] > t0]
        t_next = min(later) if later else math.inf
        t_end = min(t0 + DETECTION_WINDOW_S, t_next)
        if ev.get("end_s") is not None and ev["end_s"] > t0:
            t_end = min(t_end, ev["end_s"])  # an intermittent fault is there only so long
        exp = expected_grades(ev["failure_rate"], step) if kind == "loss" else set()
        out = dict(ev)
        out["kind"] = kind
        out["expected_grade"] = sorted(exp)
        out.update(detected_kind=None, detected_grade=None, detected_failure_rate=None,
                   detection_time_s=None, first_output_s=None, kind_time_s=None, regrades=0)
        if record_end_s is not None and record_end_s <= t0 + 1e-9:
            out["outcome"] = "not_flown"
            scored.append(out)
            continue
        grade_before = 0.0
        for o in outputs:
            if o[1] == si and o[0] <= t0:
                grade_before = o[3]

        no_auth_ok = no_authority_right(kind, exp, step)

        def right(o: tuple) -> bool:
            if _kind_of(o) == _NO_AUTHORITY:
                return no_auth_ok
            if kind == "loss":
                return _kind_of(o) in loss_like and round(o[3], 10) in exp
            return _kind_of(o) == code

        def names_kind(o: tuple) -> bool:
            return _kind_of(o) == code or (_kind_of(o) == _NO_AUTHORITY and no_auth_ok)

        mine = [(k, o) for k, o in enumerate(outputs) if o[1] == si and t0 < o[0] < t_next]
        first = next(((k, o) for k, o in mine if o[0] <= t_end), None)
        if first is not None:
            k0, o = first
            t, g = o[0], o[3]
            rest = [k for k, _ in mine if k > k0]
            owned.update([k0, *rest])
            hit = next((q for _, q in mine if q[0] <= t_end and right(q)), None)
            kind_hit = next((q for _, q in mine if q[0] <= t_end and names_kind(q)), None)
            named = _kind_of(o)
            if right(o):
                outcome = "unstable" if rest else "detected"
            elif kind == "loss" and named in loss_like:
                outcome = "wrong_grade"
            else:
                outcome = "wrong_kind"
            out.update(detected_kind=DIAGNOSIS_KINDS[named], detected_grade=round(g, 10),
                       detected_failure_rate=o[2], first_output_s=t - t0,
                       detection_time_s=None if hit is None else hit[0] - t0,
                       kind_time_s=None if kind_hit is None else kind_hit[0] - t0,
                       regrades=len(rest), outcome=outcome)
        else:
            frac = None
            if truth_current is not None and s in truth_current:
                tt, cur = truth_current[s]
                frac = truth_low_fraction(tt, cur, t0, t_end)
            out["truth_low_current_fraction"] = frac
            max_err = None
            if kind in TRACKING_KINDS and truth_error is not None and s in truth_error:
                tt, err = truth_error[s]
                m = (tt > t0) & (tt <= t_end)
                max_err = float(np.max(err[m])) if np.any(m) else 0.0
                out["truth_max_error_deg"] = max_err
            if kind == "loss" and round(grade_before, 10) in exp:
                out["outcome"] = "below_resolution"
            elif kind in TRACKING_KINDS:
                out["outcome"] = ("unobservable" if max_err is not None
                                  and max_err < TRUTH_MIN_ERROR_DEG else "missed")
            elif (kind in LOAD_KINDS and frac is not None
                  and frac > TRUTH_UNOBSERVABLE_FRACTION):
                out["outcome"] = "unobservable"
            else:
                out["outcome"] = "missed"
        scored.append(out)
    false_alarms = [{"surface": surfaces[o[1]], "time_s": o[0], "grade": round(o[3], 10),
                     "failure_est": o[2], "kind": DIAGNOSIS_KINDS[_kind_of(o)]}
                    for k, o in enumerate(outputs) if k not in owned]
    return scored, false_alarms


def score_flight(events: list[dict[str, Any]], outputs: list[Output], grade_step: float,
                 time_s: np.ndarray, truth_current_a: dict[str, np.ndarray],
                 truth_error_deg: dict[str, np.ndarray] | None = None, *,
                 surfaces: Sequence[str],
                 suspect_s: dict[str, float] | None = None) -> dict[str, Any]:
    """Score a flown record: the scenario's scheduled ``events``, the detector's diagnosis
    ``outputs``, the record's ``time_s``, the true hinge current |H|/(N C_m) per surface and
    (for the jam kinds' observability) the true tracking error |delta_cmd - delta| in deg.
    ``suspect_s``: per surface the time the detector found its calibration suspect (absent:
    never). Returns the summary's ``events`` (with outcomes, and ``calibration_suspect``:
    whether the surface's calibration was suspect by the end of the event's window),
    ``false_alarms``, ``regrades`` (total), ``detector_outputs`` and ``calibration_suspect``
    (``{surface, time_s}`` per suspect surface)."""
    truth = {s: (time_s, cur) for s, cur in truth_current_a.items()}
    err = None if truth_error_deg is None else {s: (time_s, e)
                                                 for s, e in truth_error_deg.items()}
    end = float(time_s[-1]) if len(time_s) else 0.0
    # outputs after the end of the record (a failed run) are dropped with it
    outputs = [o for o in outputs if o[0] <= end + 1e-9]
    scored, false_alarms = score_events(events, outputs, grade_step, truth, end, err,
                                        surfaces=surfaces)
    suspect = {s: t for s, t in (suspect_s or {}).items() if t <= end + 1e-9}
    for e in scored:
        t = suspect.get(e["surface"])
        e["calibration_suspect"] = t is not None and t <= e["at_s"] + DETECTION_WINDOW_S
    return {"events": scored, "false_alarms": false_alarms,
            "regrades": sum(e["regrades"] for e in scored),
            "detector_outputs": [{"time_s": o[0], "surface": surfaces[o[1]],
                                  "failure_est": None if math.isnan(o[2]) else o[2],
                                  "grade": round(o[3], 10),
                                  "kind": DIAGNOSIS_KINDS[_kind_of(o)]}
                                 for o in outputs],
            "calibration_suspect": [{"surface": s, "time_s": t} for s, t in suspect.items()]}
