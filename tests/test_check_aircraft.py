"""Bring your own aircraft: the manifest decides the surfaces, and ``check-aircraft`` names
every problem of a broken aircraft folder at once."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from ucav_surfaces import SURFACES, UCAV_DIR

import ucav_jsb
from ucav_jsb.aircraft import AircraftError, read_manifest
from ucav_jsb.cli import main
from ucav_jsb.sim.airframe import Airframe


def _copy(tmp_path: Path, name: str = "ucav") -> Path:
    dst = tmp_path / name
    shutil.copytree(UCAV_DIR, dst, ignore=shutil.ignore_patterns("*.md"))
    if name != "ucav":
        (dst / "ucav.xml").rename(dst / f"{name}.xml")
    return dst


def _break(d: Path) -> None:
    """The three kinds of damage the brief names, plus a misspelt property inside the XML:
    the rudder's hinge-moment property misspelt in the manifest, aileron_right's C_h table
    removed, elevator_right's actuator entry removed, aero/qbar-psf misspelt where Cm reads
    it."""
    man = d / "surfaces.yaml"
    man.write_text(man.read_text().replace("hinge_ftlbf: aero/hinge/rudder-ftlbf",
                                           "hinge_ftlbf: aero/hinge/ruder-ftlbf"))
    xml = d / "ucav.xml"
    text = xml.read_text()
    i = text.index('<function name="aero/hinge/aileron_right-ch">')
    j = text.index("</function>", i) + len("</function>")
    text = text[:i] + text[j:]
    k = text.index('name="aero/coefficient/Cm_basic"')
    m = text.index("aero/qbar-psf", k)
    xml.write_text(text[:m] + "aero/qbar-pfs" + text[m + len("aero/qbar-psf"):])
    act = d / "actuators.yaml"
    a = act.read_text()
    act.write_text(a[:a.index("  elevator_right:")] + a[a.index("  aileron_left:"):])


def test_shipped_ucav_is_flyable_and_its_trim_is_jsbsims() -> None:
    res = CliRunner().invoke(main, ["check-aircraft", str(UCAV_DIR)])
    assert res.exit_code == 0, res.output
    assert "ok, 5 surfaces" in res.output
    report = ucav_jsb.check_aircraft(UCAV_DIR, 3000.0, 180.0)
    assert report.ok and report.problems == []
    # the child's trim is JSBSim's own: the same trim flown in this process
    tr = Airframe(UCAV_DIR).trim(3000.0, 180.0)
    assert report.trim == tr.as_dict()
    # level flight: flight-path angle theta - alpha = 0, symmetric elevators, no aileron
    assert report.trim["theta_deg"] == pytest.approx(report.trim["alpha_deg"], abs=1e-6)
    assert report.trim["elevator_left_deg"] == report.trim["elevator_right_deg"]
    assert report.trim["aileron_left_deg"] == pytest.approx(0.0, abs=1e-9)


def test_broken_copy_gives_every_problem_at_once(tmp_path: Path) -> None:
    d = _copy(tmp_path)
    _break(d)
    res = CliRunner().invoke(main, ["check-aircraft", str(d)])
    assert res.exit_code == 2
    assert res.exception is None or isinstance(res.exception, SystemExit)
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert lines[-1].endswith("4 problems")
    out = "\n".join(lines)
    assert "surfaces.elevator_right: required" in out  # the actuator entry
    assert 'no <function name="aero/hinge/aileron_right-ch">' in out  # the hinge table
    assert ("'aero/hinge/ruder-ftlbf' (surfaces.rudder.properties.hinge_ftlbf) does not "
            "exist in the model; did you mean 'aero/hinge/rudder-ftlbf'?") in out
    assert "'aero/qbar-pfs' (read in ucav.xml) does not exist in the model; did you mean " \
           "'aero/qbar-psf'?" in out
    assert "aborted" not in out  # the child's findings came back whole
    # and the library call says the same, without a trim
    report = ucav_jsb.check_aircraft(d)
    assert len(report.problems) == 4 and report.trim is None and not report.ok


def test_manifest_problems_are_listed_together(tmp_path: Path) -> None:
    d = _copy(tmp_path)
    data = yaml.safe_load((d / "surfaces.yaml").read_text())
    data["surfaces"]["rudder"]["hinge_flow"] = "gamma"
    data["surfaces"]["rudder"]["axes"] = "yaw"
    del data["surfaces"]["elevator_left"]["properties"]["effectiveness"]
    data["surfaces"]["aileron_left"]["properties"]["hinge_ftlbs"] = "x"
    (d / "surfaces.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(AircraftError) as exc:
        read_manifest(d)
    msg = str(exc.value)
    assert "surfaces.rudder.hinge_flow: must be one of alpha, beta (got 'gamma')" in msg
    assert "surfaces.rudder.axes: unknown key; did you mean 'axis'?" in msg
    assert "surfaces.elevator_left.properties.effectiveness: required" in msg
    assert "surfaces.aileron_left.properties.hinge_ftlbs: unknown key; did you mean " \
           "'hinge_ftlbf'?" in msg
    res = CliRunner().invoke(main, ["check-aircraft", str(d)])
    assert res.exit_code == 2 and res.output.strip().endswith("4 problems")


def test_hinge_flow_must_agree_with_the_table(tmp_path: Path) -> None:
    d = _copy(tmp_path)
    man = d / "surfaces.yaml"
    text = man.read_text()
    i = text.index("  rudder:")
    man.write_text(text[:i] + text[i:].replace("hinge_flow: beta", "hinge_flow: alpha", 1))
    report = ucav_jsb.check_aircraft(d)
    assert report.problems == [f"{d / 'ucav.xml'}: the C_h table of rudder reads beta but "
                               "the manifest says hinge_flow: alpha"]


# --- the A-4 cases: what went wrong bringing JSBSim's own A-4, made on copies of the ucav ----
def _edit(path: Path, *pairs: tuple[str, str]) -> None:
    text = path.read_text()
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new)
    path.write_text(text)


def _checked(d: Path) -> tuple[int, list[str]]:
    """check-aircraft's exit code and its lines (notes and problems go to stderr)."""
    res = CliRunner().invoke(main, ["check-aircraft", str(d)])
    return res.exit_code, [ln for ln in res.output.splitlines() if ln.strip()]


