"""``check_aircraft``: is an aircraft folder flyable by this project? Every problem at once.

What it checks, in this order, each step reporting all it finds (a later step runs on what
the earlier ones could read):

1. the folder holds ``<name>.xml`` and a surface manifest ``surfaces.yaml``
   (``ucav_jsb.aircraft.read_manifest``: every key, axis, hinge_flow, property name); an
   optional key a surface leaves out is a note naming the faults that disables;
2. the actuators file the manifest names: one valid entry per declared surface;
3. each surface's hinge tables in the XML: the C_h function (a 2-D table over deflection and
   the flow angle the manifest says, not zero everywhere) and the design area x chord product;
4. each surface's travel: every ``<clipto>`` on the flight-control path from its command to
   its position (``ucav_jsb.aircraft.travel_problems``, either side on its own), whose wider
   side must be the servo's ``travel_deg`` in the actuators file and lie within the C_h
   table's rows;
5. in a child process (a property JSBSim cannot resolve aborts the process that destroys the
   model): the model loads — when it does not, JSBSim's own messages, read from the child's
   file descriptors, and where this project looks for engines — and runs; every property the
   lockstep needs (``PROPS``, ``AP_OUTPUTS``), the manifest names and the XML itself reads
   exists, with did-you-mean from JSBSim's own catalog among the properties that could play
   the same role (same unit, defined the same way, not already named by the manifest);
6. when the names and tables are sound: a level trim at the stated flight condition, and at
   that trim, with integration suspended (the state stays the trim's), each surface moved
   ``PROBE_DEG`` either way through its actuator position with effectiveness 1 and
   ``PROBE_EFFECTIVENESS``: the position follows; JSBSim's aerodynamic moments change, and at
   the lower effectiveness by that fraction; the C_h change equals the table's between the
   same deflections in degrees (a row variable in radians changes C_h 57.3 times too little);
   the design hinge moment is qbar x area x chord x C_h x effectiveness x hinge scale.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ucav_jsb.aircraft import (_PASS_THROUGH, OPTIONAL_PROPERTY_KEYS, PROPERTY_KEYS,
                               HingeTable, Manifest, _component_inputs, _xml_roots,
                               fcs_components, hinge_table_problems, manifest_problems,
                               optional_key_notes, travel_by_surface)
from ucav_jsb.units import FT_TO_M, RAD_TO_DEG

DEFAULT_ALTITUDE_M = 3000.0
DEFAULT_AIRSPEED_MPS = 180.0
# Each surface is moved this far either side of its trim, within its travel [deg].
PROBE_DEG = 2.0
# The effectiveness the moments are measured at beside 1: the aerodynamics must scale by it.
PROBE_EFFECTIVENESS = 0.5
# Accepted departure of the moment ratio from PROBE_EFFECTIVENESS: a model multiplying every
# coefficient of the surface by its effectiveness gives it to round-off.
_EFFECTIVENESS_TOL = 0.05
# A surface whose moment derivative is below this, as a coefficient per rad on the wing's
# area and span, moves no moment at all.
_NO_MOMENT_PER_RAD = 1e-4
# JSBSim's table lookup and ours are the same bilinear interpolation of the same numbers.
_HINGE_SLOPE_TOL = 0.02
_HINGE_VALUE_TOL = 0.01  # of the table's largest |C_h|
_DESIGN_TOL = 0.01
_TRAVEL_TOL_DEG = 0.01  # the XML stores radians to 6 decimals
_CHILD_TIMEOUT_S = 180.0
# Elements whose text is a property the model reads (JSBSim's FCS inputs, function
# arguments, table lookups, switch and sensor inputs).
_READING_TAGS = ("property", "independentVar", "input")
_FLOW_PROPERTY = {"alpha": "aero/alpha-deg", "beta": "aero/beta-deg"}
# The wing's reference area [ft2] and span [ft]: the scale of "no moment at all".
_WING_AREA, _WING_SPAN = "metrics/Sw-sqft", "metrics/bw-ft"
# The last '-' word of a property name JSBSim's conventions use as its unit.
_UNITS = frozenset({"rad", "deg", "norm", "psf", "ftlbf", "lbsft", "fps", "kts", "ft", "lbs",
                    "sec", "rad_sec", "deg_sec", "s", "slugs_ft3", "r", "mps", "m", "pa",
                    "n", "nm", "pct", "kg", "lbf"})
# How the model defines the property each manifest key names.
_KEY_KINDS: dict[str, tuple[str, ...]] = {
    "command_rad": ("component",),
    "position_rad": ("component",),
    "actuator_position_rad": ("declared",),
    "effectiveness": ("declared",),
    "hinge_scale": ("declared",),
    "hinge_offset_ftlbf": ("declared",),
    "hinge_ftlbf": ("function", "component"),
    "hinge_coefficient": ("function", "component"),
    "hinge_design_ftlbf": ("function", "component"),
    "hinge_damping_ftlbf_s": ("function", "component"),
}
_DECLARED_VALUE = {"effectiveness": "1.0", "hinge_scale": "1.0"}  # else 0.0
_CONTRACT = "the airframe contract (ucav_jsb.sim.airframe.PROPS, AP_OUTPUTS)"


@dataclass
class AircraftReport:
    """What ``check_aircraft`` found: ``problems`` (empty: flyable), ``notes`` (what the
    aircraft cannot fly, e.g. the faults a missing optional key disables) and the trim."""

    aircraft_dir: Path
    surfaces: tuple[str, ...] = ()
    problems: list[str] = field(default_factory=list)
    altitude_m: float = DEFAULT_ALTITUDE_M
    airspeed_mps: float = DEFAULT_AIRSPEED_MPS
    trim: dict[str, float] | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems and self.trim is not None


def _referenced_properties(xml_path: Path) -> list[str]:
    """Every property name the aircraft file reads (leading '-' of a negated input dropped),
    in file order, once each."""
    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError):
        return []
    names = []
    for el in root.iter():
        if el.tag in _READING_TAGS and el.text and el.text.strip():
            name = el.text.strip().lstrip("-").strip()
            # a number is a constant input, not a property
            try:
                float(name)
            except ValueError:
                names.append(name)
    return list(dict.fromkeys(names))


def _actuator_problems(manifest: Manifest) -> tuple[dict[str, float], list[str]]:
    """Each surface's servo travel [rad] from the actuators file, and its problems."""
    from ucav_jsb.sim.actuator import load_actuator_params

    path = manifest.actuators_file
    try:
        mapping = yaml.safe_load(path.read_text())
    except OSError as exc:
        return {}, [f"{path}: cannot read the actuators file ({exc.strerror or exc})"]
    except yaml.YAMLError as exc:
        return {}, [f"{path}: not valid YAML ({exc})"]
    try:
        params = load_actuator_params(mapping, manifest)
    except ValueError as exc:
        return {}, [f"{path}: {line}" for line in str(exc).splitlines()]
    return {s: p.travel_rad for s, p in params.items()}, []


