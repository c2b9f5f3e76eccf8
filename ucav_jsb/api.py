"""The library's face: the calls a notebook, a script or the CLI makes.

    scenario = ucav_jsb.load_scenario("scenarios/paper_fig7_constant.yaml")
    result = ucav_jsb.simulate(scenario)
    result.events, result.timeseries, result.plot(), result.save("out/fig7")

Data flows one way: scenario -> lockstep (``sim``) -> record -> scoring (``results``) ->
files and figures. The detector is built here from the scenario's settings and the aircraft's
design data, flown by the lockstep, and its graded outputs scored against the truth here —
the detector package itself never sees the truth.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ucav_jsb import __version__
from ucav_jsb import progress as progress_mod
from ucav_jsb.config.scenario import Scenario, load_scenario as _load_scenario_file
from ucav_jsb.config.scenario import scenario_from_dict
from ucav_jsb.config.sweep import Sweep, case_id, load_sweep as _load_sweep_file
from ucav_jsb.config.sweep import sweep_from_dict
from ucav_jsb.results.run import RunResult


def load_scenario(source: str | Path | Mapping[str, Any],
                  base_dir: str | Path | None = None) -> Scenario:
    """A validated scenario from a YAML file or a mapping.

    Parameters
    ----------
    source : str, Path or mapping
        A scenario YAML file, or its content as a mapping (the keys of the scenario reference).
    base_dir : str or Path, optional
        Where relative paths in a mapping resolve (aircraft folder, bench files); default the
        working folder. A file's relative paths resolve against the file's own folder.

    Returns
    -------
    Scenario
        The validated scenario, every default filled in.

    Raises
    ------
    ScenarioError
        Bad input; its ``problems`` lists every problem as (key path, message).
    """
    if isinstance(source, Mapping):
        return scenario_from_dict(source, base_dir=Path(base_dir or Path.cwd()))
    return _load_scenario_file(source)


def load_sweep(source: str | Path | Mapping[str, Any],
               base_dir: str | Path | None = None) -> Sweep:
    """A validated sweep from a YAML file or a mapping, every case built and checked.

    Parameters
    ----------
    source : str, Path or mapping
        A sweep YAML file (``base``, ``grid``, ``monte_carlo``; see the sweep reference), or its
        content as a mapping.
    base_dir : str or Path, optional
        Where relative paths in a mapping resolve; default the working folder.

    Returns
    -------
    Sweep
        The sweep with its expanded cases.

    Raises
    ------
    ScenarioError
        A case or the sweep's own keys are bad; ``problems`` names each key.
    """
    if isinstance(source, Mapping):
        return sweep_from_dict(source, Path(base_dir or Path.cwd()))
    return _load_sweep_file(Path(source))


class _FlownDetector:
    """The detector as the lockstep drives it: one Sample and the flight computer's own
    surface commands in, this sample's outputs out."""

    def __init__(self, det, settings):
        self.det = det
        self.settings = settings
        # the probe offset the detector asks the command path to add (None: no probing)
        self.probe_rad = det.probe_rad

    def update(self, sample, command_rad):
        return self.det.update(sample.current_a, sample.position_rad, command_rad,
                               sample.flight_state, sample.pitot_pa)


class _FlownMotion(_FlownDetector):
    """The motion method as the lockstep drives it: deflections, flight state, gyro and pitot
    in (no current)."""

    def update(self, sample, command_rad):
        return self.det.update(sample.position_rad, sample.flight_state, sample.gyro_rad_s,
                               sample.pitot_pa)


class _FlownFused(_FlownDetector):
    """The fused method as the lockstep drives it: every signal of both methods in."""

    def update(self, sample, command_rad):
        return self.det.update(sample.current_a, sample.position_rad, command_rad,
                               sample.flight_state, sample.gyro_rad_s, sample.pitot_pa)


def _detector_factory(scenario: Scenario) -> Callable | None:
    """What the lockstep calls to build the scenario's detector (None for method none)."""
    from ucav_jsb.detector import FailureDetector, OnboardModel
    from ucav_jsb.detector.isolation import DiagnosingDetector, FaultIsolator

    settings = scenario.detector
    if settings.method == "none":
        return None
    if settings.method == "motion":
        from ucav_jsb.detector.motion import MotionDetector, MotionModel

        def motion_factory(scenario, sensor_cfg, dt_s):
            model = MotionModel.from_aircraft(scenario.aircraft_dir)
            return _FlownMotion(MotionDetector(settings, model,
                                               sensor_cfg.sample_period_s or dt_s), settings)

        return motion_factory
    if settings.method == "fused":
        from ucav_jsb.detector.fused import FusedDetector
        from ucav_jsb.detector.motion import MotionModel

        def fused_factory(scenario, sensor_cfg, dt_s):
            me = settings.model_error
            return _FlownFused(FusedDetector.build(
                settings, OnboardModel.from_aircraft(scenario.aircraft_dir, me.hinge_scale,
                                                     me.motor_scale),
                MotionModel.from_aircraft(scenario.aircraft_dir),
                sensor_cfg.sample_period_s or dt_s), settings)

        return fused_factory

    def factory(scenario, sensor_cfg, dt_s):
        me = settings.model_error
        model = OnboardModel.from_aircraft(scenario.aircraft_dir, me.hinge_scale,
                                           me.motor_scale)
        period = sensor_cfg.sample_period_s or dt_s
        estimator = FailureDetector(settings, model, period)
        isolator = FaultIsolator(settings, model, period)
        return _FlownDetector(DiagnosingDetector(estimator, isolator), settings)

    return factory


