#!/usr/bin/env python3
"""Bring one of JSBSim's own aircraft into an aircraft folder of this project, as far as a
script can, then run ``check-aircraft`` on it and print what is left to do.

    python scripts/import_jsbsim_aircraft.py A4                # into aircraft/A4
    python scripts/import_jsbsim_aircraft.py A4 --out /tmp/ac  # into /tmp/ac/A4

What it does, on a copy of ``<jsbsim root>/aircraft/NAME`` (the shipped files are not
touched):

1. copies the engines and thrusters the model names (``<engine file>``, ``<thruster file>``)
   from JSBSim's shared ``engine/`` folder into the folder's ``Engines/``, and its
   ``<system file>``s from ``systems/`` into ``Systems/``, where this project reads them;
2. finds the surfaces: flight-control outputs ``fcs/<stem>-pos-rad`` the aerodynamics reads,
   whose stem names a pitch, roll or yaw surface (elevator, stabilator, aileron, rudder,
   elevon); each becomes surface ``<stem>`` with ``-`` as ``_``;
3. wires each one to the contract: the component that wrote the position now writes the
   command ``fcs/<stem>-cmd-rad``, clipped at its range; a switch in a channel of its own
   writes the position, the command while ``actuators/external`` is 0 and the Python servo's
   ``actuators/<stem>-pos-rad`` when 1; the inputs Python writes are declared (the servo
   positions, ``damage/<stem>-effectiveness``, the plant's hinge scale and offset);
4. writes hinge-moment stubs into the aerodynamics, marked STUB: a C_h table of zeros over
   the travel and the flow angle, and a design moment whose area and chord are 0 — for the
   user to fill;
5. writes the manifest skeleton ``surfaces.yaml`` naming all that;
6. runs the check and prints its problems, the aerodynamic functions that read each
   surface's position (each must be multiplied by its effectiveness) and the steps left.

The actuators file (sized by ``scripts/size_actuators.py`` once the hinge tables hold numbers)
is not written here. No control law is needed: ``control: {law: generic}`` flies the aircraft
with one designed from its own trim and linearisation (an ``ap/*`` law of its own is optional,
for ``control.law: aircraft``).
Exit 0 when the import ran (the check is expected to report what is left), 2 on bad input.
"""

from __future__ import annotations

import argparse
import difflib
import math
import re
import shutil
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ucav_jsb.aircraft import aircraft_root, fcs_components  # noqa: E402

SCRIPT = "scripts/import_jsbsim_aircraft.py"
# The stem words that make a flight-control output a control surface of this project, and
# the axis they act on (elevon before elevator: both start "elev").
AXIS_WORDS = (("elevon", "pitch_roll"), ("elevator", "pitch"), ("stabilator", "pitch"),
              ("aileron", "roll"), ("rudder", "yaw"))
STUB_STEP_DEG = 5.0
STUB_FLOW_DEG = {"alpha": (-10.0, 0.0, 10.0, 20.0, 30.0), "beta": (-20.0, -10.0, 0.0, 10.0,
                                                                  20.0)}
DEG_PER_RAD = 180.0 / math.pi


@dataclass
class Surface:
    name: str
    stem: str
    axis: str
    position: str  # the aircraft's own position property, now the switch's
    source: ET.Element  # the component that wrote it
    clip_rad: tuple[float, float] | None

    @property
    def hinge_flow(self) -> str:
        return "beta" if self.axis == "yaw" else "alpha"

    def prop(self, kind: str) -> str:
        return {
            "command_rad": f"fcs/{self.stem}-cmd-rad",
            "position_rad": self.position,
            "actuator_position_rad": f"actuators/{self.stem}-pos-rad",
            "effectiveness": f"damage/{self.stem}-effectiveness",
            "hinge_ftlbf": f"aero/hinge/{self.stem}-ftlbf",
            "hinge_coefficient": f"aero/hinge/{self.stem}-ch",
            "hinge_design_ftlbf": f"aero/hinge/{self.stem}-aero-ftlbf",
            "hinge_scale": f"plant/{self.stem}-hinge-scale",
            "hinge_offset_ftlbf": f"plant/{self.stem}-hinge-offset-ftlbf",
            "position_deg": f"aero/hinge/{self.stem}-pos-deg",
        }[kind]


class ImportError_(Exception):
    """Bad input: said in one line, exit 2."""


def jsbsim_root() -> Path:
    import jsbsim

    return Path(jsbsim.get_default_root_dir())


def _number(el: ET.Element | None) -> float | None:
    try:
        return float(el.text)  # type: ignore[union-attr]
    except (AttributeError, TypeError, ValueError):
        return None