def _contract() -> list[str]:
    from ucav_jsb.sim.airframe import AP_OUTPUTS, PROPS

    return [*PROPS.values(), *AP_OUTPUTS]


def _law_properties() -> list[str]:
    """The aircraft's own law in the contract: an aircraft without any of them has no law
    and is flown with control.law generic."""
    from ucav_jsb.aircraft import LAW_PROPERTIES
    from ucav_jsb.sim.airframe import AP_OUTPUTS

    return [*LAW_PROPERTIES.values(), *AP_OUTPUTS]


def _lawless(missing: list[str]) -> bool:
    return set(_law_properties()) <= set(missing)


LAWLESS_NOTE = ("the model has no control law of its own (none of {props} is defined): fly "
                "it with control: {{law: generic}} (ucav_jsb.control.law designs one from its "
                "trim and linearisation); control.law aircraft, the default, is refused for it")


def _hinge_row_variables(xml: Path, manifest: Manifest) -> dict[str, str]:
    """The row variable of each surface's C_h table, as the XML spells it."""
    try:
        funcs = {f.get("name"): f for f in ET.parse(xml).getroot().iter("function")}
    except (OSError, ET.ParseError):
        return {}
    out = {}
    for s in manifest.surfaces:
        f = funcs.get(manifest.prop("hinge_coefficient", s))
        iv = None if f is None else f.find("table/independentVar")
        if iv is not None and iv.text:
            out[s] = iv.text.strip()
    return out


