"""Finding an aircraft folder and reading its files, without JSBSim.

The aircraft declares its control surfaces in ``surfaces.yaml`` (the manifest, read by
``read_manifest``): their names, in the column order of every output, and the JSBSim property
names of each. Nothing outside the aircraft's own files lists surfaces.

The detector needs its own copy of each surface's hinge-coefficient table, read from the
aircraft XML by this project (not asked of JSBSim), so this module parses the XML itself.
"""

from __future__ import annotations

import difflib
import importlib.resources
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .units import FT_TO_M, PSF_TO_PA  # noqa: F401  (PSF_TO_PA documents the table's qbar unit)


class AircraftError(Exception):
    """An aircraft folder is missing or its files are malformed."""


def aircraft_root() -> Path:
    """The project's aircraft directory: the checkout's `aircraft/` when running from a source
    tree (editable install), else the copy shipped in the wheel as `ucav_jsb.aircraft_data`."""
    repo = Path(__file__).resolve().parents[1] / "aircraft"
    if (repo / "ucav" / "ucav.xml").is_file():
        return repo
    # files("ucav_jsb") / "aircraft_data": the data folder has no __init__.py, and files() of
    # a namespace package is a MultiplexedPath whose str() is not a path.
    return Path(str(importlib.resources.files("ucav_jsb") / "aircraft_data"))


# --- the manifest ---------------------------------------------------------------------------
MANIFEST_FILE = "surfaces.yaml"
# Each surface's JSBSim properties, by manifest key (the key says the unit JSBSim uses).
PROPERTY_KEYS: dict[str, str] = {
    "command_rad": "the control law's output, clipped at travel [rad]",
    "position_rad": "the position the aerodynamics uses [rad]",
    "actuator_position_rad": "the position Python writes when actuators/external is 1 [rad]",
    "effectiveness": "the damage multiplier on the surface's aerodynamic effect [-]",
    "hinge_ftlbf": "the hinge moment the servo carries, plant departures included [ft lbf]",
    "hinge_coefficient": "the function holding the C_h table (deflection x flow angle) [-]",
    "hinge_design_ftlbf": "the function: C_h x qbar x area x chord, a <product> whose two "
                          "<value>s are area [ft2] and chord [ft]",
    "hinge_scale": "the plant's hinge-moment scale (1: none) [-]",
    "hinge_offset_ftlbf": "the plant's hinge-moment offset (0: none) [ft lbf]",
}
# Properties an aircraft may declare; a run that needs one (a floating surface needs its
# hinge damping) names the missing property.
OPTIONAL_PROPERTY_KEYS: dict[str, str] = {
    "hinge_damping_ftlbf_s": "the aerodynamic hinge damping a disconnected (floating) "
                             "surface feels against its rate [ft lbf s/rad]",
}
# The fault kinds (scenario damage[].kind) each optional key enables: on a surface without
# it, those faults are refused when the scenario is validated.
OPTIONAL_KEY_FAULTS: dict[str, tuple[str, ...]] = {
    "hinge_damping_ftlbf_s": ("floating",),
}
# The aircraft's own control law (control.law: aircraft): its engage switch and setpoints,
# by the airframe's property keys (ucav_jsb.sim.airframe.PROPS holds them).
LAW_PROPERTIES: dict[str, str] = {
    "ap_engage": "ap/engage",
    "pitch_cmd_rad": "ap/pitch-cmd-rad",
    "roll_cmd_rad": "ap/roll-cmd-rad",
    "heading_cmd_rad": "ap/heading-cmd-rad",
    "heading_hold": "ap/heading-hold",
    "vt_cmd_fps": "ap/vt-cmd-fps",
}
AXES = ("pitch", "roll", "yaw", "pitch_roll")
HINGE_FLOWS = ("alpha", "beta")


def did_you_mean(word: Any, options: Any, cutoff: float = 0.6) -> str:
    """'; did you mean 'x'?' for the closest option, else '' (for appending to a message)."""
    best = difflib.get_close_matches(str(word), [str(o) for o in options], n=1,
                                     cutoff=cutoff)
    return f"; did you mean {best[0]!r}?" if best else ""