def _clip_of(el: ET.Element) -> tuple[float, float] | None:
    """The command's range: the component's <clipto>, else an aerosurface_scale's <range>."""
    for tag in ("clipto", "range"):
        c = el.find(tag)
        if c is not None:
            lo, hi = _number(c.find("min")), _number(c.find("max"))
            if lo is not None and hi is not None:
                return lo, hi
    return None


def find_surfaces(xml: Path) -> tuple[list[Surface], list[str]]:
    """The surfaces (see the module's step 2), and a line for each position left out."""
    root = ET.parse(xml).getroot()
    aero = root.find("aerodynamics")
    reads = set() if aero is None else {
        el.text.strip() for el in aero.iter() if el.tag in ("property", "independentVar")
        and el.text}
    comps = fcs_components(xml.parent)
    surfaces, skipped = [], []
    for prop, el in comps.items():
        m = re.fullmatch(r"fcs/([A-Za-z0-9_-]+)-pos-rad", prop)
        if not m:
            continue
        stem = m.group(1)
        axis = next((a for w, a in AXIS_WORDS if w in stem.lower()), None)
        if prop not in reads:
            skipped.append(f"{prop}: written by the flight control but not read by the "
                           "aerodynamics, so not a surface here")
        elif axis is None:
            skipped.append(f"{prop}: read by the aerodynamics, but its name says no pitch, "
                           "roll or yaw surface (add it to surfaces.yaml by hand if it is one)")
        else:
            surfaces.append(Surface(stem.replace("-", "_"), stem, axis, prop, el,
                                    _clip_of(el)))
    return surfaces, skipped


def copy_files(src_xml: Path, dst: Path, root: Path) -> list[str]:
    """Engines, thrusters and systems the model names, into dst's Engines/ and Systems/."""
    lines = []
    tree = ET.parse(src_xml).getroot()
    wanted = {(el.get("file"), el.tag) for el in tree.iter()
              if el.get("file") and el.tag in ("engine", "thruster", "system")}
    for name, tag in sorted(wanted):
        folder, shared = (("Systems", "systems") if tag == "system" else ("Engines", "engine"))
        target = dst / folder / f"{name}.xml"
        if target.is_file():
            continue
        source = root / shared / f"{name}.xml"
        if not source.is_file():
            lines.append(f"{tag} {name}: not found in {root / shared}; put {name}.xml into "
                         f"{dst / folder}/ by hand")
            continue
        target.parent.mkdir(exist_ok=True)
        shutil.copy2(source, target)
        lines.append(f"copied {tag} {source} -> {target}")
    return lines


def _declarations(surfaces: list[Surface]) -> str:
    out = ["", "  <!-- ucav-jsb: the inputs Python writes (declared by " + SCRIPT + ") -->",
           '  <property value="0">actuators/external</property>']
    for s in surfaces:
        out += [f'  <property value="0.0">{s.prop("actuator_position_rad")}</property>',
                f'  <property value="1.0">{s.prop("effectiveness")}</property>',
                f'  <property value="1.0">{s.prop("hinge_scale")}</property>',
                f'  <property value="0.0">{s.prop("hinge_offset_ftlbf")}</property>']
    return "\n".join(out) + "\n"


def _position_channel(surfaces: list[Surface]) -> str:
    out = ['  <channel name="ucav-jsb positions">',
           "   <!-- the position the aerodynamics reads: the aircraft's own command while",
           "        actuators/external is 0 (JSBSim's trim), the Python servo's when 1 -->"]
    for s in surfaces:
        out += [f'   <switch name="{s.position}">',
                f'      <default value="{s.prop("command_rad")}"/>',
                f'      <test value="{s.prop("actuator_position_rad")}"> actuators/external '
                "GE 0.5 </test>",
                "   </switch>"]
    return "\n".join(out + ["  </channel>", ""])


def _stub_rows_deg(s: Surface) -> list[float]:
    """Rows over either stop of the servo, which travels the clip's wider side both ways."""
    lo, hi = s.clip_rad or (-math.radians(30.0), math.radians(30.0))
    b = math.ceil(math.degrees(max(-lo, hi)) / STUB_STEP_DEG) * STUB_STEP_DEG
    n = int(round(2 * b / STUB_STEP_DEG))
    return [-b + STUB_STEP_DEG * i for i in range(n + 1)]