def _travel_and_table_problems(xml: Path, manifest: Manifest, tables: dict[str, HingeTable],
                               ranges: dict[str, tuple[float, float]],
                               servo_travel_rad: dict[str, float]) -> list[str]:
    """The clip against the servo's travel and the C_h rows; tables that carry no moment."""
    problems = []
    act = manifest.actuators_file
    for s in manifest.surfaces:
        t = tables.get(s)
        ch_name = manifest.prop("hinge_coefficient", s)
        if t is not None and not np.any(t.ch):
            problems.append(f"{xml}: the C_h table of {s} ({ch_name}) is zero everywhere: "
                            "the servo would carry no hinge moment and the detector sees "
                            "nothing (a stub to fill?)")
        if t is not None and t.area_m2 * t.chord_m == 0.0:
            problems.append(f"{xml}: the design hinge moment of {s} "
                            f"({manifest.prop('hinge_design_ftlbf', s)}) has a zero area or "
                            "chord <value>")
        if s not in ranges:
            continue
        lo, hi = (math.degrees(v) for v in ranges[s])
        wide = max(-lo, hi)
        span = f"{lo:g} to {hi:g} deg"
        if s in servo_travel_rad:
            travel = math.degrees(servo_travel_rad[s])
            if abs(travel - wide) > _TRAVEL_TOL_DEG:
                problems.append(
                    f"{act}: surfaces.{s}.travel_deg: {travel:g} deg, but the flight control "
                    f"clips {s} to {span} on its way from {manifest.prop('command_rad', s)!r} "
                    f"to {manifest.prop('position_rad', s)!r}: the servo's travel must be the "
                    f"clip's wider side, {wide:g} deg")
        # the servo reaches either stop (a hard-over does), whichever side the clip favours
        reach = math.degrees(servo_travel_rad.get(s, math.radians(wide)))
        if t is not None and (-reach < t.delta_deg.min() - _TRAVEL_TOL_DEG
                              or reach > t.delta_deg.max() + _TRAVEL_TOL_DEG):
            problems.append(f"{xml}: the C_h table of {s} ({ch_name}) has rows from "
                            f"{t.delta_deg.min():g} to {t.delta_deg.max():g} deg but its servo "
                            f"reaches -{reach:g} to {reach:g} deg: beyond its rows JSBSim holds "
                            "the edge value")
    return problems


