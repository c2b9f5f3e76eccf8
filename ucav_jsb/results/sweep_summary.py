"""A sweep's results as numbers: the summary table (one row per case x damage event) and the
headline figures, computed from the case records alone. No files and no drawing here: the
case store writes the table, the report draws from it.
"""

from __future__ import annotations

import io
import json
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pandas is imported on use: the sweep's worker processes never build tables
    import pandas as pd

from ucav_jsb.faults import DIAGNOSIS_KINDS, FAULT_KINDS, NO_AUTHORITY
from ucav_jsb.results.intervals import poisson_rate_interval, wilson_interval
from ucav_jsb.results.recovery import RECOVERY_KEYS
from ucav_jsb.results.scoring import FLOWN_OUTCOMES, OUTCOMES

EVENT_KEYS = ("surface", "at_s", "kind", "failure_rate", "detected_kind", "detected_grade",
              "detected_failure_rate", "detection_time_s", "kind_time_s", "outcome",
              "regrades", "reallocation_time_s", "calibration_suspect")
SUMMARY_COLUMNS = ["index", "case_id", "run", "seed", "status", "error", *EVENT_KEYS,
                   *RECOVERY_KEYS, "false_alarms", "sim_time_s", "wall_time_s"]
# the grid keys go between the case's identity and its outcome
_GRID_AT = SUMMARY_COLUMNS.index("status")


def summary_columns(grid_keys: list[str]) -> list[str]:
    return SUMMARY_COLUMNS[:_GRID_AT] + list(grid_keys) + SUMMARY_COLUMNS[_GRID_AT:]


def summary_rows(records: list[dict[str, Any]], grid_keys: list[str]) -> list[dict[str, Any]]:
    """One row per case and damage event; a case without events (or that failed) gets one."""
    rows = []
    for r in records:
        s = r.get("summary") or {}
        base = {"index": r["index"], "case_id": r["case_id"], "run": r.get("run"),
                "seed": r.get("seed"), "status": r.get("status"), "error": r.get("error"),
                "false_alarms": len(s.get("false_alarms", []) or []),
                "sim_time_s": s.get("sim_time_s"), "wall_time_s": r.get("wall_time_s")}
        for k in grid_keys:
            v = r.get("values", {}).get(k)
            base[k] = v if not isinstance(v, (dict, list)) else json.dumps(v, sort_keys=True)
        for ev in s.get("events") or [{}]:
            row = dict(base)
            for k in EVENT_KEYS:
                row[k] = ev.get(k)
            recovery = ev.get("recovery") or {}
            for k in RECOVERY_KEYS:
                row[k] = recovery.get(k)
            rows.append(row)
    return rows


def event_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in summary_rows(records, []) if r.get("surface")]


def summary_csv_text(records: list[dict[str, Any]], grid_keys: list[str]) -> str:
    """summary.csv's text: empty cells for None, the same bytes for equal records."""
    import pandas as pd

    cols = summary_columns(grid_keys)
    frame = pd.DataFrame(summary_rows(records, grid_keys), columns=cols)
    return frame.to_csv(index=False, lineterminator="\n")


def read_summary_csv(source: Any) -> "pd.DataFrame":
    """summary.csv as a frame: only empty cells are missing (an error message "NA" stays
    text), and case ids stay text even when one is all digits."""
    import pandas as pd

    return pd.read_csv(source, keep_default_na=False, na_values=[""],
                       dtype={"case_id": str})


def summary_frame(records: list[dict[str, Any]], grid_keys: list[str]) -> "pd.DataFrame":
    """The summary table as summary.csv holds it: built by reading the CSV text back, so the
    frame in memory, summary.csv and summary.parquet have the same rows, columns and dtypes
    (a column of None is the float NaN column a reader of the CSV gets, not objects)."""
    return read_summary_csv(io.StringIO(summary_csv_text(records, grid_keys)))


