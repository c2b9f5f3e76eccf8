"""The lockstep: JSBSim airframe <-> Python actuators -> sensors -> detector -> recorder.

Order within one step k (t = k dt), and why:

1. setpoints and damage for time t are written to the property tree;
2. the actuators read the control law's commands and the hinge moments JSBSim computed in the
   previous step (the actuator sees its load with the one-step delay a sampled rig has too),
   advance by dt, and their positions are written back;
3. JSBSim runs one step: control law -> aerodynamics (with the new positions) -> integration;
4. the sensors sample the true current, deflection, flight state and pitot-static pressures;
   the detector, if any,
   consumes the sample; the recorder keeps a row every `output_stride` steps.

A failure mid-run (NaN, leaving the envelope) stops the loop and keeps the record up to that
point, marked incomplete.
"""

from __future__ import annotations

import math
import operator
import struct
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numba import literal_unroll, njit

from ucav_jsb.aircraft import AircraftError, read_manifest
from ucav_jsb.config.scenario import Scenario
from ucav_jsb.results.columns import (DETECTOR_KEYS, DETECTOR_SIGNALS, column_names,
                                      raw_index_and_scale, raw_width)
from ucav_jsb.units import DEG, RAD_TO_DEG

from ucav_jsb.config.actuators import ActuatorParams
from ucav_jsb.config.plant import Plant, surface_values

from .actuator import (B_STATE, ROW_ACTUATOR_POSITION, ROW_CURRENT, ROW_POSITION,
                       ActuatorBank, bank_step_packed, load_actuator_params)
from .airframe import JSBSIM_GAMMA, Airframe, AirframeError
from .flight_computer import F_SURF, F_USED, S_U_LAW, _allocate_scheduled
from .packed import pack, unpack, view1, view2
from .sensors import (N_FLIGHT, NOISE_BLOCK_SAMPLES, S_BUF, S_PITOT_BUF, Sample, SensorSuite,
                      sample_packed)
from .stepcontrol import FaultTruth, StepControl, end_fault, start_fault

# Envelope the run must stay in; outside it the result is not physics we trust.
ENVELOPE = {"altitude_m": (0.0, 20000.0), "airspeed_mps": (40.0, 400.0),
            "alpha_deg": (-25.0, 35.0), "beta_deg": (-30.0, 30.0)}


class RunFailure(Exception):
    """The simulation could not go on (trim failed, state NaN, envelope left)."""

    def __init__(self, message: str, time_s: float | None = None,
                 left_envelope: bool = False):
        super().__init__(message)
        self.time_s = time_s
        self.left_envelope = left_envelope


@dataclass
class Flight:
    """What the lockstep flew: the raw time history in the documented columns (see
    ``ucav_jsb.results.columns``), how it ended, the damage it applied, the trim point, and
    the detector object that flew along (None without one). Scoring and files come after,
    in the run layer (``ucav_jsb.api``)."""

    scenario_name: str
    columns: list[str]
    data: np.ndarray  # shape (rows, len(columns)), units as the column names say
    completed: bool
    error: str | None
    error_time_s: float | None
    sim_time_s: float
    wall_time_s: float
    events: list[dict[str, Any]]  # damage applied: surface, at_s, failure_rate
    trim: dict[str, float]
    # per surface, the true servo's 1/(N C_m) [A/(N m)]: hinge moment -> holding current
    amps_per_hinge_nm: tuple[float, ...] = ()
    detector: Any = None
    rig: dict[str, Any] | None = None  # the bench bridge's datagram counts (ucav_jsb.sim.rig)
    left_envelope: bool = False  # the run ended because the flight left ENVELOPE
    # control.allocation wls: each change of what the allocation assumed (time_s, surface,
    # kind, failure_rate; see ucav_jsb.sim.flight_computer), None under the mixer
    reallocations: list[dict[str, Any]] | None = None


def load_actuators_for(aircraft_dir: Path) -> list:
    """The design servos of every surface the aircraft declares, in its manifest's order (the
    manifest names the actuators file)."""
    try:
        manifest = read_manifest(aircraft_dir)
    except AircraftError as exc:
        raise AirframeError(str(exc)) from exc
    path = manifest.actuators_file
    try:
        mapping = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise AirframeError(f"cannot read actuator parameters {path}: {exc}") from exc
    try:
        params = load_actuator_params(mapping, manifest)
    except ValueError as exc:
        raise AirframeError(f"{path}: {exc}") from exc
    return [params[s] for s in manifest.surfaces]


