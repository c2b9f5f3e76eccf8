"""The one table of recorded columns: name, unit, meaning.

It drives the lockstep's recorder (which block of its raw record a column comes from, and
the factor from the SI/radian value recorded to the unit in the name), the CSV and Parquet
headers, and the README's column table (a test keeps the README in step with
``markdown_table()``). ``<s>`` in a name stands for each of the aircraft's surfaces, in the
order its manifest (``surfaces.yaml``) declares them: the functions below take that list.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ucav_jsb.faults import DIAGNOSIS_KINDS
from ucav_jsb.units import RAD_TO_DEG


@dataclass(frozen=True)
class Column:
    name: str  # with "<s>" for a per-surface column
    unit: str
    meaning: str
    scale: float = 1.0  # recorded SI value (rad, rad/s) x scale = the value in `unit`

    @property
    def per_surface(self) -> bool:
        return "<s>" in self.name

    def names(self, surfaces: Sequence[str]) -> list[str]:
        return [self.name.replace("<s>", s) for s in surfaces] if self.per_surface \
            else [self.name]


TIME = Column("time_s", "s", "simulation time")

# Truth and sensor signals per surface, in the order the recorder's raw blocks hold them.
SURFACE_SIGNALS: tuple[Column, ...] = (
    Column("<s>_cmd_deg", "deg", "the flight computer's command to surface `<s>`: the control "
           "law's, through the allocator under control.allocation wls", RAD_TO_DEG),
    Column("<s>_pos_deg", "deg", "the surface's true position, what JSBSim flies with (the "
           "actuator output unless the surface floats)", RAD_TO_DEG),
    Column("<s>_pos_meas_deg", "deg", "the potentiometer's sampled position (of the actuator "
           "output)", RAD_TO_DEG),
    Column("<s>_current_a", "A", "sampled armature current (sampling resistor + ADC)"),
    Column("<s>_current_true_a", "A", "true armature current"),
    Column("<s>_hinge_nm", "N·m",
           "true hinge moment (load convention: positive opposes positive deflection)"),
    Column("<s>_failure_true", "–", "true failure rate of the surface"),
    Column("<s>_true_fault_kind", "–",
           "the fault in force on the surface (code: 0 none, 1 loss, 2 stuck, 3 hardover, "
           "4 floating, 5 oscillatory, 6 motor; an actuator fault shows over a loss)"),
)

# The detector's outputs per surface (present when the run has a detector).
DETECTOR_SIGNALS: tuple[Column, ...] = (
    Column("<s>_current_model_a", "A",
           "the detector's ideal current for a healthy surface (filtered)"),
    Column("<s>_failure_est", "–", "the detector's running failure-rate estimate f̂ = 1 − k̂"),
    Column("<s>_grade", "–", "the graded output (0, 0.1, … 1), held between accepted values"),
    Column("<s>_observable", "0/1", "1 when the surface carries enough hinge load to estimate"),
    Column("<s>_fault_kind", "code", "the detector's fault kind: "
           + ", ".join(f"{code} {kind}" for code, kind in enumerate(DIAGNOSIS_KINDS))
           + " (`ucav_jsb.faults`; no_authority: floating or a loss of all of it, which "
           "the current cannot tell apart)"),
    Column("<s>_calibration_suspect", "0/1", "1 once the robust method's calibration of the "
           "surface is suspect (its slope at the bound, its line off the design model beyond "
           "the model's stated uncertainty, or a step inside it): its grade then comes from "
           "the design model or is withheld (`detector.robust.suspect_grade`); 0 with the "
           "other methods"),
)
# The allocator's side of the command path per surface (present when the run flies
# control.allocation wls): the command before allocation, and what the allocation assumed.
ALLOCATION_SIGNALS: tuple[Column, ...] = (
    Column("<s>_cmd_law_deg", "deg", "the control law's (the aircraft mixer's) command to "
           "surface `<s>`, before allocation; `<s>_cmd_deg` is then the allocator's",
           RAD_TO_DEG),
    Column("<s>_alloc_effectiveness", "–", "the share of the surface's moment the allocator "
           "can command: 1 healthy, 1 − f for a loss it knows of, 0 for a surface out of the "
           "allocation (stuck, hard-over, floating, oscillatory, no authority)"),
)
# the detector output each of those columns records (the name after "<s>_")
DETECTOR_KEYS: tuple[str, ...] = tuple(c.name.removeprefix("<s>_") for c in DETECTOR_SIGNALS)

# The true flight state, in the airframe's FLIGHT_STATE order (SI, radians).
FLIGHT: tuple[Column, ...] = (
    Column("altitude_m", "m", "true altitude above sea level"),
    Column("airspeed_mps", "m/s", "true airspeed"),
    Column("alpha_deg", "deg", "angle of attack", RAD_TO_DEG),
    Column("beta_deg", "deg", "sideslip", RAD_TO_DEG),
    Column("phi_deg", "deg", "bank", RAD_TO_DEG),
    Column("theta_deg", "deg", "pitch", RAD_TO_DEG),
    Column("psi_deg", "deg", "heading", RAD_TO_DEG),
    Column("p_dps", "deg/s", "roll rate", RAD_TO_DEG),
    Column("q_dps", "deg/s", "pitch rate", RAD_TO_DEG),
    Column("r_dps", "deg/s", "yaw rate", RAD_TO_DEG),
)

# The flight-control law's setpoints (recorded in rad and m/s).
SETPOINTS: tuple[Column, ...] = (
    Column("pitch_cmd_deg", "deg", "pitch setpoint", RAD_TO_DEG),
    Column("roll_cmd_deg", "deg", "bank setpoint", RAD_TO_DEG),
    Column("heading_cmd_deg", "deg", "heading setpoint", RAD_TO_DEG),
    Column("airspeed_cmd_mps", "m/s", "airspeed setpoint"),
)


def raw_layout(with_detector: bool, surfaces: Sequence[str], with_allocation: bool = False
               ) -> list[tuple[Column, int]]:
    """The recorder's raw row: (column, offset of its first value) in block order: time, each
    surface signal for all surfaces, flight state, setpoints, then the detector's blocks and
    the allocator's."""
    blocks = [TIME, *SURFACE_SIGNALS, *FLIGHT, *SETPOINTS]
    if with_detector:
        blocks += DETECTOR_SIGNALS
    if with_allocation:
        blocks += ALLOCATION_SIGNALS
    out, o = [], 0
    for c in blocks:
        out.append((c, o))
        o += len(surfaces) if c.per_surface else 1
    return out