def _rudder_line(lines: list[str], prop: str) -> str:
    (line,) = [ln for ln in lines if f"property {prop!r}" in ln]
    return line


@pytest.fixture(scope="module")
def bare_engine(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, list[str]]:
    """The A-4's bare copy: its engine is JSBSim's J52, which lives in JSBSim's shared
    engine/ folder, not in the aircraft's Engines/."""
    d = _copy(tmp_path_factory.mktemp("bare"))
    _edit(d / "ucav.xml", ('<engine file="ucav_turbojet">', '<engine file="J52">'))
    return (d, *_checked(d))


@pytest.fixture(scope="module")
def a4_names(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, list[str]]:
    """The rudder wired as the A-4 was when the check suggested the wrong properties: no
    actuator property at all (the position is the command alone) and the law's output under
    another name than the manifest's command, with JSBSim's own fcs/rudder-cmd-norm and
    fcs/rudder-pos-rad the closest names to both."""
    d = _copy(tmp_path_factory.mktemp("names"))
    _edit(d / "ucav.xml",
          ('    <property value="0.0">actuators/rudder-pos-rad</property>\n', ""),
          ('        <test value="actuators/rudder-pos-rad"> actuators/external GE 0.5 </test>\n',
           ""),
          ("fcs/rudder-cmd-rad", "fcs/rudder-law-rad"),
          ("fcs/rudder-trim-rad", "fcs/yaw-trim-rad"))
    return (d, *_checked(d))


ASYMMETRIC_DEG = (-25.0, 15.0)


