#!/usr/bin/env python3
"""Write aircraft/A4: JSBSim's A-4 Skyhawk brought in by ``scripts/import_jsbsim_aircraft.py``,
its hinge stubs filled by a stated assumption, every aerodynamic term of a surface multiplied
by its effectiveness, and its servos sized by ``scripts/size_actuators.py``. It carries no
control law of its own: it is flown with ``control: {law: generic}``.

    python scripts/derive_a4.py          # (re)write aircraft/A4
    python scripts/derive_a4.py --check  # exit 1 if aircraft/A4 differs from what it writes

The hinge model is an assumption, not A-4 data (none is public):

- C_h slopes, load convention, per radian of deflection and of flow angle: the ucav's
  (aircraft/ucav/README.md, "Control surfaces") for the same kind of surface, linear;
- areas and chords from the A-4's own <metrics> with the control-surface fractions of
  Raymer, *Aircraft Design: A Conceptual Approach*, 6th ed., sec. 6.5 and Fig. 6.3:
  elevator and rudder 30 % of their tail's area and of its mean chord (typical 25-50 %),
  the tail's mean chord sqrt(S / AR) with the fighter aspect ratios of Raymer's Table 4.3
  (horizontal 3-4, here 3.5; vertical 0.6-1.4, here 1.2); the aileron over 40 % of the
  semispan (50-90 % span) at 25 % of the mean wing chord.

JSBSim's aircraft files are under the GNU LGPL 2.1 (``LICENSE.txt`` of the jsbsim package),
which allows a modified copy to be redistributed with the licence and a notice of the
changes: the script copies the licence beside the model and writes the notice into its
header.
"""

from __future__ import annotations

import argparse
import filecmp
import math
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

import import_jsbsim_aircraft as imp  # noqa: E402

NAME = "A4"
# per radian (load convention), the ucav's slopes by kind of surface (aircraft/ucav/README.md)
CH_SLOPES_PER_RAD = {"pitch": (0.30, 0.06), "roll": (0.35, 0.05), "yaw": (0.32, -0.05)}
SURFACE_SHARE = 0.30  # of the tail's area and mean chord (Raymer sec. 6.5: 25-50 %)
TAIL_ASPECT_RATIO = {"pitch": 3.5, "yaw": 1.2}  # Raymer Table 4.3, fighters
AILERON_SPAN_SHARE = 0.40  # of the semispan, 50-90 % span (Raymer Fig. 6.3)
AILERON_CHORD_SHARE = 0.25

NOTICE = """<!--
  ucav-jsb: a modified copy of JSBSim's aircraft/A4/A4.xml (jsbsim {version}), distributed
  under the GNU Lesser General Public License 2.1 as JSBSim is (LICENSE-JSBSim.txt beside
  this file). Changed by scripts/derive_a4.py: the surfaces' positions are switched to
  ucav-jsb's servos, every aerodynamic term of a surface is multiplied by its
  damage/<surface>-effectiveness, and hinge-moment functions are added (an assumption stated
  in README.md, not A-4 data). The aircraft's own flight control is otherwise unchanged.
-->
"""


def metrics(xml: Path) -> dict[str, float]:
    m = ET.parse(xml).getroot().find("metrics")
    return {tag: float(m.find(tag).text) for tag in  # type: ignore[union-attr]
            ("wingarea", "wingspan", "chord", "htailarea", "vtailarea")}


def area_chord_ft(axis: str, geo: dict[str, float]) -> tuple[float, float]:
    if axis == "roll":
        span = AILERON_SPAN_SHARE * geo["wingspan"] / 2.0
        chord = AILERON_CHORD_SHARE * geo["chord"]
        return span * chord, chord
    tail = geo["htailarea" if axis == "pitch" else "vtailarea"]
    return SURFACE_SHARE * tail, SURFACE_SHARE * math.sqrt(tail / TAIL_ASPECT_RATIO[axis])