def _provenance(scenario: Scenario) -> dict[str, Any]:
    return {"scenario_hash": case_id(scenario.to_dict()), "seed": scenario.seed,
            "ucav_jsb_version": __version__}


def simulate(scenario: Scenario | str | Path | Mapping[str, Any], *, detector: bool = True,
             progress: progress_mod.ProgressArg = False,
             on_sample: Callable[[Any, dict[str, np.ndarray] | None], None] | None = None,
             step_hook: Callable[[Any], bool] | None = None,
             on_compile: progress_mod.CompileHook | None = None) -> RunResult:
    """Fly a scenario with its detector, and score the detector against the truth.

    Parameters
    ----------
    scenario : Scenario, str, Path or mapping
        What to fly: a loaded scenario, a YAML path or a mapping (see ``load_scenario``).
    detector : bool, default True
        False flies without a detector (as ``detector: {method: none}``).
    progress : bool or callable, default False
        True for a bar on stderr, or a callable ``(done_steps, total_steps)``.
    on_sample : callable, optional
        ``on_sample(sample, detector_outputs)`` for every sensor sample (reused buffers: copy
        what you keep), as FMPy's step callback.
    step_hook : callable, optional
        ``step_hook(control)`` between steps (``ucav_jsb.sim.stepcontrol.StepControl``; the
        live mode paces and commands through it); damage it applies is scored like the
        scheduled events.
    on_compile : callable, optional
        Gets a ``ucav_jsb.progress.CompileNotice`` as a kernel compile starts and ends.

    Returns
    -------
    RunResult
        The time history (``timeseries``, SI and degrees, one row per recorded step), the
        summary (``summary``: trim, events with their detection outcome, false alarms,
        timings) and ``plot()`` / ``save()``.

    Raises
    ------
    ScenarioError
        Bad input. A failure in flight or at trim never raises: the result says
        ``completed=False`` with its ``error`` and keeps the time history up to it.

    Notes
    -----
    The flight's numba kernels are compiled (or loaded from numba's cache) first, once per
    process (``ucav_jsb.kernels.warm_up``): the summary's ``wall_time_s`` is the flight alone
    and ``compile_time_s`` what compiling cost (0.0 when the cache had every kernel).
    """
    from ucav_jsb.kernels import warm_up

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    compiled = warm_up(sc, on_compile, detector=detector)
    return _simulate(sc, detector=detector, progress=progress, on_sample=on_sample,
                     step_hook=step_hook, compile_time_s=compiled.compile_time_s)