def check_aircraft(aircraft_dir: str | Path, altitude_m: float = DEFAULT_ALTITUDE_M,
                   airspeed_mps: float = DEFAULT_AIRSPEED_MPS) -> AircraftReport:
    """Check an aircraft folder and, when its names and tables are sound, trim it level and
    check its behaviour at the trim.

    The manifest (every key), the actuators file (one entry per declared surface), each
    surface's hinge functions and its travel (the clips between its command and its
    position, against the servo's) are read here; the model is then loaded in a child
    process (a property JSBSim cannot resolve aborts the process that destroys the model),
    where every property of the contract, of the manifest and of the XML itself is looked up,
    the aircraft trimmed and each surface moved about the trim: its effectiveness must scale
    its aerodynamic moments and its C_h must follow the table's rows in degrees.

    Parameters
    ----------
    aircraft_dir
        The aircraft folder: ``<name>/<name>.xml``, its ``surfaces.yaml`` and the actuators
        file that names.
    altitude_m
        Trim altitude above sea level [m].
    airspeed_mps
        Trim true airspeed [m/s].

    Returns
    -------
    AircraftReport
        ``problems`` lists every problem found (empty: flyable), ``notes`` what the
        aircraft's files leave out (the faults a missing optional key disables), ``trim``
        the level trim when it flew, ``ok`` no problems and a trim. Never raises for a bad
        aircraft.
    """
    d = Path(aircraft_dir).expanduser().resolve()
    report = AircraftReport(d, altitude_m=float(altitude_m), airspeed_mps=float(airspeed_mps))
    xml = d / f"{d.name}.xml"
    if not d.is_dir():
        report.problems.append(f"no aircraft folder {d}")
        return report
    if not xml.is_file():
        report.problems.append(f"{d} holds no {d.name}.xml (the JSBSim model is "
                               "<folder name>.xml)")
    manifest, problems = manifest_problems(d)
    report.problems += problems
    tables: dict[str, HingeTable] = {}
    ranges: dict[str, tuple[float, float]] = {}
    travel_probs: dict[str, str] = {}
    travel_at = 0
    sound = manifest is not None and xml.is_file()  # the names and tables the probe needs
    if manifest is not None:
        report.surfaces = manifest.surfaces
        report.notes += optional_key_notes(manifest)
        servo_travel, problems = _actuator_problems(manifest)
        report.problems += problems
        if xml.is_file():
            tables, problems = hinge_table_problems(d, manifest)
            ranges, travel_probs = travel_by_surface(d, manifest)
            report.problems += problems
            travel_at = len(report.problems)
            sound = sound and not problems and not travel_probs
            report.problems += _travel_and_table_problems(xml, manifest, tables, ranges,
                                                          servo_travel)
    if not xml.is_file():
        return report
    wanted: dict[str, tuple[str, str | None, str | None]] = {
        p: (_CONTRACT, None, None)
        for p in _contract()}
    if manifest is not None:
        for s in manifest.surfaces:
            for key in (*PROPERTY_KEYS, *OPTIONAL_PROPERTY_KEYS):
                prop = manifest.optional_prop(key, s)
                if prop is not None:
                    wanted.setdefault(prop, (f"surfaces.{s}.properties.{key}", key, s))
    for p in _referenced_properties(xml):
        wanted.setdefault(p, (f"read in {xml.name}", None, None))
    probe = None
    if sound:
        probe = {"travel_rad": ranges, "probe_deg": PROBE_DEG,
                 "effectiveness": PROBE_EFFECTIVENESS}
    child = _run_child(d, list(wanted), report.altitude_m, report.airspeed_mps, probe)
    if "fatal" in child:
        report.problems.append(child["fatal"])
        return report
    told = "\n".join(report.problems)
    missing = [p for p in child.get("missing", [])
               if f'<function name="{p}">' not in told]  # a missing hinge table, reported
    if _lawless(missing):
        law = _law_properties()
        report.notes.append(LAWLESS_NOTE.format(props=", ".join(law)))
        missing = [p for p in missing if p not in law]
    if missing:
        report.problems += _missing_messages(d, manifest, missing, wanted,
                                             child.get("catalog", []))
    if manifest is not None:  # a path to or from a property that is not there is said above
        report.problems[travel_at:travel_at] = [
            msg for s, msg in travel_probs.items()
            if not {manifest.prop("command_rad", s), manifest.prop("position_rad", s)}
            & set(missing)]
    report.problems += child.get("errors", [])
    if "trim" in child:
        report.trim = child["trim"]
    elif sound and not report.problems:
        report.problems.append("no trim came back from the checking process")
    if "probe" in child and manifest is not None:
        report.problems += _behaviour_problems(child["probe"], manifest, tables,
                                               _hinge_row_variables(xml, manifest))
    return report


# --- did you mean, among properties of the same role ------------------------------------------
def _unit(name: str) -> str | None:
    leaf = name.rsplit("/", 1)[-1]
    word = leaf.rsplit("-", 1)[-1].lower() if "-" in leaf else None
    return word if word in _UNITS else None


def _property_kinds(d: Path) -> dict[str, str]:
    """How the model defines each property it defines: 'component' (a flight-control
    component's output), 'function' (a named <function>) or 'declared' (a <property> of a
    <flight_control>, <autopilot> or <system>)."""
    kinds: dict[str, str] = {}
    for root in _xml_roots(d):
        for parent in root.iter():
            if parent.tag in ("flight_control", "autopilot", "system"):
                for c in parent:
                    if c.tag == "property" and c.text and c.text.strip():
                        kinds[c.text.strip()] = "declared"
        for f in root.iter("function"):
            if f.get("name"):
                kinds[f.get("name")] = "function"
    for p in fcs_components(d):
        kinds[p] = "component"
    return kinds


def _follows(comps: dict[str, ET.Element], pos: str, source: str) -> bool:
    """Whether ``pos`` follows ``source`` through components that pass their one input on
    (gains, single-input summers, actuators, filters) or select it (switches)."""
    seen: set[str] = set()

    def walk(prop: str) -> bool:
        if prop == source:
            return True
        el = comps.get(prop)
        if el is None or prop in seen or el.tag not in _PASS_THROUGH:
            return False
        seen.add(prop)
        inputs = _component_inputs(el)
        if el.tag != "switch" and len(inputs) != 1:
            return False
        return any(walk(q) for q, _ in inputs)

    return walk(pos)