@pytest.fixture(scope="module")
def a4_behaviour(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, list[str]]:
    """Every name right, the behaviour wrong, one fault per surface: elevator_left's
    effectiveness read by its hinge moment only; aileron_left's C_h rows reading its position
    in radians; the rudder's servo travel 25 deg against a 30 deg clip, and its design hinge
    moment without the effectiveness; the rudder's hinge damping not declared; elevator_right
    clipped asymmetrically on its position switch instead of on its command (no fault)."""
    d = _copy(tmp_path_factory.mktemp("behaviour"))
    xml = d / "ucav.xml"
    text = xml.read_text()
    i = text.index('<function name="aero/coefficient/CL_elevator_left">')
    text = text[:i] + text[i:].replace(
        "<property>damage/elevator_left-effectiveness</property>", "")
    k = text.index('<summer name="fcs/elevator_right-cmd-rad">')
    e = text.index("</summer>", k)
    text = text[:k] + text[k:e].replace(
        "<clipto> <min>-0.436332</min> <max>0.436332</max> </clipto>", "") + text[e:]
    lo, hi = (math.radians(v) for v in ASYMMETRIC_DEG)
    test = '<test value="actuators/elevator_right-pos-rad"> actuators/external GE 0.5 </test>'
    text = text.replace(test, f"{test}\n<clipto> <min>{lo:.9f}</min> <max>{hi:.9f}</max> "
                              "</clipto>")
    j = text.index('<function name="aero/hinge/rudder-aero-ftlbf">')
    text = text[:j] + text[j:].replace("<property>damage/rudder-effectiveness</property>", "", 1)
    xml.write_text(text)
    _edit(xml, ('<independentVar lookup="row">fcs/aileron_left-pos-deg</independentVar>',
                '<independentVar lookup="row">fcs/aileron_left-pos-rad</independentVar>'))
    act = d / "actuators.yaml"
    a = act.read_text()
    r = a.index("  rudder:")
    act.write_text(a[:r] + a[r:].replace("travel_deg: 30.0", "travel_deg: 25.0", 1))
    _edit(d / "surfaces.yaml",
          ("      hinge_damping_ftlbf_s: aero/hinge/rudder-damping-ftlbf-s\n", ""))
    return (d, *_checked(d))


def test_a_model_that_does_not_load_shows_what_jsbsim_said(bare_engine) -> None:
    import jsbsim

    d, code, lines = bare_engine
    assert code == 2 and lines[-1].endswith("2 problems")
    out = "\n".join(lines)
    assert "JSBSim could not load the model; JSBSim said: " in out
    assert "Could not open file: J52" in out
    shipped = Path(jsbsim.get_default_root_dir()) / "engine" / "J52.xml"
    assert shipped.is_file()  # the hint names a file that is there to copy
    assert (f"the engine file J52.xml is read from {d / 'Engines'}/; JSBSim's own aircraft "
            "keep theirs in the shared engine/ folder next to aircraft/: copy "
            f"{shipped} into {d / 'Engines'}/") in out


def test_suggestions_only_of_the_same_role(a4_names) -> None:
    """The command's nearest names are JSBSim's -norm pilot input and the rudder's trim (both
    nearer than the renamed law output), the actuator's is the rudder's own position: none
    is suggested; the law output the position follows is."""
    import difflib

    d, code, lines = a4_names
    assert code == 2 and lines[-1].endswith("2 problems"), lines
    cmd = _rudder_line(lines, "fcs/rudder-cmd-rad")
    assert cmd.endswith("does not exist in the model; did you mean 'fcs/rudder-law-rad'?")
    act = _rudder_line(lines, "actuators/rudder-pos-rad")
    assert "did you mean" not in act and "fcs/rudder-pos-rad" not in act
    assert act.endswith('declare it in <flight_control>: <property value="0.0">'
                        'actuators/rudder-pos-rad</property> (the position Python writes when '
                        "actuators/external is 1 [rad])")
    # what plain closeness would have offered: the wrong roles
    names = ["fcs/rudder-cmd-norm", "fcs/yaw-trim-rad", "fcs/rudder-pos-rad",
             "fcs/rudder-law-rad"]
    assert difflib.get_close_matches("fcs/rudder-cmd-rad", names, 1)[0] == "fcs/rudder-cmd-norm"
    assert difflib.get_close_matches("actuators/rudder-pos-rad", names, 1)[0] == \
        "fcs/rudder-pos-rad"