@dataclass(frozen=True)
class SurfaceDecl:
    """One surface as the manifest declares it."""

    name: str
    axis: str
    hinge_flow: str  # "alpha" or "beta"
    properties: Mapping[str, str]  # PROPERTY_KEYS -> JSBSim property name


@dataclass(frozen=True)
class Manifest:
    """An aircraft's declared surfaces (``surfaces`` in column order) and their properties."""

    aircraft_dir: Path
    surfaces: tuple[str, ...]
    decls: Mapping[str, SurfaceDecl]
    actuators_file: Path

    def prop(self, key: str, surface: str) -> str:
        """The JSBSim property ``key`` (a PROPERTY_KEYS name) of ``surface``."""
        return self.decls[surface].properties[key]

    def optional_prop(self, key: str, surface: str) -> str | None:
        """An OPTIONAL_PROPERTY_KEYS property of ``surface``, None when not declared."""
        return self.decls[surface].properties.get(key)

    def props(self, key: str) -> list[str]:
        """The property ``key`` of every surface, in column order."""
        return [self.decls[s].properties[key] for s in self.surfaces]

    def unknown_surface(self, name: Any) -> str:
        """The message for a surface name this aircraft does not declare."""
        return (f"unknown surface {name!r}{did_you_mean(name, self.surfaces)} "
                f"(one of: {', '.join(self.surfaces)})")


def optional_key_note(manifest: Manifest, key: str, surfaces: tuple[str, ...] | list[str]
                      ) -> str:
    """What leaving the optional ``key`` out of ``surfaces`` disables (the check's note and
    the message a scenario asking for such a fault on one of them fails with)."""
    kinds = " and ".join(OPTIONAL_KEY_FAULTS.get(key, ()))
    path = manifest.aircraft_dir / MANIFEST_FILE
    if len(surfaces) == 1:
        what, on = f"surfaces.{surfaces[0]}.properties.{key} is not declared in {path}", \
            surfaces[0]
    else:
        what, on = (f"properties.{key} is not declared for {', '.join(surfaces)} in {path}",
                    "these surfaces")
    return (f"{what}: {kinds} faults on {on} are disabled (it names "
            f"{OPTIONAL_PROPERTY_KEYS[key]})")


def optional_key_notes(manifest: Manifest) -> list[str]:
    """One note per optional key some surface leaves out, naming the faults that disables."""
    notes = []
    for key in OPTIONAL_PROPERTY_KEYS:
        without = [s for s in manifest.surfaces if manifest.optional_prop(key, s) is None]
        if without:
            notes.append(optional_key_note(manifest, key, without))
    return notes


def fault_unavailable(manifest: Manifest, kind: str, surface: str) -> str | None:
    """Why fault ``kind`` cannot be flown on ``surface`` of this aircraft (an optional key it
    needs is not declared), or None."""
    for key, kinds in OPTIONAL_KEY_FAULTS.items():
        if kind in kinds and manifest.optional_prop(key, surface) is None:
            return optional_key_note(manifest, key, [surface])
    return None


