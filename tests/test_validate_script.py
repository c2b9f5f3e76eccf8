"""scripts/validate_detector.py's table of the damage before and after the calibration,
checked on records whose outcomes are counted by hand."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("validate_detector",
                                                  ROOT / "scripts" / "validate_detector.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("validate_detector", module)
    spec.loader.exec_module(module)
    return module


def _record(index: int, events: list[dict]) -> dict:
    return {"index": index, "case_id": f"{index:05d}", "status": "done",
            "summary": {"events": events, "false_alarms": [], "sim_time_s": 16.0}}


def _event(at_s: float, outcome: str, suspect: bool = False) -> dict:
    return {"surface": "aileron_left", "at_s": at_s, "kind": "loss", "outcome": outcome,
            "calibration_suspect": suspect}


def test_early_rows_count_right_wrong_and_the_wrong_no_flag_warns_of() -> None:
    vd = _script()
    records = [
        _record(0, [_event(0.2, "detected")]),
        _record(1, [_event(0.3, "wrong_grade", suspect=True)]),
        _record(2, [_event(0.5, "wrong_kind")]),
        _record(3, [_event(0.6, "unobservable")]),  # flown, not observable
        _record(4, [_event(0.7, "below_resolution")]),  # not flown
        _record(5, [_event(2.0, "wrong_grade"), _event(3.0, "missed")]),
    ]
    early, late = vd.early_rows(records, 1.0)
    # before 1 s: 4 flown, 3 observable; 1 right, 2 wrong, 1 of them flagged
    assert early[1] == "4"
    assert early[2].startswith("1 / 3: 33.3 %")
    assert early[3].startswith("2 / 3: 66.7 %")
    assert early[4].startswith("1 / 3: 33.3 %")
    # after: 2 flown and observable; none right, 1 wrong, not flagged
    assert late[1] == "2"
    assert late[2].startswith("0 / 2: 0.0 %")
    assert late[3].startswith("1 / 2: 50.0 %") and late[4].startswith("1 / 2: 50.0 %")