def _hinge_stub(s: Surface) -> str:
    flows = STUB_FLOW_DEG[s.hinge_flow]
    rows = _stub_rows_deg(s)
    table = ["            " + "".join(f"{c:9g}" for c in flows)]
    table += [f"    {r:8g}" + "".join(f"{0.0:9g}" for _ in flows) for r in rows]
    flow_prop = f"aero/{s.hinge_flow}-deg"
    return f"""
    <!-- STUB to fill: the hinge model of {s.name}, written by {SCRIPT}.
         C_h in the load convention (positive C_h opposes positive deflection), rows the
         deflection in degrees over the servo's travel, columns {flow_prop}; then the
         area [ft2] and chord [ft] of its design moment. The check fails while the table
         is zero or the area or chord 0. -->
    <function name="{s.prop('position_deg')}">
      <description>position of {s.name} in degrees: the C_h table's rows</description>
      <product> <property>{s.position}</property> <value>{DEG_PER_RAD!r}</value> </product>
    </function>
    <function name="{s.prop('hinge_coefficient')}">
      <description>STUB: hinge-moment coefficient of {s.name}, to fill</description>
      <table>
        <independentVar lookup="row">{s.prop('position_deg')}</independentVar>
        <independentVar lookup="column">{flow_prop}</independentVar>
        <tableData>
{chr(10).join(table)}
        </tableData>
      </table>
    </function>
    <function name="{s.prop('hinge_design_ftlbf')}">
      <description>STUB: qbar x area [ft2] x chord [ft] x C_h x effectiveness x the plant's
        hinge scale (ft*lbf); the two values to fill</description>
      <product>
        <property>aero/qbar-psf</property>
        <value>0.0</value>
        <value>0.0</value>
        <property>{s.prop('hinge_coefficient')}</property>
        <property>{s.prop('effectiveness')}</property>
        <property>{s.prop('hinge_scale')}</property>
      </product>
    </function>
    <function name="{s.prop('hinge_ftlbf')}">
      <description>hinge moment of {s.name} the servo carries: aerodynamic + the plant's
        offset (ft*lbf)</description>
      <sum>
        <property>{s.prop('hinge_design_ftlbf')}</property>
        <property>{s.prop('hinge_offset_ftlbf')}</property>
      </sum>
    </function>
"""


def _rewire_command(text: str, s: Surface) -> str:
    """The component that wrote the position now writes the command, clipped at its range."""
    cmd = s.prop("command_rad")
    clip = ""
    if s.source.find("clipto") is None and s.clip_rad is not None:
        clip = (f"\n      <clipto> <min>{s.clip_rad[0]:g}</min> <max>{s.clip_rad[1]:g}</max> "
                "</clipto>")
    out_re = re.compile(r"<output>\s*" + re.escape(s.position) + r"\s*</output>")
    if out_re.search(text):
        return out_re.sub(lambda _: f"<output>{cmd}</output>" + clip, text, count=1)
    # the position is the component's own name: rename it (its clip, if any, stays)
    name = s.source.get("name", "")
    return text.replace(f'name="{name}"', f'name="{cmd}"', 1)


def rewrite_model(xml: Path, surfaces: list[Surface]) -> None:
    text = xml.read_text()
    for s in surfaces:
        text = _rewire_command(text, s)
    fc = re.search(r"<flight_control[^>]*>", text)
    aero = re.search(r"<aerodynamics[^>]*>", text)
    if fc is None or aero is None:
        raise ImportError_(f"{xml}: no <flight_control> or <aerodynamics> to wire into")
    text = text[:fc.end()] + _declarations(surfaces) + text[fc.end():]
    end_fc = text.index("</flight_control>")
    text = text[:end_fc] + _position_channel(surfaces) + "\n " + text[end_fc:]
    aero = re.search(r"<aerodynamics[^>]*>", text)
    text = (text[:aero.end()] + "".join(_hinge_stub(s) for s in surfaces)  # type: ignore
            + text[aero.end():])  # type: ignore[union-attr]
    xml.write_text(text)


def write_manifest(dst: Path, name: str, surfaces: list[Surface]) -> Path:
    keys = ("command_rad", "position_rad", "actuator_position_rad", "effectiveness",
            "hinge_ftlbf", "hinge_coefficient", "hinge_design_ftlbf", "hinge_scale",
            "hinge_offset_ftlbf")
    lines = [f"# SKELETON written by {SCRIPT} from JSBSim's {name}: the surfaces it found",
             "# (flight-control positions the aerodynamics reads) and the properties it wired.",
             "# Check the axes, rename surfaces at will (the names are columns), and add",
             "# hinge_damping_ftlbf_s per surface to fly floating faults.",
             "surfaces:"]
    for s in surfaces:
        lines += [f"  {s.name}:", f"    axis: {s.axis}", f"    hinge_flow: {s.hinge_flow}",
                  "    properties:"]
        lines += [f"      {k}: {s.prop(k)}" for k in keys]
    lines += ["# not written by the import: size the servos with scripts/size_actuators.py once",
              "# the hinge tables hold numbers",
              "actuators: actuators.yaml"]
    path = dst / "surfaces.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def position_readers(xml: Path, surfaces: list[Surface]) -> dict[str, list[str]]:
    """The aerodynamic functions (not the hinge stubs) that read each surface's position."""
    aero = ET.parse(xml).getroot().find("aerodynamics")
    out: dict[str, list[str]] = {s.name: [] for s in surfaces}
    for f in aero.iter("function"):  # type: ignore[union-attr]
        fname = f.get("name", "")
        if fname.startswith("aero/hinge/"):
            continue
        texts = {el.text.strip() for el in f.iter() if el.text
                 and el.tag in ("property", "independentVar")}
        for s in surfaces:
            if s.position in texts or f"fcs/mag-{s.stem}-pos-rad" in texts:
                out[s.name].append(fname)
    return out