def _manifest_problems(aircraft_dir: Path) -> tuple[Manifest | None, list[str]]:
    path = aircraft_dir / MANIFEST_FILE
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        return None, [f"{path}: cannot read the surface manifest ({exc.strerror or exc})"]
    except yaml.YAMLError as exc:
        return None, [f"{path}: not valid YAML ({exc})"]
    if not isinstance(data, Mapping):
        return None, [f"{path}: top level must be a mapping with 'surfaces' and 'actuators'"]
    problems = [f"{path}: {k}: unknown key{did_you_mean(k, ('surfaces', 'actuators'))}"
                for k in data if k not in ("surfaces", "actuators")]
    surfaces = data.get("surfaces")
    decls: dict[str, SurfaceDecl] = {}
    if not isinstance(surfaces, Mapping) or not surfaces:
        problems.append(f"{path}: surfaces: required, a mapping of surface name -> its "
                        "axis, hinge_flow and properties")
        surfaces = {}
    for name, body in surfaces.items():
        where = f"{path}: surfaces.{name}"
        if not isinstance(name, str) or not name.isidentifier():
            problems.append(f"{where}: a surface name must be a word of letters, digits "
                            "and '_' (it names columns)")
            continue
        if not isinstance(body, Mapping):
            problems.append(f"{where}: must be a mapping with axis, hinge_flow, properties")
            continue
        for k in body:
            if k not in ("axis", "hinge_flow", "properties"):
                problems.append(f"{where}.{k}: unknown key"
                                f"{did_you_mean(k, ('axis', 'hinge_flow', 'properties'))}")
        axis, flow = body.get("axis"), body.get("hinge_flow")
        if axis not in AXES:
            problems.append(f"{where}.axis: must be one of {', '.join(AXES)} (got {axis!r})")
        if flow not in HINGE_FLOWS:
            problems.append(f"{where}.hinge_flow: must be one of {', '.join(HINGE_FLOWS)} "
                            f"(got {flow!r})")
        props = body.get("properties")
        if not isinstance(props, Mapping):
            problems.append(f"{where}.properties: required, a mapping of "
                            f"{', '.join(PROPERTY_KEYS)}")
            continue
        known = {**PROPERTY_KEYS, **OPTIONAL_PROPERTY_KEYS}
        for k in props:
            if k not in known:
                problems.append(f"{where}.properties.{k}: unknown key"
                                f"{did_you_mean(k, known)}")
        for k in OPTIONAL_PROPERTY_KEYS:
            v = props.get(k)
            if k in props and (not isinstance(v, str) or not v.strip() or " " in v):
                problems.append(f"{where}.properties.{k}: must be a JSBSim property name "
                                f"(got {v!r})")
        for k in PROPERTY_KEYS:
            v = props.get(k)
            if k not in props:
                problems.append(f"{where}.properties.{k}: required ({PROPERTY_KEYS[k]})")
            elif not isinstance(v, str) or not v.strip() or " " in v:
                problems.append(f"{where}.properties.{k}: must be a JSBSim property name "
                                f"(got {v!r})")
        decls[name] = SurfaceDecl(name, str(axis), str(flow),
                                  {k: str(props[k]) for k in known if k in props})
    act = data.get("actuators", "actuators.yaml")
    if not isinstance(act, str) or not act:
        problems.append(f"{path}: actuators: must be a file name in the aircraft folder")
        act = "actuators.yaml"
    if problems:
        return None, problems
    return Manifest(aircraft_dir, tuple(decls), decls, aircraft_dir / act), []


@lru_cache(maxsize=64)
def _read_manifest_cached(aircraft_dir: str, mtime_ns: int) -> tuple[Manifest | None,
                                                                      tuple[str, ...]]:
    m, problems = _manifest_problems(Path(aircraft_dir))
    return m, tuple(problems)


def manifest_problems(aircraft_dir: str | Path) -> tuple[Manifest | None, list[str]]:
    """The manifest and every problem with it (the manifest is None when there are any)."""
    aircraft_dir = Path(aircraft_dir).resolve()
    try:
        mtime = (aircraft_dir / MANIFEST_FILE).stat().st_mtime_ns
    except OSError:
        mtime = -1
    m, problems = _read_manifest_cached(str(aircraft_dir), mtime)
    return m, list(problems)


def read_manifest(aircraft_dir: str | Path) -> Manifest:
    """The surfaces an aircraft folder declares in its ``surfaces.yaml``.

    Parameters
    ----------
    aircraft_dir
        The aircraft folder holding ``surfaces.yaml``.

    Returns
    -------
    Manifest
        ``surfaces`` in column order, ``decls`` (each surface's axis, hinge flow and JSBSim
        properties), ``actuators_file``.

    Raises
    ------
    AircraftError
        Naming every problem with the file at once.
    """
    m, problems = manifest_problems(aircraft_dir)
    if m is None:
        raise AircraftError("\n".join(problems))
    return m