def fill(d: Path, surfaces: list) -> None:
    xml = d / f"{NAME}.xml"
    text = xml.read_text()
    geo = metrics(xml)
    for s in surfaces:
        ch_d, ch_f = CH_SLOPES_PER_RAD[s.axis]
        i = text.index(f'<function name="{s.prop("hinge_coefficient")}">')
        a = text.index("<tableData>", i) + len("<tableData>")
        b = text.index("</tableData>", a)
        rows = [ln.split() for ln in text[a:b].strip().splitlines()]
        cols = [float(c) for c in rows[0]]
        body = ["            " + "".join(f"{c:9g}" for c in cols)]
        body += [f"    {float(r[0]):8g}" + "".join(
            f"{ch_d * math.radians(float(r[0])) + ch_f * math.radians(c):9.5f}" for c in cols)
            for r in rows[1:]]
        text = text[:a] + "\n" + "\n".join(body) + "\n        " + text[b:]
        j = text.index(f'<function name="{s.prop("hinge_design_ftlbf")}">')
        stub = "<value>0.0</value>\n        <value>0.0</value>"
        k = text.index(stub, j)
        area, chord = area_chord_ft(s.axis, geo)
        text = (text[:k] + f"<value>{area:.3f}</value>\n        <value>{chord:.3f}</value>"
                + text[k + len(stub):])
    xml.write_text(text)
    readers = imp.position_readers(xml, surfaces)
    for s in surfaces:
        for f in readers[s.name]:
            i = text.index(f'<function name="{f}">')
            p = text.index("<product>", i) + len("<product>")
            text = text[:p] + f"<property>{s.prop('effectiveness')}</property>" + text[p:]
    import jsbsim

    head = re.search(r"<fdm_config[^>]*>", text)
    text = (text[:head.end()] + "\n" + NOTICE.format(version=jsbsim.__version__)  # type: ignore
            + text[head.end():])  # type: ignore[union-attr]
    xml.write_text(text)
    shutil.copy2(imp.jsbsim_root() / "LICENSE.txt", d / "LICENSE-JSBSim.txt")


def readme(d: Path, surfaces: list) -> None:
    geo = metrics(d / f"{NAME}.xml")
    rows = []
    for s in surfaces:
        area, chord = area_chord_ft(s.axis, geo)
        ch_d, ch_f = CH_SLOPES_PER_RAD[s.axis]
        rows.append(f"| {s.name} | {s.axis} | {area:.2f} ft² | {chord:.2f} ft | "
                    f"{ch_d:.2f} /rad | {ch_f:+.2f} /rad ({s.hinge_flow}) |")
    doc = (__doc__ or "").split("\n\n")
    text = "\n".join([
        "# A-4 Skyhawk (JSBSim's, with an assumed hinge model)", "",
        "GENERATED by scripts/derive_a4.py -- edit that script, not this folder.", "",
        "JSBSim's own A-4 (Aeromatic model, `aircraft/A4` of the jsbsim package), imported by "
        "`scripts/import_jsbsim_aircraft.py A4`. Its aerodynamics, mass and engine (J52) are "
        "JSBSim's; it has no `ap/*` law and is flown with `control: {law: generic}`. Licence: "
        "GNU LGPL 2.1, as JSBSim (LICENSE-JSBSim.txt); the changes are listed in the header "
        "of A4.xml.", "",
        "## The hinge model (an assumption)", "",
        doc[2].strip(), "",
        "| surface | axis | area | chord | ∂C_h/∂δ | ∂C_h/∂(flow) |",
        "| --- | --- | --- | --- | --- | --- |", *rows, "",
        "The A-4's aerodynamics reads the left aileron only (its right aileron has no effect "
        "of its own), so the roll axis has one surface. No hinge damping is declared: "
        "floating faults are refused on this aircraft.", ""])
    (d / "README.md").write_text(text)


def derive(out_root: Path) -> Path:
    lines, surfaces = imp.import_aircraft(NAME, out_root, force=True)
    d = out_root / NAME
    fill(d, surfaces)
    readme(d, surfaces)
    res = subprocess.run([sys.executable, str(REPO / "scripts" / "size_actuators.py"),
                          "--aircraft", str(d)], capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise SystemExit(f"size_actuators failed: {res.stderr.strip()}")
    for p in d.rglob("__pycache__"):
        shutil.rmtree(p)
    return d


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="exit 1 if aircraft/A4 differs from what the script writes")
    args = ap.parse_args(argv)
    target = REPO / "aircraft"
    if not args.check:
        d = derive(target)
        print(f"wrote {d}")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        d = derive(Path(tmp))
        cmp = filecmp.dircmp(d, target / NAME)
        diff = cmp.diff_files + cmp.left_only + cmp.right_only
        if diff:
            print(f"aircraft/{NAME} is out of date: {diff}")
            return 1
    print(f"aircraft/{NAME} is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