def import_aircraft(name: str, out_dir: Path, force: bool = False
                    ) -> tuple[list[str], list[Surface]]:
    """Import JSBSim's aircraft ``name`` into ``out_dir/name``: the lines to print and the
    surfaces found."""
    root = jsbsim_root()
    src = root / "aircraft" / name
    if not (src / f"{name}.xml").is_file():
        shipped = sorted(p.name for p in (root / "aircraft").iterdir()
                         if (p / f"{p.name}.xml").is_file())
        best = difflib.get_close_matches(name, shipped, n=1)
        raise ImportError_(f"JSBSim ships no aircraft {name!r} in {root / 'aircraft'}"
                           + (f"; did you mean {best[0]!r}?" if best else ""))
    dst = out_dir / name
    if dst.exists():
        if not force:
            raise ImportError_(f"{dst} exists (--force replaces it)")
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    lines = [f"copied {src} -> {dst}"]
    lines += copy_files(dst / f"{name}.xml", dst, root)
    surfaces, skipped = find_surfaces(dst / f"{name}.xml")
    if not surfaces:
        raise ImportError_(f"{src / f'{name}.xml'}: no flight-control output fcs/<surface>"
                           "-pos-rad the aerodynamics reads names a pitch, roll or yaw surface")
    lines += [f"surface {s.name} ({s.axis}): {s.position} is now the position switch, the "
              f"aircraft's own command {s.prop('command_rad')}"
              + (f" clipped at {math.degrees(s.clip_rad[0]):.2f} to "
                 f"{math.degrees(s.clip_rad[1]):.2f} deg" if s.clip_rad else " (no clip found)")
              for s in surfaces]
    lines += [f"skipped {ln}" for ln in skipped]
    rewrite_model(dst / f"{name}.xml", surfaces)
    lines.append(f"wrote {write_manifest(dst, name, surfaces)} (a skeleton) and the STUB hinge "
                 f"models in {dst / f'{name}.xml'}")
    return lines, surfaces


def report_check(dst: Path, surfaces: list[Surface]) -> list[str]:
    """The check's notes and problems on the imported folder, then the steps left."""
    from ucav_jsb.sim.check import check_aircraft

    report = check_aircraft(dst)
    lines = ["", f"check-aircraft {dst}:"]
    lines += [f"  note: {n}" for n in report.notes]
    lines += [f"  {p}" for p in report.problems]
    n = len(report.problems)
    lines.append(f"  {n} problem{'s' if n != 1 else ''}" if n else "  ok")
    readers = position_readers(dst / f"{dst.name}.xml", surfaces)
    lines += ["", "left to do (docs/aircraft-import.md walks through each):",
              "  1. fill the STUB hinge models: each C_h table, and the area and chord <value>s "
              "of its design moment"]
    for s in surfaces:
        if readers[s.name]:
            lines.append(f"  2. multiply each aerodynamic function of {s.name} by "
                         f"{s.prop('effectiveness')}: {', '.join(readers[s.name])}")
    lines += ["  3. the control law: none to write when the aircraft is flown with control: "
              "{law: generic} (designed from its trim and linearisation); to fly its own "
              "instead (control.law aircraft), the ap/* properties of the contract, its "
              "demands feeding the commands (the ucav's autopilot channel is an example)",
              f"  4. size the servos: python scripts/size_actuators.py --aircraft {dst}",
              f"  5. ucav-jsb check-aircraft {dst}, until it says ok"]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("name", metavar="NAME", help="a JSBSim-shipped aircraft (e.g. A4)")
    ap.add_argument("--out", type=Path, default=None,
                    help="folder to create NAME/ in (default: this project's aircraft/)")
    ap.add_argument("--force", action="store_true", help="replace an existing OUT/NAME")
    args = ap.parse_args(argv)
    out_dir = (args.out or aircraft_root()).expanduser().resolve()
    try:
        lines, surfaces = import_aircraft(args.name, out_dir, args.force)
    except ImportError_ as exc:
        print(f"import_jsbsim_aircraft: {exc}", file=sys.stderr)
        return 2
    print("\n".join(lines + report_check(out_dir / args.name, surfaces)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
