"""The scenario's ``control`` block: how the flight computer turns the control law's demands
into surface commands, and whether those follow the diagnosis.

``allocation: mixer`` flies the aircraft's own mixing (its XML's ``<channel name="mixer">``)
untouched. ``allocation: wls`` puts a constrained weighted-least-squares allocator after it
(``ucav_jsb.sim.flight_computer``): the moment the healthy aircraft's mixer command would
produce, computed from the onboard model, is re-allocated over the surfaces within their
travel and rate, and ``reconfigure`` says what reshapes the allocation after a fault.

The checks that need more than one key (a latency outside ``truth``, reconfiguration under
the mixer, an aircraft whose control-effectiveness matrix leaves an axis unmoved) run on the
raw mapping (``check_control``), so they report with the scenario's other problems.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field

from ucav_jsb.fields import Real, StrictModel, _Range

from .problems import Problem

LAWS: tuple[str, ...] = ("aircraft", "generic")
ALLOCATIONS: tuple[str, ...] = ("mixer", "wls")
RECONFIGURE_MODES: tuple[str, ...] = ("none", "detector", "detector_raw", "truth")
DEFAULT_ASSESS_S = 10.0


class ControlSpec(StrictModel):
    """The flight computer's command path: the control law's demands through the aircraft's
    mixer, or through a control allocator that can follow the diagnosis."""

    law: Literal[LAWS] = Field(  # type: ignore[valid-type]
        "aircraft", description="The flight-control law. aircraft: the aircraft XML's own "
        "(its ap/* autopilot channel and mixer). generic: attitude (pitch, bank, heading "
        "through bank, sideslip and yaw-rate damping) and speed hold designed at the start "
        "of the flight from the aircraft's own JSBSim trim and linearisation (an LQR per "
        "axis, gain-scheduled on q-bar), its moment demands allocated over the surfaces by "
        "weighted least squares and its throttle from the speed loop; an aircraft flown "
        "with it needs no ap/* law (ucav_jsb.control.law).")
    allocation: Literal[ALLOCATIONS] = Field(  # type: ignore[valid-type]
        "mixer", description="mixer: the aircraft's own surface mixing (its XML's mixer "
        "channel), as it is. wls: the moment that mixing would give the healthy aircraft "
        "(onboard design model, onboard q-bar) is allocated by weighted least squares over "
        "the surfaces, within their travel and their servos' no-load rate; with no fault and "
        "nothing saturated it gives the mixer's command.")
    reconfigure: Literal[RECONFIGURE_MODES] = Field(  # type: ignore[valid-type]
        "none", description="What reshapes the allocation after a fault (allocation wls "
        "only). none: the healthy model throughout. detector: the detector's graded output "
        "and fault kind, once given. detector_raw: its running failure-rate estimate every "
        "sample, ungraded (and the kinds it names). truth: the true fault, latency_s after it "
        "happens (the oracle). A loss f scales the surface's column by 1 - f; a stuck or "
        "hard-over surface is held at its measured position and its moment fed forward; a "
        "floating one leaves the allocation; an oscillatory one is held at its command; a "
        "weak motor lowers the surface's rate limit.")
    latency_s: Annotated[Real, _Range(lo=0.0, unit="s")] | None = Field(
        None, description="reconfigure truth only: the delay from the fault to the "
        "allocator's knowing it [s]. Omitted: 0.")
    assess_s: Annotated[Real, _Range(lo=0.0, lo_open=True, unit="s")] = Field(
        DEFAULT_ASSESS_S, description="Each damage event's recovery (summary.json "
        "events[].recovery: survived, recoverable, attitude errors, altitude lost, recovery "
        "time) is assessed over this long after the fault [s].")

    @property
    def truth_latency_s(self) -> float:
        """The truth's latency [s] (0 when not given)."""
        return 0.0 if self.latency_s is None else float(self.latency_s)