def raw_width(with_detector: bool, surfaces: Sequence[str], with_allocation: bool = False
              ) -> int:
    c, o = raw_layout(with_detector, surfaces, with_allocation)[-1]
    return o + (len(surfaces) if c.per_surface else 1)


def column_names(with_detector: bool, surfaces: Sequence[str], with_allocation: bool = False
                 ) -> list[str]:
    """The file's column order: time, then per surface its signals (and the detector's, and
    the allocator's), then the flight state and the setpoints."""
    names = [TIME.name]
    for s in surfaces:
        sigs = (SURFACE_SIGNALS + (DETECTOR_SIGNALS if with_detector else ())
                + (ALLOCATION_SIGNALS if with_allocation else ()))
        names += [c.name.replace("<s>", s) for c in sigs]
    names += [c.name for c in FLIGHT + SETPOINTS]
    return names


def raw_index_and_scale(with_detector: bool, surfaces: Sequence[str],
                        with_allocation: bool = False) -> tuple[list[int], list[float]]:
    """For each name of ``column_names``: its index in the raw row and its unit factor."""
    where: dict[str, tuple[int, float]] = {}
    for c, o in raw_layout(with_detector, surfaces, with_allocation):
        for j, name in enumerate(c.names(surfaces)):
            where[name] = (o + j, c.scale)
    names = column_names(with_detector, surfaces, with_allocation)
    return [where[n][0] for n in names], [where[n][1] for n in names]


def unit_of(name: str) -> str:
    """The unit of a recorded column (KeyError for a name that is not one): a per-surface
    column is ``<surface>`` + its signal's suffix, whatever the aircraft calls the surface."""
    for c in (TIME, *FLIGHT, *SETPOINTS):
        if name == c.name:
            return c.unit
    for c in (*SURFACE_SIGNALS, *DETECTOR_SIGNALS, *ALLOCATION_SIGNALS):
        suffix = c.name.removeprefix("<s>")
        if name.endswith(suffix) and len(name) > len(suffix):
            return c.unit
    raise KeyError(name)


def markdown_table() -> str:
    """The README's column table."""
    lines = ["| column | unit | meaning |", "| --- | --- | --- |"]
    for c in (TIME, *SURFACE_SIGNALS, *FLIGHT, *SETPOINTS, *DETECTOR_SIGNALS):
        lines.append(f"| `{c.name}` | {c.unit} | {c.meaning} |")
    return "\n".join(lines)


def allocation_markdown_table() -> str:
    """The docs' table of the columns a ``control.allocation: wls`` run adds."""
    lines = ["| column | unit | meaning |", "| --- | --- | --- |"]
    for c in ALLOCATION_SIGNALS:
        lines.append(f"| `{c.name}` | {c.unit} | {c.meaning} |")
    return "\n".join(lines)