def _missing_messages(d: Path, manifest: Manifest | None, missing: list[str],
                      wanted: dict[str, tuple[str, str | None, str | None]],
                      catalog: list[str]) -> list[str]:
    """One line per missing property, suggesting only a property that could play its role:
    the same unit word, defined the way its manifest key needs (a position Python writes is a
    declared property, a command a component the position follows), and none the manifest
    already names (never a surface's own position for its actuator's)."""
    kinds = _property_kinds(d)
    comps = fcs_components(d)
    aero_reads: set[str] = set()
    try:
        aero = ET.parse(d / f"{d.name}.xml").getroot().find("aerodynamics")
        if aero is not None:
            aero_reads = {el.text.strip() for el in aero.iter("property") if el.text}
    except (OSError, ET.ParseError):
        pass
    claimed = ({p for s in manifest.surfaces for p in manifest.decls[s].properties.values()}
               if manifest is not None else set())

    def fits(p: str, c: str, key: str | None, s: str | None) -> bool:
        if c in claimed:
            return False
        up, uc = _unit(p), _unit(c)
        if up is not None and up != uc:
            return False
        if key is None or manifest is None or s is None:
            return True
        if kinds.get(c) not in _KEY_KINDS[key]:
            return False
        pos = manifest.prop("position_rad", s)
        if key in ("command_rad", "actuator_position_rad") and pos in comps:
            return _follows(comps, pos, c)
        if key == "position_rad":
            return c in aero_reads
        return True

    out, law = [], []
    for p in missing:
        what, key, s = wanted.get(p, ("?", None, None))
        options = [c for c in catalog if fits(p, c, key, s)]
        best = difflib.get_close_matches(p, options, n=1, cutoff=0.75)
        if not best and what == _CONTRACT and p.startswith("ap/"):
            law.append(p)  # said together: the control law is not there yet
            continue
        if best:
            hint = f"; did you mean {best[0]!r}?"
        elif key in _KEY_KINDS and _KEY_KINDS[key] == ("declared",):
            hint = (f"; declare it in <flight_control>: <property value="
                    f"\"{_DECLARED_VALUE.get(key, '0.0')}\">{p}</property> "
                    f"({PROPERTY_KEYS[key]})")
        elif key is not None:
            hint = f" ({({**PROPERTY_KEYS, **OPTIONAL_PROPERTY_KEYS})[key]})"
        else:
            hint = ""
        out.append(f"property {p!r} ({what}) does not exist in the model{hint}")
    if law:
        out.append(f"the control law's properties {', '.join(law)} ({_CONTRACT}) do not "
                   "exist in the model: the aircraft's flight control must hold the law "
                   "(the ucav's autopilot channel is a complete example)")
    return out


# --- behaviour at the trim --------------------------------------------------------------------
def _table_ch(t: HingeTable, delta_deg: float, flow_deg: float) -> float:
    """C_h from the project's copy of the table, held at its edges as JSBSim holds them."""
    from scipy.interpolate import RegularGridInterpolator

    f = RegularGridInterpolator((t.delta_deg, t.flow_deg), t.ch)
    x = np.clip(delta_deg, t.delta_deg.min(), t.delta_deg.max())
    y = np.clip(flow_deg, t.flow_deg.min(), t.flow_deg.max())
    return float(f([[x, y]])[0])


