"""A live flight: the scenario flown by ``ucav_jsb.api.simulate`` in its own thread, paced by
a ``Pacer`` and commanded between steps through the lockstep's step hook.

Threads: the lockstep thread is the only one that touches the simulation. Other threads (the
HTTP server's, the CLI's) submit commands to a queue that the hook applies between two steps,
and read state snapshots that the hook copies under a lock. A submitted command waits until
the hook has applied it, so its reply can say when it took effect.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ucav_jsb.config.scenario import Scenario
from ucav_jsb.fields import StrictModel, require_positive
from ucav_jsb.jsonsafe import jsonable
from ucav_jsb.live.commands import parse_command
from ucav_jsb.live.pacing import DEFAULT_MAX_BEHIND_S, Pacer
from ucav_jsb.results.recovery import RECOVERY_KEYS, assess, attitude_error_deg, heading_held
from ucav_jsb.results.run import RunResult
from ucav_jsb.sim.airframe import FLIGHT_STATE
from ucav_jsb.sim.stepcontrol import StepControl
from ucav_jsb.units import DEG, RAD_TO_DEG

HISTORY_S = 30.0  # the panel's strip-chart window
PUBLISH_PERIOD_S = 0.02  # simulated time between history rows (50 rows/s at speed 1)
COMMAND_TIMEOUT_S = 10.0  # covers the trim and model load before the first step
# While Python code in the server thread holds the GIL, the lockstep thread waking from its
# pacing sleep waits up to the interpreter's switch interval (5 ms by default) for it: that
# alone would eat the pacing budget. A shorter interval during the live flight bounds it.
SWITCH_INTERVAL_S = 0.0005

# The panel's signals, one history row each, in this order (then blocks of one per surface).
_SURFACE_BLOCKS = ("cmd_deg", "pos_deg", "current_a", "current_model_a", "remaining_est",
                   "remaining_grade", "remaining_true")


_ENCODE = json.JSONEncoder(allow_nan=False).encode  # json.dumps' own, without its per-call setup
# Numbers per encoder call: a C call holds the GIL throughout (the switch interval cannot cut
# it short), and a panel's first poll asks for the whole window (some 60,000 numbers), so the
# history is encoded in chunks that keep each hold short.
_VALUES_PER_CALL = 2048
# Replies with history kept per snapshot for the next poll asking the same since_s: the few
# rows a poll brings, not a panel's first (the whole window).
_SHARED_REPLIES = 64
_SHARED_REPLY_BYTES = 64 * 1024


def _encode_columns(rows: list[list[float | None]], n_columns: int) -> bytes:
    """The rows column-wise as the JSON of a list of lists, without its outer brackets."""
    if not rows:
        return ", ".join(["[]"] * n_columns).encode()
    per_call = max(1, _VALUES_PER_CALL // len(rows))
    columns = zip(*rows)  # lazily: one column per step of the loop below
    parts = []
    while chunk := list(itertools.islice(columns, per_call)):
        parts.append(_ENCODE(chunk)[1:-1])
    return ", ".join(parts).encode()


def history_columns(surfaces: tuple[str, ...]) -> tuple[str, ...]:
    """The panel's history columns for an aircraft's surfaces."""
    return ("time_s", "pitch_deg", "roll_deg", "heading_deg", "pitch_sp_deg", "roll_sp_deg",
            "heading_sp_deg", *(f"{s}_{b}" for b in _SURFACE_BLOCKS for s in surfaces))
_FS_ALT, _FS_PHI, _FS_THETA, _FS_PSI = (FLIGHT_STATE.index(k) for k in (
    "altitude_m", "phi_rad", "theta_rad", "psi_rad"))


class FlightEnded(RuntimeError):
    """The flight is over (or never started): commands are refused."""


@dataclass
class _Pending:
    kind: str
    command: StrictModel
    done: threading.Event = field(default_factory=threading.Event)
    cancelled: bool = False
    result: dict[str, Any] | None = None
    error: Exception | None = None


def _wrap_deg(x: float) -> float:
    return (x + 180.0) % 360.0 - 180.0


class LiveSession:
    """One live flight of ``scenario`` at ``speed`` x real time, ending at ``duration_s``
    (default: the scenario's duration; a longer one extends the scenario), on ``stop()`` or
    a stop command. ``start()``, then ``submit(kind, body)`` and ``state()`` from any thread;
    ``wait()`` returns the RunResult, scored like ``simulate``'s with the live events in."""

    def __init__(self, scenario: Scenario, *, speed: float = 1.0,
                 duration_s: float | None = None, max_behind_s: float = DEFAULT_MAX_BEHIND_S,
                 history_s: float = HISTORY_S, publish_period_s: float = PUBLISH_PERIOD_S):
        dt = scenario.dt_s
        if duration_s is not None:
            duration_s = require_positive("duration_s", duration_s)
            if duration_s > scenario.duration_s:
                from ucav_jsb.api import load_scenario

                data = scenario.to_dict()
                data["duration_s"] = round(duration_s / dt) * dt
                if scenario.name is None and scenario.source_path is not None:
                    data["name"] = scenario.source_path.stem
                scenario = load_scenario(data, base_dir=scenario.base_dir)
        self.scenario = scenario
        self.surfaces = scenario.surfaces
        self.history_columns = history_columns(self.surfaces)
        stride = scenario.output_stride
        # A stop lands on a recorded step, so the record ends exactly where the flight did.
        self._stop_k = (scenario.n_steps if duration_s is None
                        else min(scenario.n_steps, round(duration_s / (dt * stride)) * stride))
        self.pacer = Pacer(speed, max_behind_s)
        self.speed = self.pacer.speed
        self._publish_stride = max(1, round(publish_period_s / dt))
        self._lock = threading.Lock()
        # what the API serves: the snapshot's JSON, re-encoded when _version moves on (every
        # change to what a snapshot shows bumps it, under _lock)
        self._version = 0
        self._encode_lock = threading.Lock()
        self._encoded = b""
        self._encoded_version = -1
        self._replies: dict[float, bytes] = {}  # since_s -> reply, for _encoded_version
        self._columns_json = json.dumps(list(self.history_columns)).encode()
        self._wake = threading.Event()
        self._done = threading.Event()
        self._pending: deque[_Pending] = deque()
        self._history: deque[list[float]] = deque(
            maxlen=max(1, math.ceil(history_s / (self._publish_stride * dt))) + 1)
        self._latest: list[float] | None = None
        self._extra: dict[str, list[float]] = {}
        self._events: list[dict[str, Any]] = []
        # each event's recovery, as it becomes known: the panel's own once the event's
        # assessment window is over (from the recorded steps it kept, ``_attitude``), the
        # summary's when the flight ends (with recoverable and the reallocation time)
        self._assess_s = float(scenario.control.assess_s)
        self._heading_held = heading_held(scenario.commands.roll_deg,
                                          scenario.commands.heading_deg)
        self._attitude: deque[tuple[float, ...]] = deque(
            maxlen=math.ceil(self._assess_s / (stride * dt)) + 2)
        self._unassessed: list[int] = []  # indices into the lockstep's events
        self._n_events_seen = 0
        self._recovery: dict[int, dict[str, Any]] = {}
        self._final_events: list[dict[str, Any]] | None = None
        self._grade_log: list[dict[str, Any]] = []
        self._operator_log: list[dict[str, Any]] = []
        self._turbulence = scenario.turbulence
        self._paused = False
        self._stop_requested = False
        self._flying = False
        self._ended = False
        self._last_det: dict[str, np.ndarray] | None = None
        self._last_grade: np.ndarray | None = None
        self._thread: threading.Thread | None = None
        self._result: RunResult | None = None
        self._error: BaseException | None = None
        self._wall_start: float | None = None

    # -- the caller's side ------------------------------------------------------------------

    def start(self) -> None:
        if self._thread is not None:
            raise RuntimeError("this live session has already started")
        self._thread = threading.Thread(target=self._fly, name="ucav-jsb-lockstep",
                                        daemon=True)
        self._thread.start()

    def submit(self, kind: str, body: Any = None,
               timeout_s: float = COMMAND_TIMEOUT_S) -> dict[str, Any]:
        """Validate and queue a command, wait until the lockstep applied it, return its reply
        (``at_s`` or ``time_s``: the simulated time it took effect). Raises CommandError for
        a bad body, FlightEnded once the flight is over, TimeoutError if not applied in
        time (it is then withdrawn, never applied later)."""
        pending = _Pending(kind, parse_command(kind, body, self.scenario.manifest))
        with self._lock:
            if self._ended:
                raise FlightEnded("the flight has ended")
            self._pending.append(pending)
        self._wake.set()
        if not pending.done.wait(timeout_s):
            with self._lock:
                if not pending.done.is_set():
                    pending.cancelled = True
                    raise TimeoutError(f"{kind}: not applied within {timeout_s:g} s")
        if pending.error is not None:
            raise pending.error
        assert pending.result is not None
        return pending.result

    def stop(self) -> None:
        """Ask the flight to end at its next recorded step (nothing if it is over)."""
        try:
            self.submit("stop")
        except (FlightEnded, TimeoutError):
            pass

    @property
    def ended(self) -> bool:
        return self._done.is_set()

    def wait(self, timeout_s: float | None = None) -> RunResult | None:
        """The result once the flight is over (None if still flying after ``timeout_s``)."""
        if not self._done.wait(timeout_s):
            return None
        if self._error is not None:
            raise self._error
        return self._result

    def state(self, since_s: float | None = None) -> dict[str, Any]:
        """The latest snapshot (JSON-ready). With ``since_s``, also ``history``: the rows of
        history_columns newer than since_s within the last ``history_s``, column-wise."""
        with self._lock:
            taken = self._take()
            rows = None if since_s is None else self._rows_since(since_s)
        out = self._snapshot(*taken)
        if rows is not None:
            out["history"] = {"columns": list(self.history_columns),
                              "data": [list(c) for c in zip(*rows)] if rows else
                              [[] for _ in self.history_columns]}
        return jsonable(out)

    def state_json(self, since_s: float | None = None) -> bytes:
        """``state(since_s)`` as JSON bytes, what the API serves. The snapshot is encoded once
        per change (by the first request after it) and shared by every request until the
        next, as are the replies with history (pollers that saw the same last row ask for the
        same since_s); the lockstep's lock is held only to take references, never to encode."""
        with self._encode_lock:  # one request encodes a new snapshot, the others reuse it
            with self._lock:
                version = self._version
                fresh = version != self._encoded_version
                taken = self._take() if fresh else None
                reply = None if fresh or since_s is None else self._replies.get(since_s)
                rows = (None if since_s is None or reply is not None
                        else self._rows_since(since_s))
            if taken is not None:
                self._encoded = _ENCODE(self._snapshot(*taken)).encode()
                self._encoded_version = version
                self._replies = {}
            if rows is None:
                return self._encoded if reply is None else reply
            reply = b"".join((self._encoded[:-1], b', "history": {"columns": ',
                              self._columns_json, b', "data": [',
                              _encode_columns(rows, len(self.history_columns)), b"]}}"))
            if len(reply) <= _SHARED_REPLY_BYTES and len(self._replies) < _SHARED_REPLIES:
                self._replies[since_s] = reply
            return reply

    def _take(self) -> tuple:
        """What a snapshot is made of, by reference (the published objects are never
        modified, only replaced); under the lock."""
        return (self._latest, self._extra, [dict(e) for e in self._events],
                list(self._grade_log), self._paused, self._flying and not self._ended,
                self._ended, self._turbulence,
                -self.pacer.lag_s[-1] * 1e3 if self.pacer.lag_s else None, self.pacer.slips,
                self._result.error if self._result is not None else None,
                dict(self._recovery), self._final_events)

    def _rows_since(self, since_s: float) -> list[list[float | None]]:
        """The history rows newer than since_s, oldest first; under the lock. From the end:
        a poll asks for the few rows since its last."""
        new = []
        for row in reversed(self._history):
            if row[0] <= since_s:
                break
            new.append(row)
        new.reverse()
        return new

    def _snapshot(self, latest, extra, events, grades, paused, running, ended, turbulence,
                  lag_ms, slips, error, recovery, final_events) -> dict[str, Any]:
        """The snapshot from what ``_take`` took, JSON-ready."""
        out: dict[str, Any] = {
            "time_s": latest[0] if latest else 0.0, "paused": paused, "running": running,
            "ended": ended, "speed": self.speed, "duration_s": self._stop_k * self.scenario.dt_s,
            "turbulence": turbulence, "scenario": self.scenario.name,
            "surface_names": list(self.surfaces), "assess_s": self._assess_s,
            "pacing": {"lag_ms": lag_ms, "slips": slips}, "error": error}
        out["surfaces"] = {}
        if latest is not None:
            col = {name: latest[i] for i, name in enumerate(self.history_columns)}
            out["attitude_deg"] = {a: col[f"{a}_deg"] for a in ("pitch", "roll", "heading")}
            out["setpoints_deg"] = {a: col[f"{a}_sp_deg"] for a in ("pitch", "roll", "heading")}
            for j, s in enumerate(self.surfaces):
                out["surfaces"][s] = {
                    "command_deg": col[f"{s}_cmd_deg"], "position_deg": col[f"{s}_pos_deg"],
                    "current_a": col[f"{s}_current_a"],
                    "current_model_a": col[f"{s}_current_model_a"],
                    **{k: v[j] for k, v in extra.items()}}
        out["events"] = [self._with_recovery(self._with_detection(e, grades), i, recovery,
                                             final_events)
                         for i, e in enumerate(events)]
        out["detector_outputs"] = grades
        return jsonable(out)

    @staticmethod
    def _with_recovery(ev: dict[str, Any], i: int, recovery: dict[int, dict[str, Any]],
                       final_events: list[dict[str, Any]] | None) -> dict[str, Any]:
        """The event with its ``recovery`` (None until its window is over) and where that
        comes from (``recovery_from``: "panel", the steps the panel kept, without
        recoverable; "summary", the saved summary's, once the flight is over), and the
        summary's ``reallocation_time_s`` then."""
        final = None
        if final_events is not None:
            key = (ev["surface"], ev["at_s"], ev.get("kind") or "loss")
            final = next((f for f in final_events
                          if (f["surface"], f["at_s"], f.get("kind") or "loss") == key), None)
        if final is not None and final.get("recovery") is not None:
            ev["recovery"] = {k: final["recovery"].get(k) for k in RECOVERY_KEYS}
            ev["recovery_from"] = "summary"
            ev["reallocation_time_s"] = final.get("reallocation_time_s")
        elif i in recovery:
            ev["recovery"] = recovery[i]
            ev["recovery_from"] = "panel"
        else:
            ev["recovery"] = None
            ev["recovery_from"] = None
        return ev

    @staticmethod
    def _with_detection(ev: dict[str, Any], grades: list[dict[str, Any]]) -> dict[str, Any]:
        """The event as the panel's log shows it: the first graded output after it on its
        surface (the official scoring is in the saved summary)."""
        ev.setdefault("source", "scenario")
        first = next((g for g in grades
                      if g["surface"] == ev["surface"] and g["time_s"] > ev["at_s"]), None)
        ev["detected_grade"] = None if first is None else first["grade"]
        ev["detection_time_s"] = None if first is None else first["time_s"] - ev["at_s"]
        return ev

    # -- the lockstep thread's side -----------------------------------------------------------

    def _fly(self) -> None:
        from ucav_jsb.api import simulate

        old_interval = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        try:
            result = simulate(self.scenario, step_hook=self._step)
            wall = (time.perf_counter() - self._wall_start) if self._wall_start else None
            result.summary["live"] = jsonable({
                "speed": self.speed, "flown_wall_time_s": wall,
                "pacing": self.pacer.stats(), "operator_log": self._operator_log})
            self._result = result
        except BaseException as exc:  # handed to wait(): the caller decides what it means
            self._error = exc
        finally:
            sys.setswitchinterval(old_interval)
            with self._lock:
                if self._result is not None:
                    self._final_events = [dict(e) for e in
                                          self._result.summary.get("events") or []]
                self._ended = True
                self._paused = False
                self._version += 1
                for p in self._pending:
                    p.error = FlightEnded("the flight ended before the command applied")
                    p.done.set()
                self._pending.clear()
            self._done.set()

    def _step(self, ctl: StepControl) -> bool:
        if not self._flying:
            self._flying = True
            self._wall_start = time.perf_counter()
            self.pacer.anchor(ctl.time_s)
        if self._pending:
            self._apply_pending(ctl)
        while self._paused and not self._stop_requested:
            self._wake.wait(0.05)
            self._wake.clear()
            if self._pending:
                self._apply_pending(ctl)
        self.pacer.wait(ctl.time_s)
        d = ctl.detector_outputs
        if d is not None:
            self._last_det = d
            self._note_grades(ctl.time_s, d)
        k = ctl.k
        if k % ctl.output_stride == 0:
            self._keep_attitude(ctl)
        stop = k >= self._stop_k or (self._stop_requested and k % ctl.output_stride == 0)
        if stop or k % self._publish_stride == 0:
            self._publish(ctl)
        return stop

    def _keep_attitude(self, ctl: StepControl) -> None:
        """At a recorded step: keep what the recovery figures read (the record's own values:
        the state and setpoints of this step) and assess every event whose window is over
        (``ucav_jsb.results.recovery.assess``, as the summary does on the record)."""
        fs = ctl.flight_state
        sp = ctl.setpoints_rad()
        t = ctl.time_s
        self._attitude.append((t, fs[_FS_THETA] * RAD_TO_DEG, sp[0] * RAD_TO_DEG,
                               fs[_FS_PHI] * RAD_TO_DEG, sp[1] * RAD_TO_DEG,
                               fs[_FS_PSI] * RAD_TO_DEG, sp[2] * RAD_TO_DEG, fs[_FS_ALT]))
        events = ctl.events
        if len(events) > self._n_events_seen:
            self._unassessed += range(self._n_events_seen, len(events))
            self._n_events_seen = len(events)
        due = [i for i in self._unassessed
               if t >= events[i]["at_s"] + self._assess_s - 1e-9]
        if not due:
            return
        rows = np.array(self._attitude)
        err = attitude_error_deg(*(rows[:, c] for c in range(1, 7)), self._heading_held)
        figures = {i: assess(rows[:, 0], err, rows[:, 7], rows[:, 3], rows[:, 1],
                             float(events[i]["at_s"]), self._assess_s, None) for i in due}
        with self._lock:
            for i, f in figures.items():
                self._recovery[i] = {k: f.get(k) for k in RECOVERY_KEYS}  # recoverable: None
            self._version += 1
        self._unassessed = [i for i in self._unassessed if i not in figures]

    def _note_grades(self, t: float, d: dict[str, np.ndarray]) -> None:
        g = d["grade"]
        if self._last_grade is None:
            self._last_grade = g.copy()
            return
        if np.array_equal(g, self._last_grade, equal_nan=True):
            return
        changed = np.flatnonzero(g != self._last_grade)
        with self._lock:
            for j in changed:
                self._grade_log.append({"time_s": t, "surface": self.surfaces[j],
                                        "grade": round(float(g[j]), 10),
                                        "failure_est": float(d["failure_est"][j])})
            self._version += 1
        self._last_grade[:] = g

    def _apply_pending(self, ctl: StepControl) -> None:
        with self._lock:
            while self._pending:
                p = self._pending.popleft()
                if p.cancelled:
                    continue
                try:
                    p.result = self._apply(ctl, p.kind, p.command)
                    self._operator_log.append({"time_s": ctl.time_s, "command": p.kind,
                                               **p.command.model_dump(exclude_none=True)})
                except Exception as exc:  # refused by the simulation: the flight goes on
                    p.error = exc
                p.done.set()
        self._publish(ctl)

    def _apply(self, ctl: StepControl, kind: str, c: Any) -> dict[str, Any]:
        t = ctl.time_s
        if kind in ("damage", "clear"):
            ev = ctl.damage(c.surface, c.failure_rate if kind == "damage" else 0.0)
            return dict(ev)
        if kind == "setpoints":
            ctl.set_setpoints(*(None if v is None else v * DEG
                                for v in (c.pitch_deg, c.roll_deg, c.heading_deg)))
            return {"at_s": t, **c.model_dump(exclude_none=True)}
        if kind == "turbulence":
            ctl.set_turbulence(c.level)
            self._turbulence = c.level
            return {"at_s": t, "level": c.level}
        if kind == "pause":
            self._paused = True
        elif kind == "resume":
            if self._paused:
                self.pacer.anchor(t)  # paused wall time is not flown, nor caught up
            self._paused = False
        elif kind == "stop":
            self._stop_requested = True
        return {"time_s": t, "paused": self._paused, "stopping": self._stop_requested}

    def _publish(self, ctl: StepControl) -> None:
        fs = ctl.flight_state
        sp = ctl.setpoints_rad()
        d = self._last_det
        nan = np.full(len(self.surfaces), np.nan)
        model, f_est, grade, obs = ((d["current_model_a"], d["failure_est"], d["grade"],
                                     d["observable"]) if d is not None else (nan,) * 4)
        sp_head = sp[2] * RAD_TO_DEG
        row = np.concatenate([
            [ctl.time_s, fs[_FS_THETA] * RAD_TO_DEG, fs[_FS_PHI] * RAD_TO_DEG,
             sp_head + _wrap_deg(fs[_FS_PSI] * RAD_TO_DEG - sp_head),
             sp[0] * RAD_TO_DEG, sp[1] * RAD_TO_DEG, sp_head],
            ctl.command_rad * RAD_TO_DEG, ctl.position_rad * RAD_TO_DEG, ctl.sample_current_a,
            model, 1.0 - f_est, 1.0 - grade, 1.0 - ctl.failure_true]).tolist()
        row = jsonable(row)  # NaN (no detector output yet) as None: rows go to JSON as they are
        extra = {"failure_est": f_est.tolist(), "grade": grade.tolist(),
                 "observable": obs.tolist(), "failure_true": ctl.failure_true.tolist()}
        with self._lock:
            if self._history and self._history[-1][0] >= row[0]:
                self._history.pop()  # a forced publish at a step already published
            self._history.append(row)
            self._latest = row
            self._extra = extra
            if len(self._events) != len(ctl.events):
                self._events = [dict(e) for e in ctl.events]
            self._version += 1


__all__ = ["LiveSession", "FlightEnded", "history_columns"]