def as_built(design: list[ActuatorParams], plant: Plant, surfaces: Sequence[str]
             ) -> list[ActuatorParams]:
    """The truth side's servos (``design`` in ``surfaces`` order): the design parameters with
    the plant's motor departures (a torque-constant error is a back-EMF error too: in SI they
    are one constant), shaft friction and the load motor's lag. A neutral plant returns the
    design objects."""
    m = plant.motor
    columns = zip(design, surface_values(m.resistance_scale, 1.0, surfaces),
                  surface_values(m.torque_constant_scale, 1.0, surfaces),
                  surface_values(m.coulomb_friction_nm, 0.0, surfaces),
                  surface_values(m.viscous_friction_nm_s, 0.0, surfaces),
                  surface_values(plant.load_motor_lag_s, 0.0, surfaces))
    out = []
    for p, rs, ks, fc, fv, lag in columns:
        if (rs, ks, fc, fv, lag) == (1.0, 1.0, 0.0, 0.0, 0.0):
            out.append(p)
            continue
        motor = p.motor.model_copy(update={"ra_ohm": p.motor.ra_ohm * rs,
                                           "cm_nm_per_a": p.motor.cm_nm_per_a * ks,
                                           "ce_v_s_per_rad": p.motor.ce_v_s_per_rad * ks})
        out.append(p.replaced(motor=motor, coulomb_friction_nm=fc, viscous_friction_nm_s=fv,
                              load_motor_lag_s=lag))
    return out


def _setpoint_arrays(scenario: Scenario, trim_theta_deg: float, t: np.ndarray
                     ) -> dict[str, np.ndarray]:
    prof = scenario.command_profiles()
    out = {}
    for key in ("pitch_deg", "roll_deg", "heading_deg", "airspeed_mps"):
        p = prof[key]
        out[key] = (np.full_like(t, trim_theta_deg) if p is None
                    else np.asarray(p.values(t), dtype=float))
    return out