def _behaviour_problems(probe: dict[str, Any], manifest: Manifest,
                        tables: dict[str, HingeTable], rows: dict[str, str]) -> list[str]:
    """Judge what the child measured at the trim (see the module's step 6)."""
    problems = []
    k_low = probe["effectiveness"]
    for s in manifest.surfaces:
        r = probe["surfaces"][s]
        a, b = r["at_rad"]
        span_deg = f"{math.degrees(a):.2f} to {math.degrees(b):.2f} deg"
        healthy, damaged = r["k1"], r["k_low"]
        act, pos = manifest.prop("actuator_position_rad", s), manifest.prop("position_rad", s)
        eff = manifest.prop("effectiveness", s)
        got = [h["position_rad"] for h in healthy]
        if any(abs(g - x) > 1e-9 for g, x in zip(got, (a, b))):
            problems.append(f"{s}: its position {pos!r} does not follow {act!r} while "
                            f"actuators/external is 1 (wrote {math.degrees(b):.3f} deg, read "
                            f"{math.degrees(got[1]):.3f} deg): the aerodynamics must read the "
                            "servo's position")
            continue
        d1 = (np.array(healthy[1]["moments"]) - healthy[0]["moments"]) / (b - a)
        d_low = (np.array(damaged[1]["moments"]) - damaged[0]["moments"]) / (b - a)
        n1 = float(d1 @ d1)
        if math.sqrt(n1) < _NO_MOMENT_PER_RAD * probe["reference_ftlbf"]:
            problems.append(f"{s}: moving it {span_deg} at the trim changes none of JSBSim's "
                            f"aerodynamic moments (l, m, n): the aerodynamics does not read "
                            f"its position {pos!r}")
        else:
            ratio = float(d1 @ d_low) / n1
            if abs(ratio - k_low) > _EFFECTIVENESS_TOL:
                why = (" (unchanged: no aerodynamic coefficient reads it)"
                       if abs(ratio - 1.0) < _EFFECTIVENESS_TOL else "")
                problems.append(
                    f"{s}: its effectiveness {eff!r} does not scale its aerodynamic moments: "
                    f"at {k_low:g} the moment per degree of {s} is {100 * ratio:.0f} % of the "
                    f"healthy one{why}, expected {100 * k_low:.0f} %; multiply each "
                    f"aerodynamic coefficient of {s} by it (damage would change nothing in "
                    "flight while its hinge moment still drops)")
        t = tables.get(s)
        if t is None:
            continue
        ch_name = manifest.prop("hinge_coefficient", s)
        flow = r["flow_deg"]
        try:
            ea, eb = (_table_ch(t, math.degrees(x), flow) for x in (a, b))
        except ValueError as exc:  # rows or columns out of order
            problems.append(f"{s}: the C_h table {ch_name} cannot be interpolated ({exc}): "
                            "its rows and columns must ascend")
            continue
        ga, gb = (h["ch"] for h in healthy)
        row = rows.get(s, "?")
        if abs(eb - ea) > 1e-9:
            slope = (gb - ga) / (eb - ea)
            if abs(slope - 1.0) > _HINGE_SLOPE_TOL:
                if abs(slope * RAD_TO_DEG - 1.0) < 0.05:
                    why = (f": its row variable {row!r} reads the deflection in radians, the "
                           "rows are degrees")
                elif abs(slope / RAD_TO_DEG - 1.0) < 0.05:
                    why = (f": its row variable {row!r} reads 57.3 times the deflection in "
                           "degrees (the rows must be degrees)")
                elif abs(slope) < 0.05:
                    why = f": its row variable {row!r} does not follow the position {pos!r}"
                else:
                    why = f" (row variable {row!r})"
                problems.append(
                    f"{s}: moving it {span_deg} changes {ch_name} by {gb - ga:.4g} where its "
                    f"table gives {eb - ea:.4g} between those deflections in degrees (ratio "
                    f"{slope:.4g}){why}")
                continue
        scale = max(float(np.abs(t.ch).max()), 1e-12)
        if max(abs(ga - ea), abs(gb - eb)) > _HINGE_VALUE_TOL * scale:
            problems.append(
                f"{s}: {ch_name} at the trim is {ga:.4g} where its table gives {ea:.4g} at "
                f"{math.degrees(a):.2f} deg and {t.flow_variable} {flow:.2f} deg: the function "
                "must be the table alone, its column variable "
                f"{_FLOW_PROPERTY[t.flow_variable]!r}")
            continue
        area_chord_ft3 = t.area_m2 * t.chord_m / FT_TO_M**3
        for k, recs in ((1.0, healthy), (k_low, damaged)):
            h = recs[1]
            want = probe["qbar_psf"] * area_chord_ft3 * h["ch"] * k * r["hinge_scale"]
            if abs(h["design_ftlbf"] - want) > _DESIGN_TOL * max(abs(want), 1e-9):
                problems.append(
                    f"{s}: {manifest.prop('hinge_design_ftlbf', s)} is {h['design_ftlbf']:.4g} "
                    f"ft lbf at effectiveness {k:g}, where qbar x area x chord x C_h x "
                    f"effectiveness x hinge scale is {want:.4g}: it must be that product "
                    f"(with {eff!r})")
                break
    return problems


# --- the child process ------------------------------------------------------------------------
_CHILD = r"""
import json, os, sys
sys.path.insert(0, sys.argv[1])
from ucav_jsb.sim.check import _child_main
_child_main(json.loads(sys.stdin.read()))
"""


