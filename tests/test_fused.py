"""The fused method (ucav_jsb.detector.fused, detector.method fused) against its two parts,
each flown alone on the same samples.

One short ucav flight in JSBSim is captured once (its sensor samples and the flight
computer's commands; no detector, and the mixer's command path does not read one, so every
detector replayed on them sees the flight it would have flown). The references are the
robust method (estimator and isolator) and the motion method, each built by the library's
own factory for its method and replayed alone:

1. the motion never observable (its warm-up longer than the flight): the fused diagnosis and
   running outputs are the robust method's, exactly;
2. the current never resolving (its calibration longer than the flight): they are the motion
   method's, exactly;
3. both at work (the robust calibration outlasting a first hit, which only the motion can
   grade, a second hit after it): every fused output is the one the documented rule selects
   from the two references' own outputs and observability at that sample, and both methods
   contribute.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import ucav_jsb
from ucav_jsb.api import _detector_factory
from ucav_jsb.config.problems import ScenarioError
from ucav_jsb.detector.config import DetectorConfig
from ucav_jsb.faults import FAULT_CODE

REPO = Path(__file__).resolve().parents[1]
FLIGHT = {
    "name": "fused", "aircraft": "ucav", "duration_s": 5.0, "dt_s": 0.001,
    "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
    "commands": {"roll_deg": {"kind": "sine", "amplitude": 15.0, "period_s": 4.0}},
    "damage": [{"at_s": 1.0, "surface": "elevator_left", "failure_rate": 0.3},
               {"at_s": 3.8, "surface": "elevator_right", "failure_rate": 0.4}],
    "sensors": {"seed": 1}}
KEYS = ("current_model_a", "failure_est", "grade", "observable", "noise_3sigma",
        "fault_kind")


@pytest.fixture(scope="module")
def flight() -> tuple[Any, list[Any], list[np.ndarray]]:
    sc = ucav_jsb.load_scenario(FLIGHT, base_dir=REPO)
    samples: list[Any] = []
    cmds: list[np.ndarray] = []

    def on_sample(s, _outputs):
        samples.append(s.copy())

    def hook(ctl):
        if len(cmds) < len(samples):
            cmds.append(np.array(ctl.command_rad))
        return False

    ucav_jsb.simulate(sc, detector=False, on_sample=on_sample, step_hook=hook)
    assert len(samples) == len(cmds) > 4000
    return sc, samples, cmds


def replay(flight, detector: dict[str, Any]) -> tuple[Any, dict[str, np.ndarray]]:
    """The detector the library builds for these settings, fed the captured samples: it and
    its running outputs, one row per sample."""
    sc, samples, cmds = flight
    flown = ucav_jsb.load_scenario({**sc.to_dict(), "detector": detector}, base_dir=REPO)
    det = _detector_factory(flown)(flown, flown.sensors, flown.dt_s)
    rows: dict[str, list[np.ndarray]] = {}
    for s, c in zip(samples, cmds):
        view = det.update(s, c)
        for k, v in view.items():
            rows.setdefault(k, []).append(np.array(v))
    return det.det, {k: np.array(v) for k, v in rows.items()}


def as_diagnoses(outputs) -> list[tuple[float, int, float, float, int]]:
    """Outputs with their kind: the motion method's (4 fields) name loss, or none at 0."""
    loss, none = FAULT_CODE["loss"], FAULT_CODE["none"]
    return [o if len(o) == 5 else (*o, loss if o[3] > 0.0 else none) for o in outputs]


def test_where_the_motion_is_never_observable_fused_is_the_robust_method(flight) -> None:
    robust, r_rows = replay(flight, {"method": "robust"})
    fused, f_rows = replay(flight, {"method": "fused", "motion": {"warmup_s": 60.0}})
    assert robust.outputs  # the flight's hits are graded: the comparison is not empty
    assert fused.outputs == robust.outputs
    assert not np.any(f_rows["authority"])
    for k in KEYS:
        np.testing.assert_array_equal(f_rows[k], r_rows[k], err_msg=k)