def fly(scenario: Scenario, detector_factory: Callable | None = None,
        progress: Callable[[int, int], None] | None = None,
        on_sample: Callable[[Sample, dict[str, np.ndarray] | None], None] | None = None,
        step_hook: Callable[[StepControl], bool] | None = None) -> Flight:
    """Fly a scenario. Never raises for in-flight failures: the result says completed=False
    and keeps the history up to the failure. Setup failures (trim) raise RunFailure.

    ``detector_factory(scenario, sensor_config, dt_s)`` builds the object whose
    ``update(sample, command_rad)`` consumes each sensor sample and returns its outputs, a
    mapping of ``results.columns.DETECTOR_KEYS`` to per-surface arrays (the record reads the
    arrays of a mapping once per mapping object: a detector that returns the same mapping
    keeps its arrays in it and writes into them); ``on_sample(sample, detector_outputs)`` is
    called after it with the same (reused) sample, for a caller that watches the flight.
    ``progress(done_steps, total_steps)`` is called about 200 times.

    ``step_hook(control)`` is called between every two steps, after the record and before
    the next setpoints, damage and actuator step (see ``StepControl``): it may pace, change
    setpoints, damage surfaces, and end the flight early by returning True (a completed
    flight that is shorter). Without one the loop does exactly what it did before."""
    wall0 = time.perf_counter()
    dt = scenario.dt_s
    n_steps = scenario.n_steps
    stride = scenario.output_stride
    name = scenario.name or (scenario.source_path.stem if scenario.source_path else "scenario")

    plant, air = scenario.plant, scenario.atmosphere
    surfaces = scenario.surfaces
    try:
        af = Airframe(scenario.aircraft_dir, dt, law=scenario.control.law)
        af.set_atmosphere(air.delta_t_k, (air.wind_mps.north, air.wind_mps.east,
                                          air.wind_mps.down))
        af.set_hinge_departure(surface_values(plant.hinge_scale, 1.0, surfaces),
                               surface_values(plant.hinge_offset_nm, 0.0, surfaces))
        trim = af.trim(scenario.initial.altitude_m, scenario.initial.airspeed_mps,
                       scenario.initial.heading_deg)
    except AirframeError as exc:
        raise RunFailure(str(exc), 0.0) from exc
    design_params = load_actuators_for(scenario.aircraft_dir)
    act_params = as_built(design_params, plant, surfaces)
    travel = np.array([p.travel_rad for p in act_params])
    pos0 = np.array(af.surface_positions_rad())
    hinge0 = np.array(af.hinge_moments_nm())
    if scenario.rig is None:
        bank = ActuatorBank(act_params, dt, initial_position_rad=pos0, initial_hinge_nm=hinge0)
    else:  # one surface's actuator is an external bench; its START failing is a setup failure
        from .rig import RigActuators

        bank = RigActuators(scenario.rig, scenario.rig_surface, surfaces, act_params, dt,
                            pos0, hinge0)
    af.use_external_actuators(True)
    af.set_turbulence(scenario.turbulence, seed=scenario.seed)
    sensor_cfg = scenario.sensors
    sensors = SensorSuite(sensor_cfg, travel, dt, plant.current_sensor, plant.potentiometer)
    detector = detector_factory(scenario, sensor_cfg, dt) if detector_factory else None

    # Setpoints for the whole run, computed once (profiles are pure functions of time).
    t_steps = np.arange(n_steps + 1) * dt
    sp = _setpoint_arrays(scenario, trim.theta_deg, t_steps)
    roll_given = scenario.commands.roll_deg not in (None, 0, 0.0)
    heading_given = scenario.commands.heading_deg is not None
    af.set("heading_hold", 0.0 if (roll_given and not heading_given) else 1.0)
    pitch_sp = (sp["pitch_deg"] * DEG).tolist()
    roll_sp = (sp["roll_deg"] * DEG).tolist()
    head_sp = (sp["heading_deg"] * DEG).tolist()
    speed_sp = sp["airspeed_mps"].tolist()

    # Fault starts and ends by step; at one step an end goes before a start, so a fault may
    # follow one that clears at its onset.
    damage = sorted([(round(e.at_s / dt), 1, i, e, True)
                     for i, e in enumerate(scenario.damage_schedule())]
                    + [(round(e.end_s / dt), 0, i, e, False)
                       for i, e in enumerate(scenario.damage_schedule()) if e.end_s is not None],
                    key=lambda a: a[:3])
    truth = FaultTruth(len(surfaces))
    failure_true = truth.failure_true
    kind_true = truth.kind_code
    floating = 0  # surfaces floating now: the hinge damping is read only then
    damping = np.zeros(len(surfaces))
    events: list[dict[str, Any]] = []

    with_det = detector is not None
    # Active probing: the detector asks, the flight computer's command path adds the offset
    # to the control law's command before the servo loop sees it (None: commands untouched).
    probe = getattr(detector, "probe_rad", None)
    with_alloc = scenario.control.allocation == "wls"
    cols = column_names(with_det, surfaces, with_alloc)
    n_rows = n_steps // stride + 1
    n_s = len(surfaces)
    # Raw record, one row per output sample, in the block layout of results.columns that the
    # step kernel fills with plain copies (SI, radians); reordered and converted to the
    # documented columns once at the end.
    raw = np.full((n_rows, raw_width(with_det, surfaces)), np.nan)
    # the allocator's columns, beside the kernel's row (ALLOCATION_SIGNALS' blocks), which
    # the kernel fills as well
    raw_alloc = np.full((n_rows, 2 * n_s), np.nan) if with_alloc else _NO_RECORD
    # The detector's output arrays in DETECTOR_KEYS order, which the record reads each row:
    # NaN until it has given its first outputs, then those of the mapping it last returned
    # (its arrays are reused buffers; a mapping returned again is not looked up again).
    det_rows = tuple(np.full(n_s, np.nan) for _ in DETECTOR_SIGNALS)
    det_seen = None
    det_offset = raw_width(False, surfaces)  # the detector's blocks follow the others

    # The property nodes read every step, held once (bound getters), and the lockstep's own
    # arrays in one buffer for the step kernel (see _step_kernel).
    getters, in_scale = af.step_inputs()
    setters = af.position_setters()
    lk = _LockstepArrays(n_s, in_scale, dt, n_steps, stride, sensors.steps_per_sample,
                         probe is not None, with_alloc)
    kernel_bank = isinstance(bank, ActuatorBank)
    # The flight computer's allocator (control.allocation wls) sits between the control
    # law's command and everything downstream of it; None flies the aircraft's mixer.
    fc = (_flight_computer(scenario, design_params, dt, np.array(af.read_surfaces()[:n_s]))
          if with_alloc else None)
    truth_fc = fc if fc is not None and fc.mode == "truth" else None
    arena, (bank_part, sensors_part, lk_part, raw, fc_part, raw_alloc) = pack(
        [bank._buf if kernel_bank else _NO_BANK, sensors._packed, lk.buf, raw,
         _NO_BANK if fc is None else fc._fbuf, raw_alloc])
    if kernel_bank:
        bank.move_to(bank_part)
    sensors.move_to(sensors_part)
    lk.move_to(lk_part)
    if fc is not None:
        fc._move_to(fc_part)
    inputs, fstate, cmd, hinge = lk.inputs, lk.flight_state, lk.command, lk.hinge
    inputs[:] = [g() for g in getters]
    _step_kernel(arena, 0, _CONVERT)
    lk.setpoints[0] = sp["pitch_deg"] * DEG
    lk.setpoints[1] = sp["roll_deg"] * DEG
    lk.setpoints[2] = sp["heading_deg"] * DEG
    lk.setpoints[3] = sp["airspeed_mps"]
    pitch_sp, roll_sp, head_sp, speed_sp = lk.setpoints
    sp_by_step = lk.setpoints.T
    lk.copy_bank(bank)
    # control.law generic: the designed law writes the command the aircraft's law would
    law = (_generic_law(scenario, design_params, sensors, af, trim, pos0)
           if scenario.control.law == "generic" else None)
    sample = None
    sample_cur = sensors._sample.current_a
    sample_pos = sensors._sample.position_rad
    error = None
    error_time = None
    left_envelope = False
    next_dmg = 0
    next_dmg_k = damage[0][0] if damage else n_steps + 1
    # constant setpoints are written once, not every step
    varying_sp = any(float(v.min()) != float(v.max()) for v in lk.setpoints)
    set_sp = af.set_setpoints
    run = af.fdm.run
    per_sample = sensors.steps_per_sample
    step = _step_kernel if fc is None else _step_kernel_wls
    call = operator.call
    # the readings go straight into the kernel's buffer as doubles (numpy's assignment from
    # a list converts element by element, several times slower)
    read_inputs = struct.Struct(f"{len(getters)}d").pack_into
    write_positions = deque(maxlen=0).extend  # runs the setters, keeps nothing
    progress_every = max(1, n_steps // 200)
    ctl = None if step_hook is None else StepControl(
        af, dt, n_steps, stride, cmd, bank, fstate, failure_true, events,
        (pitch_sp, roll_sp, head_sp), truth)
    # Python work inside a step: between the sample and the record (the detector, a watcher,
    # the generic law, and the flight computer on a step that applies a change: on the
    # others the kernel rebuilds B and allocates), and between the record and the actuators
    # (the hook, the bench)
    watchers = detector is not None or on_sample is not None or law is not None
    consumers = watchers or fc is not None
    between = ctl is not None or not kernel_bank
    first_phase = _SAMPLE if consumers else _SAMPLE | _RECORD
    fc_python = fc is not None
    fc_in_kernel = fc is not None and law is None and ctl is None and on_sample is None
    # the next step the flight computer's Python is due on (a change waiting for its
    # latency); on the others the kernel rebuilds B on its schedule and allocates
    fc_next_k = 0
    kernel_alloc_phases = (_SAMPLE if watchers else _SAMPLE | _RECORD) | _ALLOCATE
    next_block_k = 0
    k = 0
    try:
        for k in range(n_steps + 1):
            # 4. (for the state reached at the end of the previous step, and the initial one):
            # flight state, commands and hinge moments, pressures, all of one state
            read_inputs(inputs, 0, *map(call, getters))
            if k >= next_block_k:
                next_block_k = sensors.prepare(k)
            last = k == n_steps
            damage_now = k >= next_dmg_k
            phases = first_phase
            if fc_in_kernel:
                fc_python = k >= fc_next_k
                if fc_python:
                    consumers = True
                    phases = _SAMPLE
                else:
                    consumers = watchers
                    phases = kernel_alloc_phases
            if not (consumers or between or damage_now or last):
                phases |= _ACTUATE
                if floating:
                    af.hinge_damping_nm_s(bank._damping)
            # the sensors sample (the potentiometer sits on the gear output: it reads the
            # surface unless it floats), and without Python consumers the record and the
            # actuators follow in the same call
            status = step(arena, k, phases)
            if consumers:
                sample = sensors.sample_at(k) if k % per_sample == 0 else None
                if law is not None:
                    law.step(cmd, sample)
                if fc_python:
                    fc.step(k, cmd, sample)
                    fc_next_k = fc.next_python_step(k)
                det_out = detector.update(sample, cmd) if (detector is not None
                                                            and sample is not None) else None
                if fc is not None and det_out is not None:
                    fc.diagnose(k, det_out)
                if on_sample is not None and sample is not None:
                    on_sample(sample, det_out)
                if k % stride == 0:
                    row = k // stride
                    if with_det:
                        if det_out is not None and det_out is not det_seen:
                            det_seen = det_out
                            det_rows = tuple(det_out[key] for key in DETECTOR_KEYS)
                        _record_detector(raw[row], det_offset, det_rows)
                if probe is not None:
                    np.copyto(lk.probe, probe)
                phases = _RECORD
                if not (between or damage_now or last):
                    if floating:
                        af.hinge_damping_nm_s(bank._damping)
                    phases |= _ACTUATE
                status = step(arena, k, phases)
            else:
                det_out = None
            if status:
                _fail(status, fstate, k * dt)
            if between or damage_now or last:
                if ctl is not None:
                    if not consumers:
                        sample = sensors.sample_at(k) if k % per_sample == 0 else None
                    ctl.k = k
                    ctl.detector_outputs = det_out
                    if sample is not None:
                        ctl.sample_current_a = sample_cur
                        ctl.sample_position_rad = sample_pos
                    if step_hook(ctl):
                        break
                if last:
                    break
                # 1. damage
                while k >= next_dmg_k:
                    _, _, _, ev, starts = damage[next_dmg]
                    if starts:
                        start_fault(af, bank, truth, events, ev)
                    else:
                        end_fault(af, bank, truth, ev)
                    if truth_fc is not None:
                        truth_fc.truth_event(k * dt, surfaces.index(ev.surface), ev.kind,
                                             starts, getattr(ev, "failure_rate", 0.0),
                                             getattr(ev, "torque_constant_scale", 1.0))
                        fc_next_k = min(fc_next_k, truth_fc.next_python_step(k))
                    if ev.kind == "floating":
                        floating += 1 if starts else -1
                    next_dmg += 1
                    next_dmg_k = damage[next_dmg][0] if next_dmg < len(damage) else n_steps + 1
                lk.failure_true[:] = failure_true
                lk.kind_true[:] = kind_true
                # 2. actuators
                if kernel_bank:
                    if floating:
                        af.hinge_damping_nm_s(bank._damping)
                    step(arena, k, _ACTUATE)
                else:
                    servo_cmd = cmd if probe is None else cmd + lk.probe
                    if floating:
                        af.hinge_damping_nm_s(damping)
                        bank.step(servo_cmd, hinge, damping)
                    else:
                        bank.step(servo_cmd, hinge)
                    lk.copy_bank(bank)
            # 1. setpoints (JSBSim reads them in its step)
            if varying_sp or k == 0:
                set_sp(*sp_by_step[k].tolist())
            # positions back to the aerodynamics
            write_positions(map(call, setters, lk.position.tolist()))
            # 3. JSBSim
            run()
            if progress is not None and k % progress_every == 0:
                progress(k, n_steps)
    except RunFailure as exc:
        error, error_time = str(exc), exc.time_s
        left_envelope = exc.left_envelope
    except Exception as exc:  # keep the history whatever went wrong in flight
        error, error_time = f"{type(exc).__name__}: {exc}", k * dt
    if fc is not None:
        fc.solver_calls += lk.solver_calls()
    rig_counts = bank.close() if scenario.rig is not None else None
    if progress is not None:
        progress(n_steps, n_steps)
    idx, scale = raw_index_and_scale(with_det, surfaces, with_alloc)
    if with_alloc:
        raw = np.hstack([raw, raw_alloc])
    rec = raw[:lk.rows_recorded()][:, idx] * np.array(scale)
    wall = time.perf_counter() - wall0
    trim_d = trim.as_dict()
    return Flight(
        scenario_name=name, columns=cols, data=rec, completed=error is None, error=error,
        error_time_s=error_time, sim_time_s=(k * dt if error is None else (error_time or 0.0)),
        wall_time_s=wall, events=events, trim=trim_d,
        amps_per_hinge_nm=tuple(1.0 / (p.gear_ratio * p.motor.cm_nm_per_a) for p in act_params),
        detector=detector, rig=rig_counts, left_envelope=left_envelope,
        reallocations=None if fc is None else list(fc.reallocations))


def _flight_computer(scenario: Scenario, design: list[ActuatorParams], dt_s: float,
                     command_rad: np.ndarray) -> Any:
    """The allocating flight computer of a ``control.allocation: wls`` flight: the onboard
    B of the aircraft and the design servos' travel and rate (never the plant's)."""
    from ucav_jsb.control import ControlEffectiveness

    from .flight_computer import FlightComputer, axis_inertia

    ctl = scenario.control
    try:
        effectiveness = ControlEffectiveness.from_aircraft(scenario.aircraft_dir)
    except AircraftError as exc:
        raise RunFailure(f"control.allocation wls: {exc}", 0.0) from exc
    return FlightComputer(effectiveness, [p.travel_rad for p in design],
                          [p.no_load_rate_rad_s for p in design], dt_s, ctl.reconfigure,
                          ctl.truth_latency_s, scenario.detector.qbar_source,
                          (scenario.initial.altitude_m, scenario.initial.airspeed_mps),
                          command_rad, axis_inertia(scenario.aircraft_dir))


def _generic_law(scenario: Scenario, design: list[ActuatorParams], sensors: SensorSuite,
                 af: Airframe, trim: Any, pos0: np.ndarray) -> Any:
    """The generic law of a ``control.law: generic`` flight (``ucav_jsb.control.law``), its
    gains designed from the aircraft's trim and linearisation at the initial state
    (``ucav_jsb.design.flight_law``), flying the design servos' travel and rate."""
    from ucav_jsb.control import ControlEffectiveness
    from ucav_jsb.control.law import GenericLaw
    from ucav_jsb.design.flight_law import LawDesignError, schedule_for
    from ucav_jsb.units import FT_TO_M

    from .flight_computer import GenericLawDriver

    try:
        schedule = schedule_for(scenario.aircraft_dir, scenario.initial.altitude_m,
                                scenario.initial.airspeed_mps)
        effectiveness = ControlEffectiveness.from_aircraft(scenario.aircraft_dir)
    except (LawDesignError, AircraftError) as exc:
        raise RunFailure(f"control.law generic: {exc}", 0.0) from exc
    travel = np.array([p.travel_rad for p in design])
    law = GenericLaw(schedule, effectiveness, -travel, travel,
                     [p.no_load_rate_rad_s for p in design],
                     sensors.steps_per_sample * scenario.dt_s)
    law.reset_to_trim(pos0, trim.throttle)
    n = af.law_nodes()
    return GenericLawDriver(law, [n["pitch_cmd_rad"], n["roll_cmd_rad"], n["heading_cmd_rad"],
                                  n["vt_cmd_fps"]], n["heading_hold"], n["throttle_cmd"],
                            FT_TO_M)


class _LockstepArrays:
    """The lockstep's own arrays in one buffer (``ucav_jsb.sim.packed``), as views by name:
    the step's property readings (``inputs``, the order of ``Airframe.step_inputs``) and
    their factors to SI, the flight state, commands and hinge moments in SI, the true
    pressures, the actuators' outputs the sensors and the record read, the true faults, the
    probe's offset, the setpoints of every step (pitch, roll, heading rad; airspeed m/s) and
    the scalars the kernel needs (``_P_*``)."""

    def __init__(self, n_s: int, in_scale: list[float], dt_s: float, n_steps: int,
                 stride: int, steps_per_sample: int, probing: bool, allocating: bool) -> None:
        par = np.zeros(_N_PAR)
        par[_P_DT] = dt_s
        par[_P_STRIDE] = stride
        par[_P_STEPS_PER_SAMPLE] = steps_per_sample
        par[_P_PROBING] = 1.0 if probing else 0.0
        par[_P_ALLOCATING] = 1.0 if allocating else 0.0
        for j, key in enumerate(ENVELOPE_KEYS):
            par[_P_ENVELOPE + 2 * j: _P_ENVELOPE + 2 * j + 2] = ENVELOPE[key]
        buf, _ = pack([np.zeros(len(in_scale)), in_scale, np.zeros(N_FLIGHT), np.zeros(n_s),
                       np.zeros(n_s), np.zeros(2), np.zeros(n_s), np.zeros(n_s), np.zeros(n_s),
                       np.zeros(n_s), np.zeros(n_s), np.zeros(n_s), np.zeros(n_s),
                       np.zeros((4, n_steps + 1)), par])
        self.move_to(buf)

    def move_to(self, buf: np.ndarray) -> None:
        """Keep the arrays in ``buf`` from now on, a copy of the packed buffer."""
        self.buf = buf
        (self.inputs, self.in_scale, self.flight_state, self.command, self.hinge, self.pitot,
         self.position, self.actuator_position, self.current, self.failure_true,
         self.kind_true, self.probe, self.servo, self.setpoints,
         self.par) = unpack(buf, _N_SLOTS)

    def copy_bank(self, bank: Any) -> None:
        """The actuators' outputs after a step the kernel did not take (a bench's)."""
        self.position[:] = bank.position_rad
        self.actuator_position[:] = bank.actuator_position_rad
        self.current[:] = bank.current_a

    def rows_recorded(self) -> int:
        return int(self.par[_P_ROWS])

    def solver_calls(self) -> int:
        return int(self.par[_P_SOLVES])


# the lockstep's buffer's slots, in the order _LockstepArrays packs them
(_L_INPUTS, _L_IN_SCALE, _L_FLIGHT, _L_COMMAND, _L_HINGE, _L_PITOT, _L_POSITION,
 _L_ACTUATOR_POSITION, _L_CURRENT, _L_FAILURE, _L_KIND, _L_PROBE, _L_SERVO, _L_SETPOINTS,
 _L_PAR) = range(15)
_N_SLOTS = 15
# the one buffer the step kernel takes: the bank's (a placeholder when a bench steps the
# surface), the sensor suite's, the lockstep's own, the raw record, the flight computer's
# and its record columns (placeholders under the mixer)
_M_BANK, _M_SENSORS, _M_LOCKSTEP, _M_RECORD, _M_ALLOCATION, _M_ALLOCATION_RECORD = range(6)
# its scalars: the step [s], the record's stride, steps per sample, whether the servos'
# command is probed, whether the flight computer allocates, the rows recorded so far, the
# allocator's solves in the kernel, then ENVELOPE's bounds (low, high per key,
# ENVELOPE_KEYS order)
(_P_DT, _P_STRIDE, _P_STEPS_PER_SAMPLE, _P_PROBING, _P_ALLOCATING, _P_ROWS, _P_SOLVES,
 _P_ENVELOPE) = range(8)
ENVELOPE_KEYS = ("altitude_m", "airspeed_mps", "alpha_deg", "beta_deg")
_N_PAR = _P_ENVELOPE + 2 * len(ENVELOPE_KEYS)
# the step kernel's phases: readings to SI; the sample; the record and the envelope check;
# the actuators' step; the flight computer's allocation (after the sample)
_CONVERT, _SAMPLE, _RECORD, _ACTUATE, _ALLOCATE = 1, 2, 4, 8, 16
# what the kernel returns: the step went on; the flight state became NaN; it left ENVELOPE
_OK, _NAN, _LEFT = 0, 1, 2
_NO_BANK = np.zeros(1)  # the bank argument of a step the kernel takes no actuator step in
_NO_RECORD = np.zeros((1, 1))  # the allocation's record under the mixer
_JIT = {"cache": True, "nogil": True}


@njit(**_JIT)
def _total_over_static(mach, gamma):
    """``ucav_jsb.sim.airframe.pitot_total_ratio``, compiled (the same expression)."""
    m2 = mach * mach
    if mach <= 1.0:
        return (1.0 + 0.5 * (gamma - 1.0) * m2) ** (gamma / (gamma - 1.0))
    behind = ((gamma + 1.0) ** 2 * m2 / (4.0 * gamma * m2 - 2.0 * (gamma - 1.0))) \
        ** (gamma / (gamma - 1.0))
    return behind * (1.0 - gamma + 2.0 * gamma * m2) / (gamma + 1.0)


@njit(**_JIT, inline="always")
def _put(r, o, blk):
    for j in range(blk.shape[0]):
        r[o + j] = blk[j]
    return o + blk.shape[0]


@njit(**_JIT, inline="always")
def _convert(lbuf):
    """The step's property readings into SI: flight state, commands, hinge moments."""
    raw_in = view1(lbuf, _L_INPUTS)
    scale = view1(lbuf, _L_IN_SCALE)
    o = 0
    for out in (view1(lbuf, _L_FLIGHT), view1(lbuf, _L_COMMAND), view1(lbuf, _L_HINGE)):
        for j in range(out.shape[0]):
            out[j] = raw_in[o + j] * scale[o + j]
        o += out.shape[0]
    return o


@njit(**_JIT, inline="always")
def _outside(lbuf, fs):
    """_NAN, _LEFT or _OK for the flight state ``fs`` (the checks of _check_envelope)."""
    if not (math.isfinite(fs[0]) and math.isfinite(fs[1]) and math.isfinite(fs[2])):
        return _NAN
    par = view1(lbuf, _L_PAR)
    values = (fs[0], fs[1], fs[2] * RAD_TO_DEG, fs[3] * RAD_TO_DEG)
    for j in range(4):
        if not par[_P_ENVELOPE + 2 * j] <= values[j] <= par[_P_ENVELOPE + 2 * j + 1]:
            return _LEFT
    return _OK


@njit(**_JIT)
def _sample_phase(arena, k, phases):
    """The property readings to SI and, with _SAMPLE, the sample when one is due
    (``SensorSuite.prepare`` made its noise ready)."""
    sbuf = view1(arena, _M_SENSORS)
    lbuf = view1(arena, _M_LOCKSTEP)
    par = view1(lbuf, _L_PAR)
    o = _convert(lbuf)
    per = int(par[_P_STEPS_PER_SAMPLE])
    if phases & _SAMPLE and k % per == 0:
        raw_in = view1(lbuf, _L_INPUTS)
        pitot = view1(lbuf, _L_PITOT)
        pitot[0] = raw_in[o] * view1(lbuf, _L_IN_SCALE)[o]
        pitot[1] = pitot[0] * _total_over_static(raw_in[o + 1], JSBSIM_GAMMA)
        row = (k // per) % NOISE_BLOCK_SAMPLES
        sample_packed(sbuf, view1(lbuf, _L_CURRENT), view1(lbuf, _L_ACTUATOR_POSITION),
                      view1(lbuf, _L_FLIGHT), pitot[0], pitot[1], True, row)


@njit(**_JIT)
def _record_phase(arena, k):
    """The record row of step ``k`` when it is on the stride (the flight computer's columns
    too when it allocates), and the NaN and envelope check on it; returns _OK, _NAN or
    _LEFT."""
    sbuf = view1(arena, _M_SENSORS)
    lbuf = view1(arena, _M_LOCKSTEP)
    par = view1(lbuf, _L_PAR)
    stride = int(par[_P_STRIDE])
    if k % stride != 0:
        return _OK
    row = k // stride
    r = view2(arena, _M_RECORD)[row]
    fs = view1(lbuf, _L_FLIGHT)
    cmd = view1(lbuf, _L_COMMAND)
    n_s = cmd.shape[0]
    measured = view1(sbuf, S_BUF)
    r[0] = k * par[_P_DT]
    o = _put(r, 1, cmd)
    o = _put(r, o, view1(lbuf, _L_POSITION))
    o = _put(r, o, measured[n_s:2 * n_s])
    o = _put(r, o, measured[:n_s])
    o = _put(r, o, view1(lbuf, _L_CURRENT))
    o = _put(r, o, view1(lbuf, _L_HINGE))
    o = _put(r, o, view1(lbuf, _L_FAILURE))
    o = _put(r, o, view1(lbuf, _L_KIND))
    o = _put(r, o, fs)
    o = _put(r, o, view2(lbuf, _L_SETPOINTS)[:, k])
    par[_P_ROWS] = row + 1
    if par[_P_ALLOCATING] != 0.0:
        fbuf = view1(arena, _M_ALLOCATION)
        ra = view2(arena, _M_ALLOCATION_RECORD)[row]
        o = _put(ra, 0, view2(fbuf, F_SURF)[S_U_LAW])
        _put(ra, o, view1(fbuf, F_USED))
    return _outside(lbuf, fs)


@njit(**_JIT)
def _actuate_phase(arena):
    """The actuators' step on the command (plus the probe's offset) and the hinge moments,
    their outputs kept for the next step's sample and record."""
    bank_buf = view1(arena, _M_BANK)
    lbuf = view1(arena, _M_LOCKSTEP)
    par = view1(lbuf, _L_PAR)
    cmd = view1(lbuf, _L_COMMAND)
    servo = cmd
    if par[_P_PROBING] != 0.0:
        servo = view1(lbuf, _L_SERVO)
        probe = view1(lbuf, _L_PROBE)
        for j in range(cmd.shape[0]):
            servo[j] = cmd[j] + probe[j]
    bank_step_packed(bank_buf, servo, view1(lbuf, _L_HINGE))
    st = view2(bank_buf, B_STATE)
    position = view1(lbuf, _L_POSITION)
    actuator_position = view1(lbuf, _L_ACTUATOR_POSITION)
    current = view1(lbuf, _L_CURRENT)
    for j in range(cmd.shape[0]):  # loops, not slice copies: those compile a shape check
        position[j] = st[ROW_POSITION, j]
        actuator_position[j] = st[ROW_ACTUATOR_POSITION, j]
        current[j] = st[ROW_CURRENT, j]


@njit(**_JIT)
def _step_kernel(arena, k, phases):
    """The lockstep's step ``k``, as far as ``phases`` say, in the module docstring's order:
    the readings to SI and the sample (_CONVERT, _SAMPLE), the record row and its checks
    (_RECORD), the actuators (_ACTUATE). Returns _OK, or _NAN / _LEFT (then no actuator
    step). ``arena``: the buffers of _M_BANK .. _M_ALLOCATION_RECORD, packed."""
    if phases & (_CONVERT | _SAMPLE):
        _sample_phase(arena, k, phases)
    return _record_actuate(arena, k, phases)


@njit(**_JIT)
def _record_actuate(arena, k, phases):
    """The record (_RECORD) and the actuators (_ACTUATE, unless the record's check failed)."""
    status = _record_phase(arena, k) if phases & _RECORD else _OK
    if status == _OK and phases & _ACTUATE:
        _actuate_phase(arena)
    return status


@njit(**_JIT)
def _step_kernel_wls(arena, k, phases):
    """``_step_kernel`` of a ``control.allocation: wls`` flight: with _ALLOCATE, between the
    sample and the record, the flight computer's allocation
    (``flight_computer._allocate_scheduled``: B rebuilt on its schedule from the latest
    sample, the allocation on the sample's positions). A kernel of its own, so that a
    flight under the mixer does not compile the allocator."""
    if phases & (_CONVERT | _SAMPLE):
        _sample_phase(arena, k, phases)
    if phases & _ALLOCATE:
        lbuf = view1(arena, _M_LOCKSTEP)
        cmd = view1(lbuf, _L_COMMAND)
        n_s = cmd.shape[0]
        sbuf = view1(arena, _M_SENSORS)
        reading = view1(sbuf, S_BUF)
        if _allocate_scheduled(view1(arena, _M_ALLOCATION), k, reading[2 * n_s:],
                               view1(sbuf, S_PITOT_BUF), reading[n_s:2 * n_s], cmd):
            view1(lbuf, _L_PAR)[_P_SOLVES] += 1.0
    return _record_actuate(arena, k, phases)


@njit(**_JIT)
def _record_detector(r, o, det):
    """The detector's blocks of a record row, from ``o`` on (DETECTOR_KEYS order)."""
    for blk in literal_unroll(det):
        o = _put(r, o, blk)


def _fail(status: int, fs: np.ndarray, t: float) -> None:
    if status == _NAN:
        raise RunFailure(f"the flight state became NaN at t = {t:.3f} s", t)
    _check_envelope(fs.tolist(), t)
    raise RunFailure(f"left the envelope at t = {t:.3f} s", t, left_envelope=True)


def _check_envelope(fs: list[float], t: float) -> None:
    h, v, a, b = fs[0], fs[1], fs[2] * RAD_TO_DEG, fs[3] * RAD_TO_DEG
    for key, val in (("altitude_m", h), ("airspeed_mps", v), ("alpha_deg", a),
                     ("beta_deg", b)):
        lo, hi = ENVELOPE[key]
        if not lo <= val <= hi:
            raise RunFailure(f"left the envelope at t = {t:.3f} s: {key} = {val:.2f} "
                             f"(allowed {lo} .. {hi})", t, left_envelope=True)


__all__ = ["fly", "Flight", "RunFailure", "ENVELOPE"]