def _run_child(d: Path, props: list[str], altitude_m: float, airspeed_mps: float,
               probe: dict[str, Any] | None) -> dict[str, Any]:
    pkg_parent = str(Path(__file__).resolve().parents[2])
    job = {"dir": str(d), "props": props, "altitude_m": altitude_m,
           "airspeed_mps": airspeed_mps, "probe": probe}
    try:
        res = subprocess.run([sys.executable, "-c", _CHILD, pkg_parent], input=json.dumps(job),
                             capture_output=True, text=True, timeout=_CHILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return {"fatal": f"checking the model timed out after {_CHILD_TIMEOUT_S:g} s"}
    # The child writes one JSON line after looking the properties up and one at the end; a
    # model that aborts the process while running leaves only the first.
    out: dict[str, Any] = {}
    for ln in res.stdout.splitlines():
        if ln.startswith("{"):
            out.update(json.loads(ln))
    if out.get("done"):
        return out
    tail = (res.stderr or res.stdout).strip().splitlines()[-3:]
    crash = (f"the model aborted the checking process while running (exit "
             f"{res.returncode}): " + " | ".join(tail))
    if "missing" not in out:
        return {"fatal": crash}
    if not out["missing"]:  # nothing else explains the abort
        out.setdefault("errors", []).append(crash)
    return out


class _CapturedOutput:
    """Points file descriptors 1 and 2 at a temporary file for the duration: JSBSim prints
    its load errors from C++, past Python's sys.stdout. ``text`` holds what it printed."""

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self._file = tempfile.TemporaryFile()
        self._saved = (os.dup(1), os.dup(2))
        os.dup2(self._file.fileno(), 1)
        os.dup2(self._file.fileno(), 2)
        self.text = ""
        return self

    def __exit__(self, *exc):
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(self._saved[0], 1)
        os.dup2(self._saved[1], 2)
        for fd in self._saved:
            os.close(fd)
        self._file.seek(0)
        self.text = self._file.read().decode("utf-8", "replace")
        self._file.close()
        return False


_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def _jsbsim_said(text: str) -> list[str]:
    lines = [_ANSI.sub("", ln).strip() for ln in text.splitlines()]
    return list(dict.fromkeys(ln for ln in lines if ln))


def _file_hints(d: Path, said: list[str]) -> list[str]:
    """Where this project looks for each engine, thruster or system file JSBSim could not
    open, and the copy a JSBSim-shipped aircraft would use."""
    import jsbsim

    root = Path(jsbsim.get_default_root_dir())
    tags: dict[str, str] = {}
    try:
        for el in ET.parse(d / f"{d.name}.xml").getroot().iter():
            if el.get("file") and el.tag in ("engine", "thruster", "system"):
                tags.setdefault(el.get("file"), el.tag)
    except (OSError, ET.ParseError):
        return []
    hints = []
    for ln in said:
        m = re.search(r"Could not open file:\s*(\S+)", ln)
        if not m:
            continue
        name = Path(m.group(1)).name.removesuffix(".xml")
        tag = tags.get(name)
        if tag is None:
            continue
        if tag == "system":
            folder, shipped = d / "Systems", root / "systems" / f"{name}.xml"
        else:
            folder, shipped = d / "Engines", root / "engine" / f"{name}.xml"
        hint = (f"the {tag} file {name}.xml is read from {folder}/; JSBSim's own aircraft keep "
                f"theirs in the shared {shipped.parent.name}/ folder next to aircraft/")
        if shipped.is_file():
            hint += f": copy {shipped} into {folder}/"
        hints.append(hint)
    return list(dict.fromkeys(hints))


def _child_main(job: dict[str, Any]) -> None:
    """Runs in the child: load, run, look every property up, trim, probe; one JSON line
    out, then ``os._exit`` (destroying a model with an unresolved property aborts the
    process)."""
    os.environ["JSBSIM_DEBUG"] = "0"
    out: dict[str, Any] = {"errors": []}
    try:
        _child_body(job, out)
    except Exception as exc:  # report, never crash the parent's check
        out["errors"].append(f"{type(exc).__name__}: {exc}")
    out["done"] = True
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()
    os._exit(0)


def _child_body(job: dict[str, Any], out: dict[str, Any]) -> None:
    import jsbsim

    from ucav_jsb.sim.airframe import Airframe, AirframeError, _stdout_to_devnull

    d = Path(job["dir"])
    xml = d / f"{d.name}.xml"
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    ok, error = False, None
    with _CapturedOutput() as cap:
        try:
            ok = fdm.load_model_with_paths(d.name, str(d.parent), str(d / "Engines"),
                                           str(d / "Systems"), True)
        except Exception as exc:
            error = str(exc)
    if not ok:
        said = _jsbsim_said(cap.text)
        msg = f"{xml}: JSBSim could not load the model" + (f": {error}" if error else "")
        if said:
            msg += "; JSBSim said: " + " | ".join(said)
        out["errors"].append(msg)
        out["errors"] += _file_hints(d, said)
        return
    # Looked up right after loading, before anything runs: a property the model reads but
    # nobody defines throws from inside JSBSim's run, which may end this process.
    pm = fdm.get_property_manager()
    out["missing"] = [p for p in job["props"] if pm.get_node(p, False) is None]
    if out["missing"]:
        # catalog lines read "name (RW)"
        out["catalog"] = [ln.strip().split(" (")[0]
                          for ln in fdm.query_property_catalog("").splitlines() if ln.strip()]
    sys.stdout.write(json.dumps({"missing": out["missing"],
                                 "catalog": out.get("catalog", [])}) + "\n")
    sys.stdout.flush()
    lawless = _lawless(out["missing"])
    if [p for p in out["missing"] if not (lawless and p in _law_properties())]:
        return
    ran = True
    try:
        fdm["ic/h-sl-ft"] = 10000.0
        fdm["ic/vt-kts"] = 300.0
        with _stdout_to_devnull():
            fdm.run_ic()
            fdm.run()
            try:  # channels gated by the autopilot switch resolve their inputs when they run
                fdm["ap/engage"] = 1
            except Exception:
                pass
            fdm.run()
            fdm.run()
    except Exception as exc:
        ran = False
        out["errors"].append(f"{xml}: the model failed to run: {exc}")
    if job["probe"] is None or not ran:
        return
    try:
        af = Airframe(d, check=False, law="generic" if lawless else "aircraft")
        out["trim"] = af.trim(job["altitude_m"], job["airspeed_mps"]).as_dict()
    except AirframeError as exc:
        out["errors"].append(f"trim at {job['altitude_m']:g} m, {job['airspeed_mps']:g} m/s: "
                             f"{exc}")
        return
    out["probe"] = _probe(af, job["probe"])


def _probe(af: Any, job: dict[str, Any]) -> dict[str, Any]:
    """Each surface moved about the trim, integration suspended: what JSBSim computes."""
    from ucav_jsb.sim.airframe import PROPS

    fdm, m = af.fdm, af.manifest
    moments = [PROPS[k] for k in ("roll_moment_ftlbf", "pitch_moment_ftlbf",
                                  "yaw_moment_ftlbf")]
    fdm.suspend_integration()
    af.use_external_actuators(True)
    fdm.run()
    qbar = fdm[PROPS["qbar_psf"]]
    out: dict[str, Any] = {"qbar_psf": qbar, "effectiveness": job["effectiveness"],
                           "reference_ftlbf": qbar * fdm[_WING_AREA] * fdm[_WING_SPAN],
                           "surfaces": {}}
    step = math.radians(job["probe_deg"])
    for s in m.surfaces:
        act, eff = m.prop("actuator_position_rad", s), m.prop("effectiveness", s)
        lo, hi = job["travel_rad"][s]
        d0 = fdm[act]
        a, b = max(lo, d0 - step), min(hi, d0 + step)
        rec: dict[str, Any] = {"at_rad": [a, b], "hinge_scale": fdm[m.prop("hinge_scale", s)],
                               "flow_deg": fdm[_FLOW_PROPERTY[m.decls[s].hinge_flow]]}
        for name, k in (("k1", 1.0), ("k_low", job["effectiveness"])):
            fdm[eff] = k
            rec[name] = []
            for x in (a, b):
                fdm[act] = x
                fdm.run()
                rec[name].append({"position_rad": fdm[m.prop("position_rad", s)],
                                  "moments": [fdm[p] for p in moments],
                                  "ch": fdm[m.prop("hinge_coefficient", s)],
                                  "design_ftlbf": fdm[m.prop("hinge_design_ftlbf", s)]})
        fdm[eff] = 1.0
        fdm[act] = d0
        fdm.run()
        out["surfaces"][s] = rec
    return out


__all__ = ["AircraftReport", "check_aircraft", "DEFAULT_ALTITUDE_M", "DEFAULT_AIRSPEED_MPS",
           "PROBE_DEG", "PROBE_EFFECTIVENESS"]