def test_behaviour_at_the_trim_names_each_fault(a4_behaviour) -> None:
    d, code, lines = a4_behaviour
    assert code == 2 and lines[-1].endswith("4 problems"), lines
    problems = [ln for ln in lines[:-1] if ": note: " not in ln]
    assert len(problems) == 4
    out = "\n".join(problems)
    assert ("elevator_left: its effectiveness 'damage/elevator_left-effectiveness' does not "
            "scale its aerodynamic moments: at 0.5 the moment per degree of elevator_left is "
            "100 % of the healthy one (unchanged: no aerodynamic coefficient reads it)") in out
    (rows,) = [ln for ln in problems if "aileron_left: moving it" in ln]
    assert rows.endswith("its row variable 'fcs/aileron_left-pos-rad' reads the deflection in "
                         "radians, the rows are degrees")
    ratio = float(rows.split("(ratio ")[1].split(")")[0])
    assert ratio == pytest.approx(math.pi / 180.0, rel=1e-3)
    assert (f"{d / 'actuators.yaml'}: surfaces.rudder.travel_deg: 25 deg, but the flight "
            "control clips rudder to -30 to 30 deg") in out
    assert "rudder: aero/hinge/rudder-aero-ftlbf is " in out
    assert "where qbar x area x chord x C_h x effectiveness x hinge scale is " in out
    assert "elevator_right" not in out  # asymmetric, clipped on its switch: fine


def test_travel_is_every_clip_between_command_and_position(a4_behaviour) -> None:
    from ucav_jsb.aircraft import read_travel_limits_rad, read_travel_ranges_rad

    d = a4_behaviour[0]
    ranges = read_travel_ranges_rad(d)
    assert ranges["elevator_right"] == pytest.approx(
        tuple(math.radians(v) for v in ASYMMETRIC_DEG), abs=1e-9)
    assert ranges["elevator_left"] == pytest.approx((-math.radians(25), math.radians(25)),
                                                    abs=1e-6)
    assert read_travel_limits_rad(d)["elevator_right"] == pytest.approx(
        math.radians(max(-ASYMMETRIC_DEG[0], ASYMMETRIC_DEG[1])), abs=1e-9)


