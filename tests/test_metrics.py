"""Strict scoring rules of ucav_jsb.results.scoring.score_events, on hand-built detector
outputs (pure, fast). The rules are in the module docstring and the README ("Scoring rules");
one test (at least) per rule.

Outputs are (time_s, surface index, accepted failure rate, grade), as FailureDetector.outputs.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
from ucav_surfaces import SURFACES

from ucav_jsb.results import scoring
from ucav_jsb.results.scoring import (DETECTION_WINDOW_S, TRUTH_RMS_WINDOW_S, expected_grades,
                                      running_rms)
from ucav_jsb.faults import DIAGNOSIS_CODE, FAULT_CODE

# the outputs' surface indices count the ucav's surfaces
score_events = partial(scoring.score_events, surfaces=SURFACES)

EL = SURFACES.index("elevator_left")
AL = SURFACES.index("aileron_left")
RU = SURFACES.index("rudder")
STEP = 0.1


def ev(at_s: float, rate: float, surface: str = "elevator_left") -> dict:
    return {"surface": surface, "at_s": at_s, "failure_rate": rate}


LOADED_A = 0.1  # a true hinge current well above the 20 mA observability level
# after the load drops from LOADED_A to 0, the trailing RMS stays above 20 mA this long
RMS_TAIL_S = TRUTH_RMS_WINDOW_S * (1.0 - (0.02 / LOADED_A) ** 2)


def truth_track(frac: float, t0: float, surface: str = "elevator_left",
                dt: float = 0.001, duration: float = 20.0) -> dict:
    """A true hinge current of LOADED_A up to t0 + frac x 5 s and zero after."""
    t = np.arange(0.0, duration, dt)
    cur = np.where(t <= t0 + frac * DETECTION_WINDOW_S, LOADED_A, 0.0)
    return {surface: (t, cur)}


def low_fraction(frac: float) -> float:
    """The analytic fraction of the window with a running RMS below 20 mA, for truth_track."""
    return max(0.0, (1.0 - frac) * DETECTION_WINDOW_S - RMS_TAIL_S) / DETECTION_WINDOW_S


def test_window_is_five_seconds() -> None:
    assert DETECTION_WINDOW_S == 5.0


@pytest.mark.parametrize("rate, expected", [
    (0.2, {0.2}), (0.24, {0.2}), (0.26, {0.3}), (0.7, {0.7}), (0.0, {0.0}), (1.0, {1.0}),
    (0.25, {0.2, 0.3}), (0.35, {0.3, 0.4}), (0.05, {0.0, 0.1}), (0.65, {0.6, 0.7}),
    (0.95, {0.9, 1.0}),
])
def test_expected_grades_nearest_step_and_both_neighbours_on_half_step(rate, expected) -> None:
    got = expected_grades(rate, STEP)
    assert {round(g, 6) for g in got} == expected


def test_detected_with_detection_time_from_damage_to_first_output() -> None:
    scored, fa = score_events([ev(7.0, 0.2)], [(7.9, EL, 0.199, 0.2)], STEP)
    e = scored[0]
    assert e["outcome"] == "detected"
    assert e["detected_grade"] == pytest.approx(0.2)
    assert e["detected_failure_rate"] == pytest.approx(0.199)
    assert e["detection_time_s"] == pytest.approx(0.9, abs=1e-12)
    assert fa == []


def test_wrong_grade_when_not_nearest_step() -> None:
    scored, _ = score_events([ev(7.0, 0.2)], [(7.9, EL, 0.31, 0.3)], STEP)
    assert scored[0]["outcome"] == "wrong_grade"
    assert scored[0]["detected_grade"] == pytest.approx(0.3)
    # the detection time runs to a right output; there is none, the first output is at 0.9 s
    assert scored[0]["detection_time_s"] is None
    assert scored[0]["first_output_s"] == pytest.approx(0.9)
    # 0.24 is nearest 0.2, 0.26 nearest 0.3
    assert score_events([ev(1.0, 0.24)], [(2.0, EL, 0.3, 0.3)], STEP)[0][0]["outcome"] == \
        "wrong_grade"
    assert score_events([ev(1.0, 0.26)], [(2.0, EL, 0.3, 0.3)], STEP)[0][0]["outcome"] == \
        "detected"


@pytest.mark.parametrize("grade, outcome", [(0.2, "detected"), (0.3, "detected"),
                                            (0.1, "wrong_grade"), (0.4, "wrong_grade")])
def test_half_step_accepts_either_neighbour(grade, outcome) -> None:
    scored, _ = score_events([ev(3.0, 0.25)], [(3.9, EL, 0.25, grade)], STEP)
    assert scored[0]["outcome"] == outcome


def test_first_output_counts_not_a_later_one() -> None:
    # The first output after the damage (wrong) decides, even if a later one is right.
    outputs = [(3.9, EL, 0.5, 0.5), (4.8, EL, 0.7, 0.7)]
    scored, _ = score_events([ev(3.0, 0.7)], outputs, STEP)
    assert scored[0]["outcome"] == "wrong_grade"
    assert scored[0]["first_output_s"] == pytest.approx(0.9)
    # the detection time runs to the first output that names the right grade
    assert scored[0]["detection_time_s"] == pytest.approx(1.8)
    assert scored[0]["detected_grade"] == pytest.approx(0.5)


def test_outputs_of_other_surfaces_are_ignored() -> None:
    # An aileron output before the elevator's: the elevator's detection time ignores it.
    outputs = [(3.2, AL, 0.3, 0.3), (3.5, EL, 0.4, 0.4)]
    scored, fa = score_events([ev(3.0, 0.4)], outputs, STEP)
    assert scored[0]["outcome"] == "detected"
    assert scored[0]["detection_time_s"] == pytest.approx(0.5)
    # the aileron output is a false alarm (no damage on the aileron)
    assert [(f["surface"], f["time_s"]) for f in fa] == [("aileron_left", 3.2)]


def test_only_other_surface_outputs_means_missed() -> None:
    obs = truth_track(1.0, 3.0)
    scored, fa = score_events([ev(3.0, 0.4)], [(3.9, RU, 0.4, 0.4)], STEP, obs)
    assert scored[0]["outcome"] == "missed"
    assert scored[0]["detection_time_s"] is None
    assert scored[0]["detected_grade"] is None
    assert [f["surface"] for f in fa] == ["rudder"]


def test_missed_when_no_output_within_five_seconds() -> None:
    obs = truth_track(1.0, 3.0)
    # the output comes 5.1 s after the damage: too late -> missed, and a false alarm
    scored, fa = score_events([ev(3.0, 0.4)], [(8.1, EL, 0.4, 0.4)], STEP, obs)
    assert scored[0]["outcome"] == "missed"
    assert scored[0]["truth_low_current_fraction"] == pytest.approx(0.0)
    assert len(fa) == 1 and fa[0]["time_s"] == pytest.approx(8.1)
    # 4.9 s after: still a detection, and no false alarm
    scored, fa = score_events([ev(3.0, 0.4)], [(7.9, EL, 0.4, 0.4)], STEP, obs)
    assert scored[0]["outcome"] == "detected"
    assert scored[0]["detection_time_s"] == pytest.approx(4.9)
    assert fa == []


def test_missed_without_observability_record() -> None:
    scored, _ = score_events([ev(3.0, 0.4)], [], STEP, None)
    assert scored[0]["outcome"] == "missed"


@pytest.mark.parametrize("frac, outcome", [(0.0, "unobservable"), (0.3, "unobservable"),
                                           (0.35, "unobservable"), (0.45, "missed"),
                                           (0.8, "missed"), (1.0, "missed")])
def test_unobservable_when_true_current_low_more_than_half_the_window(frac, outcome) -> None:
    obs = truth_track(frac, 3.0)
    scored, fa = score_events([ev(3.0, 0.4)], [], STEP, obs)
    assert scored[0]["outcome"] == outcome
    assert scored[0]["truth_low_current_fraction"] == pytest.approx(low_fraction(frac),
                                                                    abs=0.002)
    assert fa == []


def test_unobservable_is_decided_by_the_truth_not_the_detector() -> None:
    """The scorer takes no detector setting or flag: only the true hinge current decides."""
    import inspect

    params = set(inspect.signature(score_events).parameters)
    assert params == {"events", "outputs", "step", "truth_current", "record_end_s",
                      "truth_error", "surfaces"}
    # a surface whose true current is loaded but whose detector said nothing: missed
    scored, _ = score_events([ev(3.0, 0.4)], [], STEP, truth_track(1.0, 3.0))
    assert scored[0]["outcome"] == "missed"


def test_running_rms_of_a_sine_is_amplitude_over_root_two() -> None:
    t = np.arange(0.0, 3.0, 0.001)
    x = 0.05 * np.sin(2 * np.pi * 4.0 * t)  # 4 Hz: 0.5 s holds two whole periods
    rms = running_rms(t, x, TRUTH_RMS_WINDOW_S)
    assert rms[t >= 1.0] == pytest.approx(0.05 / np.sqrt(2.0), rel=2e-3)


def test_unobservable_is_per_surface() -> None:
    # The rudder being unobservable says nothing about the elevator.
    obs = {**truth_track(1.0, 3.0, "elevator_left"),
           **truth_track(0.0, 3.0, "rudder")}
    scored, _ = score_events([ev(3.0, 0.4, "elevator_left"), ev(3.0, 0.4, "rudder")], [],
                             STEP, obs)
    assert [e["outcome"] for e in scored] == ["missed", "unobservable"]


def test_output_with_no_damage_is_a_false_alarm() -> None:
    scored, fa = score_events([], [(12.0, EL, 0.3, 0.3)], STEP)
    assert scored == []
    assert len(fa) == 1
    assert fa[0]["surface"] == "elevator_left"
    assert fa[0]["time_s"] == pytest.approx(12.0)
    assert fa[0]["grade"] == pytest.approx(0.3)
    assert fa[0]["failure_est"] == pytest.approx(0.3)


def test_output_before_the_damage_is_a_false_alarm() -> None:
    _, fa = score_events([ev(10.0, 0.4)], [(9.5, EL, 0.4, 0.4), (10.9, EL, 0.4, 0.4)], STEP)
    assert [f["time_s"] for f in fa] == [9.5]


@pytest.mark.parametrize("delay", [1.5, 4.9, 5.1, 7.0])
def test_any_change_after_the_first_output_is_a_regrade(delay) -> None:
    """The paper's "once in place": a first right output changed later (inside or past the
    5 s window, before the next event) is unstable, not detected and not a false alarm."""
    outputs = [(3.9, EL, 0.4, 0.4), (3.0 + delay, EL, 0.5, 0.5)]
    scored, fa = score_events([ev(3.0, 0.4)], outputs, STEP)
    assert scored[0]["outcome"] == "unstable"
    assert scored[0]["regrades"] == 1
    assert scored[0]["detected_grade"] == pytest.approx(0.4)
    assert fa == []


def test_regrade_back_to_the_right_grade_is_still_unstable() -> None:
    outputs = [(3.9, EL, 0.4, 0.4), (5.2, EL, 0.0, 0.0), (6.4, EL, 0.4, 0.4)]
    scored, _ = score_events([ev(3.0, 0.4)], outputs, STEP)
    assert scored[0]["outcome"] == "unstable" and scored[0]["regrades"] == 2


def test_regrades_stop_at_the_next_event_on_that_surface() -> None:
    outputs = [(3.9, EL, 0.2, 0.2), (10.9, EL, 0.7, 0.7)]
    scored, fa = score_events([ev(3.0, 0.2), ev(10.0, 0.7)], outputs, STEP)
    assert [e["outcome"] for e in scored] == ["detected", "detected"]
    assert [e["regrades"] for e in scored] == [0, 0] and fa == []


def test_no_single_output_means_detected_with_zero_regrades() -> None:
    scored, _ = score_events([ev(3.0, 0.4)], [(3.9, EL, 0.4, 0.4)], STEP)
    assert scored[0]["outcome"] == "detected" and scored[0]["regrades"] == 0


def test_damage_on_another_surface_does_not_excuse_an_output() -> None:
    _, fa = score_events([ev(3.0, 0.4, "aileron_left")], [(3.9, EL, 0.4, 0.4)], STEP)
    assert [f["surface"] for f in fa] == ["elevator_left"]


def test_two_events_same_surface_each_scored_by_its_own_output() -> None:
    events = [ev(7.0, 0.2), ev(24.0, 0.7)]
    outputs = [(7.92, EL, 0.2, 0.2), (24.95, EL, 0.7, 0.7)]
    scored, fa = score_events(events, outputs, STEP)
    assert [e["outcome"] for e in scored] == ["detected", "detected"]
    assert [e["detection_time_s"] for e in scored] == [pytest.approx(0.92),
                                                       pytest.approx(0.95)]
    assert fa == []


def test_next_damage_on_same_surface_ends_the_window() -> None:
    # damage at 3 s (0.2) with no output before the next damage at 5 s (0.6): the output at
    # 5.9 s belongs to the second event only
    events = [ev(3.0, 0.2), ev(5.0, 0.6)]
    scored, fa = score_events(events, [(5.9, EL, 0.6, 0.6)], STEP,
                              truth_track(1.0, 3.0))
    assert scored[0]["outcome"] == "missed"
    assert scored[1]["outcome"] == "detected"
    assert scored[1]["detection_time_s"] == pytest.approx(0.9)
    assert fa == []


def test_events_keep_their_fields() -> None:
    scored, _ = score_events([ev(7.0, 0.2)], [(7.9, EL, 0.199, 0.2)], STEP)
    e = scored[0]
    for k in ("surface", "at_s", "failure_rate", "detected_grade", "detected_failure_rate",
              "detection_time_s", "outcome"):
        assert k in e
    assert e["surface"] == "elevator_left" and e["at_s"] == 7.0 and e["failure_rate"] == 0.2


def test_held_grade_already_right_is_below_resolution() -> None:
    # a 4 % failure grades to 0.0, the grade a healthy surface already holds: nothing to
    # detect -- left out of the rates, never counted as a detection
    scored, fa = score_events([ev(3.0, 0.04)], [], STEP, truth_track(1.0, 3.0))
    assert scored[0]["outcome"] == "below_resolution"
    assert scored[0]["detected_grade"] is None
    assert scored[0]["detection_time_s"] is None
    assert fa == []


def test_events_after_the_record_ended_are_not_flown() -> None:
    events = [ev(3.0, 0.4), ev(8.0, 0.7), ev(6.0, 0.5, "aileron_left")]
    scored, fa = score_events(events, [(3.9, EL, 0.4, 0.4)], STEP,
                              truth_track(1.0, 3.0), record_end_s=6.0)
    assert [e["outcome"] for e in scored] == ["detected", "not_flown", "not_flown"]
    assert fa == []


def test_failure_right_after_damage_is_missed_not_unobservable() -> None:
    """A loaded surface hit 0.1 s before the record ends, with no output: missed (strict)."""
    track = truth_track(1.0, 3.0)
    t, cur = track["elevator_left"]
    keep = t <= 3.1
    scored, _ = score_events([ev(3.0, 0.4)], [], STEP, {"elevator_left": (t[keep], cur[keep])},
                             record_end_s=3.1)
    assert scored[0]["outcome"] == "missed"


# ---- fault kinds (issue 11): outputs carry a fifth field, the kind code ----------------------

def kev(at_s: float, kind: str, surface: str = "elevator_left", **fields) -> dict:
    return {"surface": surface, "at_s": at_s, "kind": kind, **fields}


def kout(t: float, kind: str, grade: float = 0.0, surface: int = EL) -> tuple:
    return (t, surface, float("nan"), grade, FAULT_CODE[kind])


@pytest.mark.parametrize("kind", ["stuck", "hardover", "floating", "oscillatory", "motor"])
def test_right_kind_first_is_detected_with_its_time(kind) -> None:
    scored, fa = score_events([kev(2.0, kind)], [kout(2.07, kind)], STEP)
    e = scored[0]
    assert e["outcome"] == "detected"
    assert e["detected_kind"] == kind
    assert e["detection_time_s"] == pytest.approx(0.07)
    assert e["kind_time_s"] == pytest.approx(0.07)
    assert fa == []


def test_wrong_kind_first_is_wrong_kind_even_if_a_later_output_is_right() -> None:
    outputs = [kout(2.05, "floating"), kout(2.3, "stuck")]
    scored, _ = score_events([kev(2.0, "stuck")], outputs, STEP)
    e = scored[0]
    assert e["outcome"] == "wrong_kind"
    assert e["detected_kind"] == "floating"
    assert e["first_output_s"] == pytest.approx(0.05)
    assert e["detection_time_s"] == pytest.approx(0.3)  # to the first right one
    assert e["regrades"] == 1


def test_a_loss_grade_on_a_jam_is_wrong_kind_and_a_jam_on_a_loss_too() -> None:
    # a stuck surface reported as a 0.3 loss
    scored, _ = score_events([kev(2.0, "stuck")], [(2.9, EL, 0.31, 0.3)], STEP)
    assert scored[0]["outcome"] == "wrong_kind"
    assert scored[0]["detected_kind"] == "loss"
    # a 0.4 loss reported as a weakened motor
    scored, _ = score_events([ev(2.0, 0.4)], [kout(2.5, "motor")], STEP)
    assert scored[0]["outcome"] == "wrong_kind"
    # a loss named loss with the wrong grade stays wrong_grade
    scored, _ = score_events([ev(2.0, 0.4)], [(2.9, EL, 0.61, 0.6, FAULT_CODE["loss"])], STEP)
    assert scored[0]["outcome"] == "wrong_grade"
    assert scored[0]["kind_time_s"] == pytest.approx(0.9)
    assert scored[0]["detection_time_s"] is None


def test_motor_and_loss_are_not_interchangeable() -> None:
    scored, _ = score_events([kev(2.0, "motor")], [(2.9, EL, 0.31, 0.3)], STEP)
    assert scored[0]["outcome"] == "wrong_kind"


def test_a_jam_kind_without_output_is_unobservable_only_while_the_command_stays() -> None:
    t = np.arange(0.0, 10.0, 0.001)
    small = {"elevator_left": (t, np.full_like(t, 0.6))}
    big = {"elevator_left": (t, np.where(t > 3.0, 2.0, 0.2))}
    for kind in ("stuck", "hardover", "floating"):
        scored, _ = score_events([kev(2.0, kind)], [], STEP, truth_error=small)
        assert scored[0]["outcome"] == "unobservable"
        assert scored[0]["truth_max_error_deg"] == pytest.approx(0.6)
        scored, _ = score_events([kev(2.0, kind)], [], STEP, truth_error=big)
        assert scored[0]["outcome"] == "missed"
    # an oscillation is never excused; a loss without output on a healthy grade is not a miss
    assert score_events([kev(2.0, "oscillatory")], [], STEP,
                        truth_error=small)[0][0]["outcome"] == "missed"
    assert score_events([kev(2.0, "motor")], [], STEP,
                        truth_current=truth_track(0.0, 2.0))[0][0]["outcome"] == "unobservable"


def test_an_intermittent_fault_window_ends_at_end_s() -> None:
    scored, fa = score_events([kev(2.0, "stuck", end_s=2.5)], [kout(2.7, "stuck")], STEP)
    assert scored[0]["outcome"] == "missed"
    # as after any window without a first output: the late naming is a false alarm (the
    # fault had cleared)
    assert [f["time_s"] for f in fa] == [pytest.approx(2.7)]


def test_kind_naming_on_a_healthy_surface_is_a_false_alarm_with_its_kind() -> None:
    _, fa = score_events([ev(2.0, 0.3)], [(2.9, EL, 0.3, 0.3), kout(4.0, "stuck", surface=RU)],
                         STEP)
    assert [(f["surface"], f["kind"]) for f in fa] == [("rudder", "stuck")]


def test_bare_estimator_outputs_read_as_loss_or_none() -> None:
    # four-field outputs (the estimator alone) are kind loss above grade 0, none at 0
    scored, _ = score_events([ev(2.0, 0.3)], [(2.9, EL, 0.3, 0.3)], STEP)
    assert scored[0]["detected_kind"] == "loss" and scored[0]["outcome"] == "detected"
    scored, _ = score_events([ev(2.0, 0.02)], [(2.9, EL, 0.0, 0.0)], STEP)
    assert scored[0]["detected_kind"] == "none" and scored[0]["outcome"] == "detected"


# ---- no_authority: the detector's class for a surface whose current shows no hinge load ----

def nout(t: float, grade: float = 0.0, surface: int = EL) -> tuple:
    return (t, surface, 1.0, grade, DIAGNOSIS_CODE["no_authority"])


@pytest.mark.parametrize("event, outcome", [
    (kev(2.0, "floating"), "detected"),
    (ev(2.0, 1.0), "detected"),
    (ev(2.0, 0.9), "detected"),   # right grade 0.9: within a step of all of it
    (ev(2.0, 0.86), "detected"),  # nearest grade 0.9
    (ev(2.0, 0.84), "wrong_kind"),  # nearest grade 0.8: authority left that it would drop
    (ev(2.0, 0.3), "wrong_kind"),
    (kev(2.0, "stuck"), "wrong_kind"),  # a jam must be pinned where it is, not let float
    (kev(2.0, "motor", torque_constant_scale=0.6), "wrong_kind"),
])
def test_no_authority_is_right_for_a_floating_surface_or_a_loss_of_all_of_it(event, outcome):
    scored, fa = score_events([event], [nout(2.1)], STEP)
    e = scored[0]
    assert e["outcome"] == outcome
    assert e["detected_kind"] == "no_authority"
    right = outcome == "detected"
    assert (e["detection_time_s"] is not None) == right
    assert (e["kind_time_s"] is not None) == right
    assert fa == []


def test_no_authority_on_a_healthy_surface_is_a_false_alarm_with_its_class() -> None:
    _, fa = score_events([], [nout(3.0)], STEP)
    assert [(f["surface"], f["kind"]) for f in fa] == [("elevator_left", "no_authority")]


def test_an_event_on_a_suspect_calibration_is_marked() -> None:
    t = np.arange(0.0, 8.0, 0.01)
    cur = {s: np.full_like(t, LOADED_A) for s in SURFACES}
    events = [ev(0.0, 0.5), ev(6.0, 0.3, "aileron_left"), ev(0.5, 0.3, "rudder")]
    out = scoring.score_flight(events, [(1.2, EL, 0.5, 0.5)], STEP, t, cur,
                               surfaces=SURFACES,
                               suspect_s={"elevator_left": 1.0, "rudder": 7.0})
    marks = {e["surface"]: e["calibration_suspect"] for e in out["events"]}
    # flagged within the event's window (rudder: at 7 s, after its window 0.5 - 5.5 s)
    assert marks == {"elevator_left": True, "aileron_left": False, "rudder": False}
    assert out["calibration_suspect"] == [{"surface": "elevator_left", "time_s": 1.0},
                                          {"surface": "rudder", "time_s": 7.0}]