def check_control(data: Mapping[str, Any], bad: set[str], aircraft_dir: Path | None
                  ) -> list[Problem]:
    """The control block's cross-key problems: a latency outside ``truth``, reconfiguration
    under the mixer or after a detector that is not flown, and ``wls`` on an aircraft whose
    onboard B leaves an axis unmoved at the initial state. A key that already failed its own
    check is not looked at again."""
    from .scenario import _number  # the scenario's reading of a raw number

    block = data.get("control")
    if not isinstance(block, Mapping):
        block = {}
    if "control" in bad:
        return []
    problems: list[Problem] = []
    law = block.get("law", "aircraft")
    if "control.law" not in bad and aircraft_dir is not None and law in LAWS:
        message = law_problem(str(aircraft_dir), law)
        if message:
            problems.append(Problem("control.law", message))
    allocation = block.get("allocation", "mixer")
    mode = block.get("reconfigure", "none")
    mode_ok = "control.reconfigure" not in bad and mode in RECONFIGURE_MODES
    if ("control.latency_s" not in bad and block.get("latency_s") is not None and mode_ok
            and mode != "truth"):
        problems.append(Problem("control.latency_s",
                                f"belongs to reconfigure: truth alone (reconfigure is {mode!r}; "
                                "the detector's own timing is what the other modes measure)"))
    detector = data.get("detector")
    method = detector.get("method") if isinstance(detector, Mapping) else None
    if mode_ok and mode.startswith("detector") and method == "none":
        problems.append(Problem("control.reconfigure",
                                f"{mode!r} follows the detector, but detector.method is "
                                "'none'"))
    if (mode_ok and mode != "none" and "control.allocation" not in bad
            and allocation == "mixer"):
        problems.append(Problem("control.reconfigure",
                                f"{mode!r} needs allocation: wls (the mixer is fixed in the "
                                "aircraft's XML and cannot follow a diagnosis)"))
    needs_b = (allocation == "wls" and "control.allocation" not in bad) or law == "generic"
    if needs_b and aircraft_dir is not None:
        initial = data.get("initial")
        h = v = None
        if isinstance(initial, Mapping) and not any(k.startswith("initial") for k in bad):
            h, v = _number(initial.get("altitude_m")), _number(initial.get("airspeed_mps"))
        if h is not None and v is not None:
            message = singular_axis_problem(str(aircraft_dir), h, v)
            if message:
                key = ("control.allocation" if allocation == "wls"
                       and "control.allocation" not in bad else "control.law")
                if key == "control.law":
                    message = message.replace("wls cannot allocate",
                                              "the generic law cannot allocate")
                problems.append(Problem(key, message))
    return problems


@lru_cache(maxsize=64)
def law_problem(aircraft_dir: str, law: str) -> str | None:
    """Why ``law`` cannot fly this aircraft (None when it can): ``aircraft`` needs the XML's
    own law, every property of ``ucav_jsb.aircraft.LAW_PROPERTIES`` defined in a model that
    has a flight control (a <property> declaration or a component's name); ``generic``
    needs the onboard model's control effectiveness (checked with the initial state)."""
    from ucav_jsb.aircraft import LAW_PROPERTIES, AircraftError, fcs_components

    if law != "aircraft":
        return None
    d = Path(aircraft_dir)
    xml = d / f"{d.name}.xml"
    try:
        text = xml.read_text()
        comps = fcs_components(d)
    except (OSError, AircraftError):
        return None  # the aircraft's own problem, reported with its key
    if not comps and "<flight_control" not in text and "<system" not in text:
        return None  # no flight control at all: what the model lacks is the loader's to say
    missing = [p for p in LAW_PROPERTIES.values()
               if p not in comps and f">{p}</property>" not in text]
    if not missing:
        return None
    return (f"'aircraft' flies the aircraft's own law, but {xml} has none "
            f"({', '.join(missing)} not defined): fly it with control: {{law: generic}}")


@lru_cache(maxsize=64)
def singular_axis_problem(aircraft_dir: str, altitude_m: float, airspeed_mps: float
                          ) -> str | None:
    """Why ``wls`` cannot fly this aircraft at this state (None when it can): the onboard
    control-effectiveness matrix B (design tables, ISA q-bar and Mach at the state, alpha and
    beta zero, surfaces neutral) must move every axis, the three independently
    (``ucav_jsb.control.Controllability``, the test ``check-aircraft`` makes at the trim)."""
    from ucav_jsb.aircraft import AircraftError
    from ucav_jsb.control import ControlEffectiveness
    from ucav_jsb.detector.isa import isa

    try:
        ce = ControlEffectiveness.from_aircraft(aircraft_dir)
    except AircraftError as exc:
        return f"wls needs the aircraft's onboard control-effectiveness model: {exc}"
    air = isa(altitude_m)
    problem = ce.controllability(0.5 * air["density_kgm3"] * airspeed_mps**2,
                                 airspeed_mps / air["speed_of_sound_mps"]).problem()
    return None if problem is None else f"wls cannot allocate at the initial state: {problem}"


__all__ = ["LAWS", "law_problem", "ALLOCATIONS", "RECONFIGURE_MODES", "ControlSpec",
           "check_control", "singular_axis_problem"]