def test_where_the_current_never_resolves_fused_is_the_motion_method(flight) -> None:
    motion, m_rows = replay(flight, {"method": "motion"})
    fused, f_rows = replay(flight, {"method": "fused", "robust": {"calibration_s": 60.0}})
    assert motion.outputs
    assert fused.outputs == as_diagnoses(motion.outputs)
    for k in ("grade", "observable", "fault_kind"):
        np.testing.assert_array_equal(f_rows[k], m_rows[k], err_msg=k)
    # the motion is the authority wherever it is observable, and its estimate is shown there
    # (where neither method resolves, the current's running estimate is, as in method robust)
    np.testing.assert_array_equal(f_rows["authority"], m_rows["observable"])
    on = m_rows["observable"] > 0.0
    assert on.any()
    for k in ("failure_est", "noise_3sigma"):
        np.testing.assert_array_equal(f_rows[k][on], m_rows[k][on], err_msg=k)


def test_each_fused_output_is_the_one_its_rule_selects_from_the_two_methods(flight) -> None:
    """The robust calibration (3 s) outlasts the first hit: the motion grades it, the
    current the second. The expected stream is built here from the references alone: at
    each sample, the current's outputs where its own flags say it resolves (observable, 3
    sigma at most resolve_step, its calibration not suspect) and the isolator's namings
    always, else the motion's where it is observable; an output that changes nothing on its
    surface is none."""
    settings = {"robust": {"calibration_s": 3.0}}
    robust, r_rows = replay(flight, {"method": "robust", **settings})
    motion, m_rows = replay(flight, {"method": "motion", **settings})
    fused, f_rows = replay(flight, {"method": "fused", **settings})
    resolve = DetectorConfig(**settings).robust.resolve_step
    dt = flight[0].dt_s
    suspect = r_rows.get("calibration_suspect", np.zeros_like(r_rows["observable"]))
    with np.errstate(invalid="ignore"):  # NaN 3 sigma: calibrating, does not resolve
        current = ((r_rows["observable"] > 0.0) & (r_rows["noise_3sigma"] <= resolve)
                   & (suspect == 0.0))
    use_motion = ~current & (m_rows["observable"] > 0.0)
    np.testing.assert_array_equal(f_rows["authority"], use_motion.astype(float))
    held: dict[int, tuple[float, int]] = {}
    want = []
    loss, none = FAULT_CODE["loss"], FAULT_CODE["none"]
    candidates = sorted([(o[0], 0, o) for o in robust.outputs]
                        + [(o[0], 1, o) for o in as_diagnoses(motion.outputs)],
                        key=lambda c: (c[0], c[1]))
    for t, source, (_, i, v, g, kind) in candidates:
        k = round(t / dt)
        if source == 0 and not (math.isnan(v) or not use_motion[k, i]):
            continue
        if source == 1 and (not use_motion[k, i] or held.get(i, (0.0, none))[1]
                            not in (loss, none)):
            continue
        if held.get(i, (0.0, none)) == (g, kind):
            continue
        held[i] = (g, kind)
        want.append((t, i, v, g, kind))
    assert fused.outputs == want
    sources = {(o in as_diagnoses(motion.outputs), o in robust.outputs) for o in want}
    assert (True, False) in sources and (False, True) in sources  # both contribute
    # the running outputs are the authority's
    for k in ("failure_est", "noise_3sigma"):
        np.testing.assert_array_equal(f_rows[k], np.where(use_motion, m_rows[k], r_rows[k]),
                                      err_msg=k)
    np.testing.assert_array_equal(f_rows["current_model_a"], r_rows["current_model_a"])


def test_the_method_enum_and_the_fused_detector_refuse_bad_input() -> None:
    with pytest.raises(ScenarioError) as err:
        ucav_jsb.load_scenario({**FLIGHT, "detector": {"method": "fusion"}}, base_dir=REPO)
    assert any(p[0] == "detector.method" for p in err.value.problems)
    from ucav_jsb.detector.fused import FusedDetector

    with pytest.raises(ValueError, match="detector.method"):
        FusedDetector.build(DetectorConfig(method="robust"), None, None, 0.001)