def _rates(events: list[dict[str, Any]], records: list[dict[str, Any]]) -> dict[str, Any]:
    """Outcome counts, rates over the flown events, detection-time statistics of the
    detected ones, and false alarms per hour of the given cases' flight."""
    counts = {o: sum(e.get("outcome") == o for e in events) for o in OUTCOMES}
    flown = sum(counts[o] for o in FLOWN_OUTCOMES)
    observable = flown - counts["unobservable"]
    times = np.array([e["detection_time_s"] for e in events
                      if e.get("outcome") == "detected" and e["detection_time_s"] is not None])
    flight_h = sum((r.get("summary") or {}).get("sim_time_s") or 0.0 for r in records) / 3600
    n_fa = sum(len((r.get("summary") or {}).get("false_alarms") or []) for r in records)

    shares = {"detected_pct": (counts["detected"], flown),
              "unstable_pct": (counts["unstable"], flown),
              "wrong_grade_pct": (counts["wrong_grade"], flown),
              "wrong_kind_pct": (counts["wrong_kind"], flown),
              "missed_pct": (counts["missed"], flown),
              "unobservable_pct": (counts["unobservable"], flown),
              "detected_observable_pct": (counts["detected"], observable)}
    # survival, when the events' recovery was assessed (records saved before it have none)
    survival = {}
    if any(e.get("survived") is not None for e in events):
        figures = _recovery_figures(events)
        survival = {k: figures[k] for k in _SURVIVAL_KEYS}
    return {
        "events": len(events), "flown_events": flown, "outcomes": counts,
        **{key: _pct(n, of) for key, (n, of) in shares.items()},
        **{f"{key}_ci": _pct_interval(n, of) for key, (n, of) in shares.items()},
        "regrades": int(sum(e.get("regrades") or 0 for e in events)),
        "median_detection_s": float(np.median(times)) if len(times) else float("nan"),
        "p95_detection_s": float(np.percentile(times, 95)) if len(times) else float("nan"),
        "max_detection_s": float(times.max()) if len(times) else float("nan"),
        "false_alarms": n_fa, "flight_hours": flight_h,
        "false_alarms_per_hour": n_fa / flight_h if flight_h > 0 else float("nan"),
        "false_alarms_per_hour_ci": list(poisson_rate_interval(n_fa, flight_h)),
        **survival,
    }


NO_OUTPUT = "no output"
# a first output that was right (no_authority is a right kind where scoring says so)
RIGHT = ("detected", "unstable")


def _event_kind(e: dict[str, Any]) -> str:
    return e.get("kind") or "loss"