@dataclass(frozen=True)
class HingeTable:
    """C_h over (deflection, flow angle) in degrees, load convention (positive C_h opposes
    positive deflection), with the reference area and chord that make it a moment."""

    surface: str
    delta_deg: np.ndarray  # rows
    flow_deg: np.ndarray  # columns: alpha, or beta (the manifest's hinge_flow)
    flow_variable: str  # "alpha" or "beta"
    ch: np.ndarray  # shape (len(delta_deg), len(flow_deg))
    area_m2: float
    chord_m: float


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split()]


def _hinge_table(xml_path: Path, funcs: Mapping[str, ET.Element], m: Manifest, s: str
                 ) -> tuple[HingeTable | None, list[str]]:
    ch_name, mom_name = m.prop("hinge_coefficient", s), m.prop("hinge_design_ftlbf", s)
    fch, fmom = funcs.get(ch_name), funcs.get(mom_name)
    problems = []
    if fch is None:
        problems.append(f"{xml_path}: no <function name=\"{ch_name}\"> (surfaces.{s}."
                        f"properties.hinge_coefficient: the C_h table)"
                        f"{did_you_mean(ch_name, funcs, 0.93)}")
    if fmom is None:
        problems.append(f"{xml_path}: no <function name=\"{mom_name}\"> (surfaces.{s}."
                        f"properties.hinge_design_ftlbf: the design area x chord product)"
                        f"{did_you_mean(mom_name, funcs, 0.93)}")
    if problems:
        return None, problems
    table = fch.find("table")
    try:
        ivars = [iv.text.strip() for iv in table.findall("independentVar")]
        rows = [ln for ln in table.find("tableData").text.strip().splitlines() if ln.strip()]
        cols = np.array(_floats(rows[0]))
        data = np.array([_floats(r) for r in rows[1:]])
        if len(ivars) != 2 or data.ndim != 2 or data.shape[1] != len(cols) + 1:
            raise ValueError("not a 2-D table")
    except (AttributeError, ValueError, IndexError):
        return None, [f"{xml_path}: {ch_name} must hold a 2-D <table> over (deflection deg, "
                      "flow angle deg)"]
    flow = "beta" if "beta" in ivars[1] else "alpha"
    product = fmom.find("product")
    try:
        values = [float(v.text) for v in product.findall("value")]
    except (AttributeError, TypeError, ValueError):
        values = []
    if len(values) != 2:
        return None, [f"{xml_path}: {mom_name} must hold a <product> with exactly two "
                      "<value>s (area ft2, chord ft)"]
    return HingeTable(
        surface=s, delta_deg=data[:, 0].copy(), flow_deg=cols, flow_variable=flow,
        ch=data[:, 1:].copy(), area_m2=values[0] * FT_TO_M**2,
        chord_m=values[1] * FT_TO_M), []


def hinge_table_problems(aircraft_dir: Path, manifest: Manifest
                         ) -> tuple[dict[str, HingeTable], list[str]]:
    """Every surface's design hinge table, and every problem reading them."""
    aircraft_dir = Path(aircraft_dir)
    xml_path = aircraft_dir / f"{aircraft_dir.name}.xml"
    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError) as exc:
        return {}, [f"{xml_path}: {exc}"]
    funcs = {f.get("name"): f for f in root.iter("function")}
    tables: dict[str, HingeTable] = {}
    problems: list[str] = []
    for s in manifest.surfaces:
        t, p = _hinge_table(xml_path, funcs, manifest, s)
        problems += p
        if t is not None:
            if t.flow_variable != manifest.decls[s].hinge_flow:
                problems.append(f"{xml_path}: the C_h table of {s} reads {t.flow_variable} "
                                f"but the manifest says hinge_flow: "
                                f"{manifest.decls[s].hinge_flow}")
            tables[s] = t
    return tables, problems


def read_hinge_tables(aircraft_dir: Path, surfaces: tuple[str, ...] | None = None
                      ) -> dict[str, HingeTable]:
    """For each declared surface (or those of ``surfaces``, which must be declared), parse its
    C_h function (``hinge_coefficient``) and its design moment product
    (``hinge_design_ftlbf``: the area and chord factors, in ft2 and ft): the design hinge data,
    without the plant's departures (hinge scale and offset properties) the truth side adds."""
    manifest = _restricted(read_manifest(aircraft_dir), surfaces)
    tables, problems = hinge_table_problems(aircraft_dir, manifest)
    if problems:
        raise AircraftError("\n".join(problems))
    return tables