def test_a_missing_optional_key_disables_its_faults(a4_behaviour) -> None:
    d, _, lines = a4_behaviour
    note = ("surfaces.rudder.properties.hinge_damping_ftlbf_s is not declared in "
            f"{d / 'surfaces.yaml'}: floating faults on rudder are disabled")
    (noted,) = [ln for ln in lines if ": note: " in ln]
    assert note in noted
    scenario = d.parent / "floating.yaml"
    base = {"aircraft": str(d), "duration_s": 1.0,
            "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0}}
    scenario.write_text(yaml.safe_dump({**base, "damage": [
        {"at_s": 0.5, "surface": "rudder", "kind": "floating"}]}))
    res = CliRunner().invoke(main, ["validate", str(scenario)])
    assert res.exit_code == 2
    assert f"{scenario}: damage[0].kind: {noted.split(': note: ', 1)[1]}" in res.output
    # a surface that declares its damping floats
    ucav_jsb.load_scenario({**base, "damage": [
        {"at_s": 0.5, "surface": "elevator_left", "kind": "floating"}]})


def test_shipped_flying_wing_passes_and_notes_it_cannot_float() -> None:
    from ucav_jsb.aircraft import aircraft_root

    d = aircraft_root() / "flying_wing"
    code, lines = _checked(d)
    assert code == 0, lines
    assert any("ok, 6 surfaces" in ln for ln in lines)
    (note,) = [ln for ln in lines if ": note: " in ln]
    assert "floating faults on these surfaces are disabled" in note


def _renamed(tmp_path: Path) -> Path:
    """The ucav under another name whose manifest calls the rudder 'fin' (same properties):
    the surface names are the manifest's, nothing else."""
    d = _copy(tmp_path, "ucav_fin")
    (d / "surfaces.yaml").write_text((d / "surfaces.yaml").read_text().replace(
        "  rudder:\n", "  fin:\n"))
    act = d / "actuators.yaml"
    act.write_text(act.read_text().replace("  rudder:\n", "  fin:\n"))
    return d


def test_scenario_surface_names_come_from_the_manifest(tmp_path: Path) -> None:
    d = _renamed(tmp_path)
    base = {"aircraft": str(d), "duration_s": 1.0,
            "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0}}
    with pytest.raises(ucav_jsb.ScenarioError) as exc:
        ucav_jsb.load_scenario({**base, "damage": [
            {"at_s": 0.5, "surface": "rudder", "failure_rate": 0.5},
            {"at_s": 0.5, "surface": "fn", "failure_rate": 0.5}],
            "plant": {"hinge_scale": {"rudder": 1.1}}})
    got = dict(exc.value.problems)
    assert got["damage[0].surface"].startswith("unknown surface 'rudder' (one of: ")
    assert got["damage[1].surface"].startswith("unknown surface 'fn'; did you mean 'fin'?")
    assert got["plant.hinge_scale.rudder"].startswith("unknown key (the aircraft's surfaces: ")
    sc = ucav_jsb.load_scenario({**base, "damage": [
        {"at_s": 0.5, "surface": "fin", "failure_rate": 0.5}]})
    assert sc.surfaces == (*SURFACES[:4], "fin")


def test_renamed_surface_flies_the_same_numbers(tmp_path: Path) -> None:
    """The same model with the rudder called 'fin': the record is the ucav's, column for
    column, with only the name changed (nothing downstream knows surface names)."""
    d = _renamed(tmp_path)
    common = {"duration_s": 0.5, "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0},
              "commands": {"roll_deg": {"kind": "step", "value": 10.0, "at_s": 0.1}},
              "sensors": {"seed": 3}}
    a = ucav_jsb.simulate({**common, "aircraft": "ucav", "damage": [
        {"at_s": 0.2, "surface": "rudder", "failure_rate": 0.6}]}).to_pandas()
    b = ucav_jsb.simulate({**common, "aircraft": str(d), "damage": [
        {"at_s": 0.2, "surface": "fin", "failure_rate": 0.6}]}).to_pandas()
    assert [c.replace("fin_", "rudder_") for c in b.columns] == list(a.columns)
    b.columns = a.columns
    assert a.equals(b)


def test_readme_documents_the_whole_contract() -> None:
    """Every airframe property the lockstep touches and every manifest key is in the docs'
    "Bring your own aircraft" page."""
    from ucav_jsb.aircraft import PROPERTY_KEYS
    from ucav_jsb.sim.airframe import AP_OUTPUTS, PROPS

    section = (Path(__file__).resolve().parents[1] / "docs" / "aircraft.md").read_text()
    missing = [p for p in [*PROPS.values(), *AP_OUTPUTS, *PROPERTY_KEYS]
               if f"`{p}`" not in section and f"{p}:" not in section]
    assert missing == []


@pytest.mark.parametrize("method, within_s", [("paper", (0.8, 1.0)), ("robust", (0.0, 0.3))])
@pytest.mark.parametrize("failure_rate", [0.3, 0.7])
def test_flying_wing_left_outboard_elevon_hit_is_graded_right(failure_rate: float, method: str,
                                                               within_s) -> None:
    """On the tailless airframe the detector's tables, columns and scoring follow its manifest:
    a hit on the left outboard elevon (pitch and roll through the mixer) in a bank-sine
    manoeuvre is graded at the true failure rate within the paper's second (the robust
    method: within its 0.3 s), on that surface only, with no output on the five others."""
    r = ucav_jsb.simulate({
        "aircraft": "flying_wing", "duration_s": 5.0, "detector": {"method": method},
        "initial": {"altitude_m": 1000.0, "airspeed_mps": 150.0},
        "commands": {"roll_deg": {"kind": "sine", "amplitude": 15.0, "period_s": 6.0,
                                  "start_s": 0.5}},
        "damage": [{"at_s": 3.0, "surface": "elevon_left_outboard",
                    "failure_rate": failure_rate}]})
    assert r.completed
    assert r.surfaces == list(read_manifest(ucav_jsb.load_scenario({
        "aircraft": "flying_wing", "duration_s": 1.0,
        "initial": {"altitude_m": 1000.0, "airspeed_mps": 150.0}}).aircraft_dir).surfaces)
    (ev,) = r.summary["events"]
    assert ev["outcome"] == "detected"
    assert ev["detected_grade"] == pytest.approx(failure_rate)
    assert within_s[0] <= ev["detection_time_s"] <= within_s[1]
    assert r.summary["false_alarms"] == []
    assert {o["surface"] for o in r.summary["detector_outputs"]} == {"elevon_left_outboard"}
    assert r["elevon_left_outboard_failure_true"][-1] == failure_rate


def test_no_code_outside_the_aircraft_files_names_a_surface() -> None:
    """The library holds no surface name as a value: no string literal of ucav_jsb/ equals a
    surface any shipped aircraft declares (prose and examples in docstrings may mention them),
    and the live panel learns them from the state."""
    import ast

    from ucav_jsb.aircraft import aircraft_root

    root = aircraft_root()
    names = {s for d in root.iterdir() if (d / "surfaces.yaml").is_file()
             for s in read_manifest(d).surfaces}
    assert {"elevator_left", "elevon_left_outboard"} <= names
    pkg = Path(ucav_jsb.__file__).resolve().parent
    found = []
    for py in pkg.rglob("*.py"):
        for node in ast.walk(ast.parse(py.read_text())):
            if isinstance(node, ast.Constant) and node.value in names:
                found.append(f"{py.relative_to(pkg)}:{node.lineno}: {node.value!r}")
    html = (pkg / "live" / "panel.html").read_text()
    found += [f"live/panel.html: {n!r}" for n in names if f'"{n}"' in html]
    assert found == []


# --- importing one of JSBSim's own aircraft ---------------------------------------------------
@pytest.fixture(scope="module")
def imported_a4(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """scripts/import_jsbsim_aircraft.py run on JSBSim's A-4, as a user runs it."""
    import subprocess
    import sys

    out = tmp_path_factory.mktemp("imported")
    repo = Path(__file__).resolve().parents[1]
    res = subprocess.run([sys.executable, str(repo / "scripts" / "import_jsbsim_aircraft.py"),
                          "A4", "--out", str(out)], capture_output=True, text=True,
                         timeout=120, check=False)
    assert res.returncode == 0, res.stderr
    return out / "A4", res.stdout


def test_import_copies_the_model_and_its_engines(imported_a4) -> None:
    import filecmp

    import jsbsim

    from ucav_jsb.aircraft import read_travel_ranges_rad

    d, _ = imported_a4
    root = Path(jsbsim.get_default_root_dir())
    for f in ("J52.xml", "direct.xml"):  # <engine file="J52">, <thruster file="direct">
        assert filecmp.cmp(d / "Engines" / f, root / "engine" / f, shallow=False)
    m = read_manifest(d)
    assert {m.prop("position_rad", s) for s in m.surfaces} == {
        "fcs/elevator-pos-rad", "fcs/left-aileron-pos-rad", "fcs/rudder-pos-rad"}
    # the A-4's elevator scale, -0.35 to 0.30 rad, is now its command's clip
    elevator = [s for s in m.surfaces if m.decls[s].axis == "pitch"][0]
    assert read_travel_ranges_rad(d)[elevator] == pytest.approx((-0.35, 0.30), abs=1e-12)


def test_import_names_what_is_left_to_do(imported_a4) -> None:
    from ucav_jsb.aircraft import read_hinge_tables

    d, out = imported_a4
    m = read_manifest(d)
    tables = read_hinge_tables(d)  # the stubs are tables the detector's reader takes
    for s in m.surfaces:
        assert not tables[s].ch.any()
        ch = m.prop("hinge_coefficient", s)
        assert f"the C_h table of {s} ({ch}) is zero everywhere" in out
        assert f"the design hinge moment of {s} " in out
    assert "STUB" in (d / "A4.xml").read_text()
    assert "fcs/right-aileron-pos-rad: written by the flight control but not read by the " \
           "aerodynamics" in out
    assert f"{d / 'actuators.yaml'}: cannot read the actuators file" in out
    assert "the model has no control law of its own (none of ap/engage, " in out
    assert "fly it with control: {law: generic}" in out
    assert "multiply each aerodynamic function of elevator by damage/elevator-effectiveness: " \
           "aero/coefficient/CLde, aero/coefficient/CDde, aero/coefficient/Cmde" in out
    assert "did you mean" not in out  # the A-4's -norm pilot inputs are no command


# The steps the import leaves, done as docs/aircraft-import.md describes them. The hinge
# numbers are illustrative (the ucav's C_h shape per radian of deflection and of flow angle,
# areas and chords of the right order), not A-4 data.
_FILL_CH_PER_RAD = (0.3, 0.06)
_FILL_AREA_CHORD_FT = {"elevator": (16.0, 1.4), "left_aileron": (9.0, 1.1), "rudder": (11.0, 1.5)}
# The A-4's chains take normalised inputs: +-1 is about +-0.35 rad of deflection. The ucav's
# elevator is its trim minus the nose-up demand, its aileron_left and rudder plus theirs.
_DEMAND_INTO = (("pitch", -1.0 / 0.35, "fcs/pitch-trim-cmd-norm"),
                ("roll", 1.0 / 0.35, "fcs/roll-trim-cmd-norm"),
                ("yaw", 1.0 / 0.35, "fcs/yaw-trim-cmd-norm"))


def _finish_import(d: Path, todo: str) -> None:
    m = read_manifest(d)
    xml = d / "A4.xml"
    text = xml.read_text()
    for s in m.surfaces:  # 1. the hinge models
        i = text.index(f'<function name="{m.prop("hinge_coefficient", s)}">')
        a = text.index("<tableData>", i) + len("<tableData>")
        b = text.index("</tableData>", a)
        rows = [ln.split() for ln in text[a:b].strip().splitlines()]
        cols = [float(c) for c in rows[0]]
        filled = ["  ".join(rows[0])] + [
            f"{r[0]} " + " ".join(f"{_FILL_CH_PER_RAD[0] * math.radians(float(r[0])) + _FILL_CH_PER_RAD[1] * math.radians(c):.5f}"  # noqa: E501
                                  for c in cols) for r in rows[1:]]
        text = text[:a] + "\n" + "\n".join(filled) + "\n" + text[b:]
        j = text.index(f'<function name="{m.prop("hinge_design_ftlbf", s)}">')
        stub = "<value>0.0</value>\n        <value>0.0</value>"
        k = text.index(stub, j)
        area, chord = _FILL_AREA_CHORD_FT[s]
        text = text[:k] + f"<value>{area}</value> <value>{chord}</value>" + \
            text[k + len(stub):]
    for line in todo.splitlines():  # 2. the effectiveness, where the import says
        if "multiply each aerodynamic function of" in line:
            eff, funcs = line.split(" by ", 1)[1].split(": ", 1)
            for f in funcs.split(", "):
                i = text.index(f'<function name="{f}">')
                p = text.index("<product>", i) + len("<product>")
                text = text[:p] + f"<property>{eff}</property>" + text[p:]
    ucav = (UCAV_DIR / "ucav.xml").read_text()  # 3. the ucav's law, into the A-4's chains
    decl = ucav[ucav.index('<property value="0">ap/engage</property>'):
                ucav.index("<!-- Autopilot:")]
    i = ucav.index('<channel name="autopilot" execute="ap/engage">')
    law = ucav[i:ucav.index("</channel>", i)]
    for axis, gain, _ in _DEMAND_INTO:
        law += (f'<pure_gain name="ap/{axis}-demand-norm"> <input>ap/{axis}-demand-rad'
                f"</input> <gain>{gain!r}</gain> </pure_gain>\n")
    law += ('</channel>\n<channel name="throttle"> <summer name="fcs/throttle-pos-norm"> '
            "<input>fcs/throttle-cmd-norm</input> <input>ap/throttle-pi</input> <clipto> "
            "<min>0</min> <max>1</max> </clipto> </summer> </channel>\n")
    fc = text.index(">", text.index("<flight_control")) + 1
    text = text[:fc] + decl + law + text[fc:]
    for axis, _, trim in _DEMAND_INTO:
        text = text.replace(f"<input>{trim}</input>",
                            f"<input>{trim}</input> <input>ap/{axis}-demand-norm</input>", 1)
    xml.write_text(text)


def test_the_import_finished_as_documented_is_flyable(imported_a4, tmp_path: Path) -> None:
    import subprocess
    import sys

    d = tmp_path / "A4"
    shutil.copytree(imported_a4[0], d)
    _finish_import(d, imported_a4[1])
    repo = Path(__file__).resolve().parents[1]
    sized = subprocess.run([sys.executable, str(repo / "scripts" / "size_actuators.py"),
                            "--aircraft", str(d)], capture_output=True, text=True,
                           timeout=120, check=False)  # 4. the servos
    assert sized.returncode == 0, sized.stderr
    code, lines = _checked(d)
    assert code == 0, lines
    assert any(ln.endswith("ok, 3 surfaces: elevator, left_aileron, rudder") for ln in lines)