def kind_confusion(events: list[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """True kind x the kind of the first output in the event's window ('no output' when there
    was none), counts over the flown events that were observable to the truth."""
    cols = [*DIAGNOSIS_KINDS, NO_OUTPUT]
    out = {k: dict.fromkeys(cols, 0) for k in FAULT_KINDS[1:]}
    for e in events:
        if e.get("outcome") not in FLOWN_OUTCOMES or e.get("outcome") == "unobservable":
            continue
        true = _event_kind(e)
        out.setdefault(true, dict.fromkeys(cols, 0))
        out[true][e.get("detected_kind") or NO_OUTPUT] += 1
    return out


def _pct(n: int, of: int) -> float:
    return 100.0 * n / of if of else float("nan")


def _pct_interval(n: int, of: int) -> list[float]:
    """The Wilson 95 % interval of the share n / of, in per cent (NaN, NaN for no events)."""
    lo, hi = wilson_interval(n, of)
    return [100.0 * lo, 100.0 * hi]


def _stats(x: list[float]) -> dict[str, float]:
    a = np.asarray(x, dtype=float)
    nan = float("nan")
    return {"median": float(np.median(a)) if len(a) else nan,
            "p95": float(np.percentile(a, 95)) if len(a) else nan,
            "max": float(a.max()) if len(a) else nan}


def kind_rates(events: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per true kind, over its flown events: how many were observable, the share whose first
    output named the right kind, the outcomes, and the time to the right kind (``kind_time_s``
    of the events whose first output named it; for oscillatory also in periods of the
    injected frequency)."""
    out: dict[str, dict[str, Any]] = {}
    for kind in FAULT_KINDS[1:]:
        evs = [e for e in events if _event_kind(e) == kind
               and e.get("outcome") in FLOWN_OUTCOMES]
        obs = [e for e in evs if e.get("outcome") != "unobservable"]
        right = [e for e in obs if e.get("detected_kind") == kind
                 or (e.get("detected_kind") == NO_AUTHORITY and e.get("outcome") in RIGHT)]
        times = [e["kind_time_s"] for e in right if e.get("kind_time_s") is not None]
        row = {"flown_events": len(evs), "observable_events": len(obs),
               "right_kind": len(right), "right_kind_pct": _pct(len(right), len(obs)),
               "right_kind_pct_ci": _pct_interval(len(right), len(obs)),
               "outcomes": {o: sum(e.get("outcome") == o for e in evs) for o in FLOWN_OUTCOMES},
               "time_to_kind_s": _stats(times)}
        if kind == "oscillatory":
            periods = [e["kind_time_s"] * e["frequency_hz"] for e in right
                       if e.get("kind_time_s") is not None and e.get("frequency_hz")]
            row["time_to_kind_periods"] = _stats(periods)
        out[kind] = row
    return out


def headline(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The numbers a reader wants first. Rates are over every *flown* event (below_resolution
    and not_flown left out); "% of observable" leaves the truth-unobservable ones out too.
    Every share ``X_pct`` has its Wilson 95 % interval as ``X_pct_ci`` ([low, high], per
    cent), the false alarms per hour their exact Poisson 95 % interval
    (``false_alarms_per_hour_ci``).
    Detection times are those of the detected events. ``kinds``: per fault kind (see
    ``kind_rates``); ``kind_isolation_pct``: the share of the observable flown events whose
    first output named the right kind. When the events carry a recovery block: the share
    that survived (``survived_pct``) and of the recoverable ones (``survived_recoverable_pct``),
    each with its interval, and ``recovery_by_mode`` (see ``recovery_by_mode``)."""
    failed = [r for r in records if r.get("status") != "ok"]
    ev = event_rows(records)
    # the summaries' own events: they carry each kind's parameters (frequency_hz, ...)
    full = [e for r in records for e in (r.get("summary") or {}).get("events") or []]
    kinds = kind_rates(full)
    n_obs = sum(k["observable_events"] for k in kinds.values())
    n_right = sum(k["right_kind"] for k in kinds.values())
    conf = kind_confusion(full)

    def named_as(true: str, named: str) -> tuple[float, list[float]]:
        n, of = conf[true][named], kinds[true]["observable_events"]
        return _pct(n, of), _pct_interval(n, of)

    by_mode = recovery_by_mode(records)
    return {"cases": len(records), "failed_cases": len(failed),
            "left_envelope_cases": sum(r.get("status") == "left_envelope" for r in records),
            **_rates(ev, records),
            "kind_isolation_pct": _pct(n_right, n_obs),
            "kind_isolation_pct_ci": _pct_interval(n_right, n_obs), "kinds": kinds,
            "kind_confusion": conf,
            # motor faults and losses taken for each other, of the observable
            **dict(zip(("motor_named_loss_pct", "motor_named_loss_pct_ci"),
                       named_as("motor", "loss"))),
            **dict(zip(("loss_named_motor_pct", "loss_named_motor_pct_ci"),
                       named_as("loss", "motor"))),
            **({"recovery_by_mode": by_mode} if by_mode else {})}


# --------------------------------------------------------------------------------------------
# recovery by command-path mode
# --------------------------------------------------------------------------------------------

# Only the detector-following modes measure the detector's timing as the allocator saw it.
DETECTOR_MODES = ("detector", "detector_raw")


def control_mode(control: dict[str, Any] | None) -> tuple[str, str, float | None]:
    """(allocation, reconfigure, truth latency [s] or None) of a case's control block; an
    absent block is the default mixer."""
    c = control or {}
    allocation = c.get("allocation") or "mixer"
    reconfigure = c.get("reconfigure") or "none"
    latency = None
    if reconfigure == "truth":
        latency = float(c.get("latency_s") or 0.0)
    return allocation, reconfigure, latency


def mode_label(mode: tuple[str, str, float | None]) -> str:
    """How a mode is named in the report: "mixer", "wls", "wls + detector", "wls + truth
    at 0.2 s"."""
    allocation, reconfigure, latency = mode
    if reconfigure == "none":
        return allocation
    if reconfigure == "truth":
        return f"{allocation} + truth at {latency:g} s"
    return f"{allocation} + {reconfigure}"


def _mode_order(mode: tuple[str, str, float | None]) -> tuple:
    allocation, reconfigure, latency = mode
    rank = {"none": 0, "detector": 1, "detector_raw": 2, "truth": 3}.get(reconfigure, 4)
    return (allocation != "mixer", rank, latency or 0.0, allocation, reconfigure)


def case_controls(records: list[dict[str, Any]]) -> dict[int, dict[str, Any]]:
    """Each case's control block, by case index, as its summary gives it (else its swept
    ``control`` value)."""
    out = {}
    for r in records:
        c = (r.get("summary") or {}).get("control") or (r.get("values") or {}).get("control")
        out[r["index"]] = c if isinstance(c, dict) else {}
    return out


def _spread(x: list[float]) -> dict[str, float]:
    a = np.asarray(x, dtype=float)
    nan = float("nan")
    return {"median": float(np.median(a)) if len(a) else nan,
            "p95": float(np.percentile(a, 95)) if len(a) else nan}


_SURVIVAL_KEYS = ("assessed_events", "recoverable_events", "survived", "survived_recoverable",
                  "survived_pct", "survived_pct_ci", "survived_recoverable_pct",
                  "survived_recoverable_pct_ci")
_ERROR_FIGURES = ("rms_attitude_error_deg", "peak_attitude_error_deg", "altitude_lost_m")


def _recovery_figures(events: list[dict[str, Any]]) -> dict[str, Any]:
    """Survival (of the recoverable events and of all), with Wilson intervals, and the
    spread (median, p95) of the attitude errors and altitude lost, over the events whose
    recovery was assessed (``survived`` not None) -- the errors over the recoverable ones
    and over all."""
    assessed = [e for e in events if e.get("survived") is not None]
    able = [e for e in assessed if e.get("recoverable") is True]
    k_all = sum(bool(e["survived"]) for e in assessed)
    k_able = sum(bool(e["survived"]) for e in able)
    out: dict[str, Any] = {
        "assessed_events": len(assessed), "recoverable_events": len(able),
        "survived": k_all, "survived_recoverable": k_able,
        "survived_pct": _pct(k_all, len(assessed)),
        "survived_pct_ci": _pct_interval(k_all, len(assessed)),
        "survived_recoverable_pct": _pct(k_able, len(able)),
        "survived_recoverable_pct_ci": _pct_interval(k_able, len(able))}
    for group, evs in (("recoverable", able), ("all", assessed)):
        out[group] = {k: _spread([e[k] for e in evs if e.get(k) is not None])
                      for k in _ERROR_FIGURES}
    return out


def recovery_by_mode(records: list[dict[str, Any]],
                     controls: dict[int, dict[str, Any]] | None = None
                     ) -> list[dict[str, Any]]:
    """Per command-path mode (allocation, reconfigure and the truth's latency), what the
    events' recovery blocks give (``_recovery_figures``), the mixer first, then wls without
    reconfiguration, after the detector, after its raw estimate, after the truth by latency.
    ``controls`` maps a case index to its control block (default: the summaries'). [] when no
    event has a recovery block."""
    controls = case_controls(records) if controls is None else controls
    groups: dict[tuple, list[dict[str, Any]]] = {}
    cases: dict[tuple, int] = {}
    for r in records:
        evs = [e for e in summary_rows([r], []) if e.get("surface")]
        mode = control_mode(controls.get(r["index"]))
        cases[mode] = cases.get(mode, 0) + 1
        groups.setdefault(mode, []).extend(evs)
    if not any(e.get("survived") is not None for evs in groups.values() for e in evs):
        return []
    return [{"mode": mode_label(m), "allocation": m[0], "reconfigure": m[1],
             "latency_s": m[2], "cases": cases[m], **_recovery_figures(groups[m])}
            for m in sorted(groups, key=_mode_order)]


def detection_times_by_method(records: list[dict[str, Any]],
                              controls: dict[int, dict[str, Any]] | None = None,
                              methods: dict[int, str] | None = None
                              ) -> dict[str, dict[str, Any]]:
    """Per detector method (``methods``: case index -> method label; default the summaries'
    ``detector.method``), the median detection time [s] of the events with a right output in
    their window (``detection_time_s``), of every kind and of the losses alone (the graded
    failure rate the paper times; a jam is named from the tracking error, by either method),
    in the cases whose allocation followed the detector (``reconfigure: detector``; the
    ``detector_raw`` ones when the sweep has none): ``{method: {"median_s": t, "events": n,
    "loss_median_s": t_loss, "loss_events": n_loss, "mode": "detector"}}`` (``loss_median_s``
    NaN without a detected loss)."""
    controls = case_controls(records) if controls is None else controls
    if methods is None:
        methods = {r["index"]: ((r.get("summary") or {}).get("detector") or {}).get("method")
                   for r in records}
    for mode in DETECTOR_MODES:
        times: dict[str, list[tuple[float, bool]]] = {}
        for r in records:
            if control_mode(controls.get(r["index"]))[1] != mode or not methods.get(r["index"]):
                continue
            for e in (r.get("summary") or {}).get("events") or []:
                if e.get("detection_time_s") is not None:
                    times.setdefault(methods[r["index"]], []).append(
                        (e["detection_time_s"], (e.get("kind") or "loss") == "loss"))
        if times:
            out = {}
            for m, tk in times.items():
                every = [t for t, _ in tk]
                loss = [t for t, is_loss in tk if is_loss]
                out[m] = {"median_s": float(np.median(every)), "events": len(every),
                          "loss_median_s": float(np.median(loss)) if loss else float("nan"),
                          "loss_events": len(loss), "mode": mode}
            return out
    return {}


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _bins(values: list[Any], max_levels: int = 8, n_bins: int = 5) -> list[tuple[str, Any]]:
    """(label, membership test) per bin: each value of a key with few distinct values, or
    equal-count bins of a numeric key with many."""
    distinct = sorted({json.dumps(v, sort_keys=True) for v in values})
    numeric = all(_is_number(v) for v in values)
    if len(distinct) <= max_levels or not numeric:
        levels = sorted({json.dumps(v, sort_keys=True): v for v in values}.items(),
                        key=lambda kv: (not numeric, kv[1] if numeric else kv[0]))
        return [(v if isinstance(v, str) else k,
                 (lambda x, k=k: json.dumps(x, sort_keys=True) == k)) for k, v in levels]
    edges = np.quantile(np.asarray(values, dtype=float), np.linspace(0.0, 1.0, n_bins + 1))
    out = []
    for i in range(n_bins):
        lo, hi = float(edges[i]), float(edges[i + 1])
        last = i == n_bins - 1
        out.append((f"{lo:.4g} .. {hi:.4g}",
                    (lambda v, lo=lo, hi=hi, last=last: _is_number(v)
                     and (lo <= v <= hi if last else lo <= v < hi))))
    return out


def breakdown(records: list[dict[str, Any]], keys: list[str]) -> dict[str, dict[str, Any]]:
    """Where it breaks: for every swept or drawn key (and the damaged surface), the outcome
    rates, false alarms per hour and detection times per value, or per bin of a numeric key.
    ``{key: {"numeric": bool, "rows": [{"value": label, "centre": x or None, ...rates}]}}``.

    A key whose rows (of two or more) group the same cases and events as an earlier key's is
    the same breakdown and left out: a swept ``damage[0].surface`` is the damaged surface."""
    out: dict[str, dict[str, Any]] = {}
    seen: set[frozenset] = set()
    ok = [r for r in records if r.get("status") == "ok"]
    dims = list(keys) + (["surface"] if "surface" not in keys else [])
    for key in dims:
        def value_of(r: dict[str, Any], ev: dict[str, Any] | None = None) -> Any:
            if key == "surface":
                return ev.get("surface") if ev is not None else None
            return (r.get("values") or {}).get(key)

        if key == "surface":
            vals = [e.get("surface") for r in ok for e in (r["summary"].get("events") or [])]
        else:
            vals = [value_of(r) for r in ok]
        vals = [v for v in vals if v is not None]
        if not vals:
            continue
        numeric = all(_is_number(v) for v in vals)
        rows = []
        groups = []  # per row: the cases and the (case, event number) pairs in it
        for label, member in _bins(vals):
            if key == "surface":
                pairs = [(r["index"], n, e) for r in ok
                         for n, e in enumerate(r["summary"].get("events") or [])
                         if member(e.get("surface"))]
                recs = [r for r in ok if any(member(e.get("surface"))
                                             for e in (r["summary"].get("events") or []))]
            else:
                recs = [r for r in ok if member(value_of(r))]
                pairs = [(r["index"], n, e) for r in recs
                         for n, e in enumerate(r["summary"].get("events") or [])]
            evs = [e for _, _, e in pairs]
            groups.append((frozenset(r["index"] for r in recs),
                           frozenset((i, n) for i, n, _ in pairs)))
            inside = [float(v) for v in vals if member(v)] if numeric else []
            rows.append({"value": label, "cases": len(recs),
                         "centre": float(np.median(inside)) if inside else None,
                         **_rates(evs, recs)})
        partition = frozenset(groups)
        if len(rows) > 1 and partition in seen:
            continue
        seen.add(partition)
        out[key] = {"numeric": numeric, "rows": rows}
    return out