def _restricted(m: Manifest, surfaces: tuple[str, ...] | None) -> Manifest:
    if surfaces is None:
        return m
    unknown = [s for s in surfaces if s not in m.surfaces]
    if unknown:
        raise AircraftError("; ".join(m.unknown_surface(s) for s in unknown))
    return Manifest(m.aircraft_dir, tuple(surfaces), m.decls, m.actuators_file)


# --- the flight-control path from command to position ----------------------------------------
# Components whose output is their (path) input times a known gain, clipped by their own
# <clipto>: the only ones the travel can be read through.
_PASS_THROUGH = ("summer", "switch", "actuator", "lag_filter", "pure_gain")


def _xml_roots(aircraft_dir: Path) -> list[ET.Element]:
    """The aircraft file and the folder's Systems/*.xml (where <system file=...> are read)."""
    aircraft_dir = Path(aircraft_dir)
    files = [aircraft_dir / f"{aircraft_dir.name}.xml",
             *sorted((aircraft_dir / "Systems").glob("*.xml"))]
    roots = []
    for f in files:
        try:
            roots.append(ET.parse(f).getroot())
        except (OSError, ET.ParseError):
            continue
    return roots


def component_property(el: ET.Element) -> str:
    """The property an FCS component writes: its name as a path, or ``fcs/`` + the name in
    lower case with spaces as '-' (JSBSim's FGFCSComponent and mkPropertyName)."""
    name = (el.get("name") or "").strip()
    if "/" in name:
        return name
    return "fcs/" + "".join("-" if c.isspace() else c.lower() for c in name)


def fcs_components(aircraft_dir: Path) -> dict[str, ET.Element]:
    """Every flight-control component, by each property it writes (its own, its <output>s)."""
    out: dict[str, ET.Element] = {}
    for root in _xml_roots(aircraft_dir):
        for channel in root.iter("channel"):
            for el in channel:
                if not isinstance(el.tag, str) or el.tag in ("property", "description"):
                    continue
                out[component_property(el)] = el
                for o in el.findall("output"):
                    if o.text and o.text.strip():
                        out[o.text.strip()] = el
    return out


def _component_inputs(el: ET.Element) -> list[tuple[str, float]]:
    """(property, sign) of each signal a component reads: <input>s ('-' negates), a switch's
    <default value> and <test value>s that name properties."""
    out = []
    for i in el.findall("input"):
        t = (i.text or "").strip()
        if t:
            out.append((t.lstrip("-").strip(), -1.0 if t.startswith("-") else 1.0))
    for tag in ("default", "test"):
        for c in el.findall(tag):
            v = (c.get("value") or "").strip()
            try:
                float(v)
            except ValueError:
                if v:
                    out.append((v.lstrip("-"), -1.0 if v.startswith("-") else 1.0))
    return out


def _path_to(comps: Mapping[str, ET.Element], start: str, goal: str
             ) -> list[tuple[str, float]] | None:
    """The chain of properties from ``goal`` to ``start`` through components, each with the
    sign of the input it enters by ([(goal, 1), ..., (start, sign)]), or None."""
    seen: set[str] = set()

    def walk(prop: str) -> list[tuple[str, float]] | None:
        if prop == goal:
            return [(goal, 1.0)]
        el = comps.get(prop)
        if el is None or prop in seen:
            return None
        seen.add(prop)
        for q, sign in _component_inputs(el):
            chain = walk(q)
            if chain is not None:
                return [*chain, (prop, sign)]
        return None

    return walk(start)


def _clip(el: ET.Element) -> tuple[float, float] | None | str:
    """A component's <clipto> (min, max); None without one; a message when not numbers."""
    c = el.find("clipto")
    if c is None:
        return None
    try:
        return float(c.find("min").text), float(c.find("max").text)
    except (AttributeError, TypeError, ValueError):
        return "its <clipto> min and max must be numbers"


def _gain(el: ET.Element) -> float | None:
    g = el.find("gain")
    if g is None:
        return 1.0
    try:
        return float(g.text)
    except (TypeError, ValueError):
        return None