def _simulate(sc: Scenario, *, detector: bool = True,
              progress: progress_mod.ProgressArg = False,
              on_sample: Callable[[Any, dict[str, np.ndarray] | None], None] | None = None,
              step_hook: Callable[[Any], bool] | None = None,
              compile_time_s: float = 0.0) -> RunResult:
    """``simulate`` without the warm-up: the flight as it comes."""
    from ucav_jsb.results.columns import column_names
    from ucav_jsb.results.scoring import score_flight
    from ucav_jsb.sim.lockstep import RunFailure, fly, load_actuators_for
    from ucav_jsb.sim.stepcontrol import event_record

    name = sc.name or (sc.source_path.stem if sc.source_path else "scenario")
    factory = _detector_factory(sc) if detector else None
    callback, close = progress_mod.resolve(progress, f"flying {name}")
    try:
        flight = fly(sc, factory, progress=callback, on_sample=on_sample,
                     step_hook=step_hook)
    except RunFailure as exc:
        cols = column_names(factory is not None, sc.surfaces,
                            sc.control.allocation == "wls")
        empty = pd.DataFrame({c: pd.Series(dtype="float64") for c in cols}).set_index("time_s")
        summary = {"scenario": name, "completed": False, "error": str(exc),
                   "error_time_s": exc.time_s, "sim_time_s": 0.0, "wall_time_s": None,
                   "compile_time_s": compile_time_s, "realtime_factor": None, "trim": None,
                   "events": [], "false_alarms": [], **_provenance(sc)}
        return RunResult(empty, summary)
    finally:
        close()

    frame = pd.DataFrame(flight.data, columns=flight.columns).set_index("time_s")
    wall = flight.wall_time_s
    summary: dict[str, Any] = {
        "scenario": flight.scenario_name, "completed": flight.completed, "error": flight.error,
        "error_time_s": flight.error_time_s, "sim_time_s": flight.sim_time_s,
        "wall_time_s": wall, "compile_time_s": compile_time_s,
        "realtime_factor": flight.sim_time_s / wall if wall > 0 else float("inf"),
        "trim": flight.trim, "left_envelope": flight.left_envelope, "events": flight.events}
    if flight.rig is not None:
        summary["rig"] = flight.rig
    if isinstance(flight.detector, _FlownDetector):
        t = frame.index.to_numpy()
        truth_current = {s: np.abs(frame[f"{s}_hinge_nm"].to_numpy()) * k
                         for s, k in zip(sc.surfaces, flight.amps_per_hinge_nm)}
        travel = [math.degrees(p.travel_rad) for p in load_actuators_for(sc.aircraft_dir)]
        truth_error = {s: np.abs(np.clip(frame[f"{s}_cmd_deg"].to_numpy(), -lim, lim)
                                 - frame[f"{s}_pos_deg"].to_numpy())
                       for s, lim in zip(sc.surfaces, travel)}
        scheduled = [event_record(e) for e in sc.damage_schedule()]
        # The flown events in the order they were applied (live ones among them), then the
        # scheduled ones the record never reached; the flown scheduled ones are a prefix of
        # the schedule, so a run without live events scores exactly the schedule.
        n_flown = sum(1 for e in flight.events if "source" not in e)
        sus = getattr(flight.detector.det, "calibration_suspect_s", None)
        suspect = ({} if sus is None else
                   {s: float(x) for s, x in zip(sc.surfaces, sus) if math.isfinite(x)})
        summary.update(score_flight([*flight.events, *scheduled[n_flown:]],
                                    flight.detector.det.outputs,
                                    flight.detector.settings.grade_step, t, truth_current,
                                    truth_error, surfaces=sc.surfaces, suspect_s=suspect))
        summary["detector"] = flight.detector.settings.model_dump(mode="json")
    summary["events"] = _with_recovery(sc, frame, summary["events"], flight)
    summary["control"] = sc.control.model_dump(mode="json")
    if flight.reallocations is not None:
        summary["reallocations"] = flight.reallocations
    summary.update(_provenance(sc))
    return RunResult(frame, summary)


def _onboard_b(sc: Scenario) -> tuple[Callable | None, np.ndarray, np.ndarray, np.ndarray]:
    """For the recovery figures: the onboard B at a true flight condition (ISA q-bar and Mach;
    None when the aircraft's model cannot give B), each surface's allocation travel and its
    servo's stop [rad]."""
    from ucav_jsb.aircraft import AircraftError
    from ucav_jsb.control import ControlEffectiveness
    from ucav_jsb.sim.flight_computer import allocation_travel, onboard_air_data
    from ucav_jsb.sim.lockstep import load_actuators_for

    stop = np.array([p.travel_rad for p in load_actuators_for(sc.aircraft_dir)])
    try:
        ce = ControlEffectiveness.from_aircraft(sc.aircraft_dir)
    except AircraftError:
        return None, -stop, stop, stop
    state = np.zeros(10)

    def b_at(altitude_m, airspeed_mps, alpha_rad, beta_rad, positions_rad):
        state[0], state[1] = altitude_m, airspeed_mps
        return ce.at(*onboard_air_data(state, None, "isa"), alpha_rad, beta_rad,
                     positions_rad)

    state[0], state[1] = sc.initial.altitude_m, sc.initial.airspeed_mps
    lo, hi = allocation_travel(ce, stop, *onboard_air_data(state, None, "isa"))
    return b_at, lo, hi, stop


def _with_recovery(sc: Scenario, frame: pd.DataFrame, events: list[dict[str, Any]],
                   flight: Any) -> list[dict[str, Any]]:
    """The events, each with its ``recovery`` block (``ucav_jsb.results.recovery``) and the
    time from it to the allocation's first change on its surface (``reallocation_time_s``,
    None under the mixer or when there was none)."""
    from ucav_jsb.results.recovery import event_recovery, heading_held, reallocation_time_s

    if not events:
        return events
    record = {"time_s": frame.index.to_numpy(),
              **{c: frame[c].to_numpy() for c in frame.columns}}
    b_at, lo, hi, stop = _onboard_b(sc)
    failed = None if flight.completed else (flight.error_time_s or 0.0)
    assess = sc.control.assess_s
    out = []
    for e in events:
        rec = dict(e)
        rec["reallocation_time_s"] = (None if flight.reallocations is None else
                                      reallocation_time_s(e, flight.reallocations, assess))
        held = heading_held(sc.commands.roll_deg, sc.commands.heading_deg)
        rec["recovery"] = event_recovery(e, events, record, sc.surfaces, held,
                                         assess, failed, b_at, lo, hi, stop)
        out.append(rec)
    return out