def travel_problems(aircraft_dir: Path, manifest: Manifest
                    ) -> tuple[dict[str, tuple[float, float]], list[str]]:
    """Each surface's travel (lowest, highest position, rad): every <clipto> on the path the
    flight control takes from its ``command_rad`` (that component's own clip included) to its
    ``position_rad``, through the gains and signs between; and every problem reading it."""
    ranges, problems = travel_by_surface(aircraft_dir, manifest)
    return ranges, list(problems.values())


def travel_by_surface(aircraft_dir: Path, manifest: Manifest
                      ) -> tuple[dict[str, tuple[float, float]], dict[str, str]]:
    """``travel_problems`` with the problems keyed by surface."""
    aircraft_dir = Path(aircraft_dir)
    xml = aircraft_dir / f"{aircraft_dir.name}.xml"
    comps = fcs_components(aircraft_dir)
    out: dict[str, tuple[float, float]] = {}
    problems: dict[str, str] = {}
    for s in manifest.surfaces:
        cmd, pos = manifest.prop("command_rad", s), manifest.prop("position_rad", s)
        where = f"{xml}: {s}"
        chain = _path_to(comps, pos, cmd)
        if chain is None:
            problems[s] = (f"{where}: no chain of flight-control components leads from its "
                          f"command {cmd!r} (command_rad) to its position {pos!r} "
                          "(position_rad): the position must be the command while "
                          "actuators/external is 0")
            continue
        lo, hi = -math.inf, math.inf
        bad = None
        for k, (prop, sign) in enumerate(chain):
            el = comps.get(prop)
            if el is None:  # the command is a plain property: nothing clips it here
                continue
            if k > 0:
                g = _gain(el) if el.tag == "pure_gain" else 1.0
                if el.tag not in _PASS_THROUGH or g is None:
                    bad = (f"{where}: the path from {cmd!r} to {pos!r} runs through "
                           f"<{el.tag} name=\"{el.get('name')}\">, whose output the check "
                           "cannot relate to its input (keep only summers, switches, "
                           "actuators, lag filters and numeric gains between them)")
                    break
                a, b = lo * g * sign, hi * g * sign
                lo, hi = min(a, b), max(a, b)
            c = _clip(el)
            if isinstance(c, str):
                bad = f"{where}: <{el.tag} name=\"{el.get('name')}\">: {c}"
                break
            if c is not None:
                lo, hi = max(lo, c[0]), min(hi, c[1])
        if bad:
            problems[s] = bad
        elif not (math.isfinite(lo) and math.isfinite(hi)):
            sides = "either side" if lo == -hi else "one side"
            problems[s] = (f"{where}: no <clipto> bounds the path from its command {cmd!r} "
                          f"to its position {pos!r} on {sides}: the law could command it "
                          "past its travel")
        elif lo >= hi:
            problems[s] = (f"{where}: the clips on the path from {cmd!r} to {pos!r} leave "
                          f"no travel ({math.degrees(lo):g} to {math.degrees(hi):g} deg)")
        else:
            out[s] = (lo, hi)
    return out, problems


def read_travel_ranges_rad(aircraft_dir: Path, surfaces: tuple[str, ...] | None = None
                           ) -> dict[str, tuple[float, float]]:
    """Each surface's travel as (lowest, highest) position [rad], from the clips on its path
    from command to position (``travel_problems``)."""
    aircraft_dir = Path(aircraft_dir)
    m = _restricted(read_manifest(aircraft_dir), surfaces)
    ranges, problems = travel_problems(aircraft_dir, m)
    if problems:
        raise AircraftError("\n".join(problems))
    return ranges


def read_travel_limits_rad(aircraft_dir: Path, surfaces: tuple[str, ...] | None = None
                           ) -> dict[str, float]:
    """Each surface's travel each side of neutral [rad]: the larger side of its clipped range
    (``read_travel_ranges_rad``), every declared surface or those of ``surfaces``."""
    return {s: max(-lo, hi)
            for s, (lo, hi) in read_travel_ranges_rad(aircraft_dir, surfaces).items()}
