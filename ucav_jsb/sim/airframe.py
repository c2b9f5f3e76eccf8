"""The JSBSim boundary: load the aircraft, trim it, and move signals through the property tree.

Every airframe-level JSBSim property this project touches is named once, in `PROPS` and
`SETUP_PROPS` below: the contract every aircraft must provide (the README's "Bring your own
aircraft"). Each surface's properties are the aircraft's own, named in its manifest
(``surfaces.yaml``, read by ``ucav_jsb.aircraft.read_manifest``). Every unit conversion goes
through `ucav_jsb.units`. Python never recomputes what JSBSim computes for the truth side
(hinge moments, effectiveness, aerodynamics).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ucav_jsb.aircraft import (LAW_PROPERTIES, PROPERTY_KEYS, AircraftError, Manifest,
                               read_manifest)
from ucav_jsb.units import (FT_TO_M, FTLBF_TO_NM, KTS_TO_MPS, LBF_TO_N, M_TO_FT,
                            NM_TO_FTLBF, PSF_TO_PA, RAD_TO_DEG, RANKINE_TO_K,
                            SLUGFT3_TO_KGM3)

# JSBSim prints a banner from C++ unless told otherwise; the library never prints.
os.environ.setdefault("JSBSIM_DEBUG", "0")
import jsbsim  # noqa: E402

# MIL-F-8785C / MIL-HDBK-1797 severity index of JSBSim's milspec turbulence (FGWinds.h:
# light 3, moderate 4, severe 6; index 1 has zero intensity above 7500 ft).
TURBULENCE = {"none": 0.0, "light": 3.0, "moderate": 4.0, "severe": 6.0}


class AirframeError(Exception):
    """The aircraft cannot be loaded, trimmed or flown."""


class TrimError(AirframeError):
    pass


# --- the property table -------------------------------------------------------------------
PROPS = {
    # flight state (JSBSim units)
    "altitude_ft": "position/h-sl-ft",
    "vt_fps": "velocities/vt-fps",
    "mach": "velocities/mach",
    "alpha_rad": "aero/alpha-rad",
    "beta_rad": "aero/beta-rad",
    "phi_rad": "attitude/phi-rad",
    "theta_rad": "attitude/theta-rad",
    "psi_rad": "attitude/psi-rad",
    "p_rad_s": "velocities/p-rad_sec",
    "q_rad_s": "velocities/q-rad_sec",
    "r_rad_s": "velocities/r-rad_sec",
    "qbar_psf": "aero/qbar-psf",
    "rho_slugft3": "atmosphere/rho-slugs_ft3",
    "pressure_psf": "atmosphere/P-psf",  # static pressure of the true (non-standard) day
    "temperature_r": "atmosphere/T-R",
    "time_s": "simulation/sim-time-sec",
    "throttle": "fcs/throttle-pos-norm",
    "thrust_lbf": "propulsion/engine/thrust-lbs",
    "pitch_trim": "fcs/pitch-trim-cmd-norm",
    # aerodynamic moments (ft*lbf) for tests
    "roll_moment_ftlbf": "moments/l-aero-lbsft",
    "pitch_moment_ftlbf": "moments/m-aero-lbsft",
    "yaw_moment_ftlbf": "moments/n-aero-lbsft",
    # autopilot inputs
    **LAW_PROPERTIES,
    "actuators_external": "actuators/external",
    # the pilot's throttle, which JSBSim's trim sets; the generic law's speed hold writes it
    "throttle_cmd": "fcs/throttle-cmd-norm",
}
# The aircraft's own control law (control.law: aircraft): its engage switch and setpoints.
# Under control.law: generic an aircraft need not have them; those it lacks are held in
# Python (LocalNode), so setpoints are written and read the same way.
LAW_PROPS = tuple(LAW_PROPERTIES)
LAWS = ("aircraft", "generic")
# Written through fdm[...] (setup only, not per step): initial conditions, commands to JSBSim,
# and properties JSBSim creates late (turbulence).
SETUP_PROPS = {
    "ic_altitude_ft": "ic/h-sl-ft",
    "ic_vt_kts": "ic/vt-kts",
    "ic_heading_deg": "ic/psi-true-deg",
    "ic_gamma_deg": "ic/gamma-deg",
    "ic_beta_deg": "ic/beta-deg",
    "ic_phi_deg": "ic/phi-deg",
    "engines_running": "propulsion/set-running",
    "trim": "simulation/do_simple_trim",
    "random_seed": "simulation/randomseed",
    "turbulence_type": "atmosphere/turb-type",
    "turbulence_severity": "atmosphere/turbulence/milspec/severity",
    "turbulence_wind_fps": "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
    # the non-standard day: temperature bias in Rankine (JSBSim's FGStandardAtmosphere),
    # steady wind in the local NED frame, ft/s
    "delta_t_r": "atmosphere/delta-T",
    "wind_north_fps": "atmosphere/wind-north-fps",
    "wind_east_fps": "atmosphere/wind-east-fps",
    "wind_down_fps": "atmosphere/wind-down-fps",
}
AP_OUTPUTS = ("ap/pitch-demand-rad", "ap/roll-demand-rad", "ap/yaw-demand-rad",
              "ap/throttle-pi", "ap/pitch-pi", "ap/roll-pi")
# Each surface's properties come from the aircraft's manifest, keyed by
# ucav_jsb.aircraft.PROPERTY_KEYS (command_rad, position_rad, actuator_position_rad,
# effectiveness, hinge_ftlbf, hinge_coefficient, hinge_design_ftlbf, hinge_scale,
# hinge_offset_ftlbf) and, optional, OPTIONAL_PROPERTY_KEYS (hinge_damping_ftlbf_s).
# JSBSim's ratio of specific heats (FGAtmosphere::SHRatio): its speed of sound, and so its
# Mach number, assume it; a pitot probe's total pressure follows from the same value.
JSBSIM_GAMMA = 1.4
FLIGHT_STATE = ("altitude_m", "airspeed_mps", "alpha_rad", "beta_rad", "phi_rad", "theta_rad",
                "psi_rad", "p_rad_s", "q_rad_s", "r_rad_s")


def pitot_total_ratio(mach: float, gamma: float = JSBSIM_GAMMA) -> float:
    """Total over static pressure at a pitot probe's mouth: isentropic below Mach 1, the
    Rayleigh pitot formula (normal shock ahead of the probe) above."""
    m2 = mach * mach
    if mach <= 1.0:
        return (1.0 + 0.5 * (gamma - 1.0) * m2) ** (gamma / (gamma - 1.0))
    behind = ((gamma + 1.0) ** 2 * m2 / (4.0 * gamma * m2 - 2.0 * (gamma - 1.0))) \
        ** (gamma / (gamma - 1.0))
    return behind * (1.0 - gamma + 2.0 * gamma * m2) / (gamma + 1.0)


_CHECK_SCRIPT = r"""
import json, os, sys
os.environ["JSBSIM_DEBUG"] = "0"
import jsbsim
d = sys.argv[1]
name = os.path.basename(d)
fdm = jsbsim.FGFDMExec(None)
fdm.set_debug_level(0)
try:
    ok = fdm.load_model_with_paths(name, os.path.dirname(d), os.path.join(d, "Engines"),
                                   os.path.join(d, "Systems"), True)
    if not ok:
        print(json.dumps({"ok": False, "error": "load_model returned False"})); sys.exit(0)
    fdm["ic/h-sl-ft"] = 10000.0
    fdm["ic/vt-kts"] = 300.0
    fdm.run_ic()
    fdm.run()
    # channels gated by an engage switch only resolve their properties when they run
    for gate in ("ap/engage",):
        try:
            fdm[gate] = 1
        except Exception:
            pass
    fdm.run()
    fdm.run()
except Exception as exc:
    print(json.dumps({"ok": False, "error": str(exc)})); sys.stdout.flush(); os._exit(0)
print(json.dumps({"ok": True})); sys.stdout.flush(); os._exit(0)
"""


class _stdout_to_devnull:
    """JSBSim's trim prints its failures from C++ to stdout; the library never prints, and a
    sweep worker's stdout is its protocol channel. Points file descriptor 1 at /dev/null for
    the duration (the failure still reaches the caller as an exception)."""

    def __enter__(self):
        sys.stdout.flush()
        self._saved = os.dup(1)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.close(devnull)
        return self

    def __exit__(self, *exc):
        os.dup2(self._saved, 1)
        os.close(self._saved)
        return False


@lru_cache(maxsize=32)
def _check_model_cached(aircraft_dir: str, mtime_ns: int) -> str | None:
    try:
        res = subprocess.run([sys.executable, "-c", _CHECK_SCRIPT, aircraft_dir],
                             capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return "checking the model timed out"
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith("{")]
    if lines:
        out = json.loads(lines[-1])
        if out["ok"]:
            return None
        return out["error"]
    tail = (res.stderr or res.stdout).strip().splitlines()[-5:]
    return (f"loading the model aborted the checking process (exit {res.returncode}): "
            + " | ".join(tail))


def check_model(aircraft_dir: Path) -> None:
    """Load and initialise the model in a child process first: a misspelt property inside an
    aircraft file aborts the process that destroys that FGFDMExec, so it must not be ours."""
    aircraft_dir = Path(aircraft_dir).resolve()
    xml = aircraft_dir / f"{aircraft_dir.name}.xml"
    mtimes = [p.stat().st_mtime_ns for p in aircraft_dir.rglob("*.xml")] or [0]
    if not xml.is_file():
        raise AirframeError(f"no aircraft file {xml}")
    err = _check_model_cached(str(aircraft_dir), max(mtimes))
    if err:
        raise AirframeError(f"aircraft {aircraft_dir.name} ({xml}) failed to load: {err}")


@dataclass(frozen=True)
class TrimResult:
    altitude_m: float
    airspeed_mps: float
    mach: float
    alpha_deg: float
    theta_deg: float
    surface_deg: dict[str, float]  # every declared surface's trimmed position, manifest order
    throttle: float
    thrust_n: float
    qbar_pa: float

    def as_dict(self) -> dict[str, float]:
        """Flat form for summaries: the surfaces as ``<surface>_deg`` keys."""
        out: dict[str, float] = {}
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if isinstance(v, dict):
                out.update({f"{s}_deg": x for s, x in v.items()})
            else:
                out[name] = v
        return out


class LocalNode:
    """A property the model does not have, held in Python with a property node's two calls."""

    def __init__(self, value: float = 0.0):
        self.value = float(value)

    def get_double_value(self) -> float:
        return self.value

    def set_double_value(self, value: float) -> None:
        self.value = float(value)


class Airframe:
    """One FGFDMExec flying one aircraft folder at a fixed step.

    ``law`` is ``control.law``: ``aircraft`` needs the model's own law (LAW_PROPS, engaged
    after the trim); ``generic`` leaves it disengaged, and the law's properties the model
    lacks are held in Python."""

    def __init__(self, aircraft_dir: Path, dt_s: float = 0.001, check: bool = True,
                 law: str = "aircraft"):
        if law not in LAWS:
            raise AirframeError(f"control.law: unknown law {law!r} (one of {', '.join(LAWS)})")
        self.law = law
        aircraft_dir = Path(aircraft_dir).resolve()
        if check:
            check_model(aircraft_dir)
        self.aircraft_dir = aircraft_dir
        try:
            self.manifest: Manifest = read_manifest(aircraft_dir)
        except AircraftError as exc:
            raise AirframeError(str(exc)) from exc
        self.surfaces: tuple[str, ...] = self.manifest.surfaces
        self.dt_s = float(dt_s)
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        ok = fdm.load_model_with_paths(aircraft_dir.name, str(aircraft_dir.parent),
                                       str(aircraft_dir / "Engines"),
                                       str(aircraft_dir / "Systems"), True)
        if not ok:
            raise AirframeError(f"JSBSim could not load {aircraft_dir}")
        fdm.disable_output()
        fdm.set_dt(self.dt_s)
        self.fdm = fdm
        pm = fdm.get_property_manager()
        self._node = {k: pm.get_node(v, False) for k, v in PROPS.items()}
        # the aircraft's own law, when it has one (control.law generic may fly without)
        self.has_law = all(self._node[k] is not None for k in LAW_PROPS)
        if law == "generic":
            for k in LAW_PROPS:
                if self._node[k] is None:
                    self._node[k] = LocalNode(1.0 if k == "heading_hold" else 0.0)
        missing = [PROPS[k] for k, n in self._node.items() if n is None]
        man = self.manifest
        self._surf = {kind: [pm.get_node(p, False) for p in man.props(kind)]
                      for kind in PROPERTY_KEYS}
        for kind, nodes in self._surf.items():
            missing += [p for p, n in zip(man.props(kind), nodes) if n is None]
        # Properties created after run_ic (turbulence) are looked up lazily.
        if missing:
            raise AirframeError(f"aircraft {aircraft_dir.name} lacks properties: {missing}")
        self._fs_nodes = [self._node[k] for k in ("altitude_ft", "vt_fps", "alpha_rad",
                                                   "beta_rad", "phi_rad", "theta_rad",
                                                   "psi_rad", "p_rad_s", "q_rad_s",
                                                   "r_rad_s")]
        self._pitot_nodes = (self._node["pressure_psf"], self._node["mach"])
        self._cmd_hinge = ([(n, 1.0) for n in self._surf["command_rad"]]
                           + [(n, FTLBF_TO_NM) for n in self._surf["hinge_ftlbf"]])
        self.trim_result: TrimResult | None = None
        self._flown = False
        # the plant's departures, re-applied after a reset (which restores declared values)
        self._hinge_departure: tuple[list[float], list[float]] | None = None
        self._atmosphere: tuple[float, tuple[float, float, float]] | None = None
        self._damping_nodes: list | None = None

    # ---- setup --------------------------------------------------------------------------
    def trim(self, altitude_m: float, airspeed_mps: float, heading_deg: float = 0.0
             ) -> TrimResult:
        """Level-flight trim (JSBSim full trim) at the given true airspeed; the autopilot is
        disengaged while trimming and, under the aircraft's own law, engaged afterwards,
        holding the trimmed state."""
        fdm = self.fdm
        sp = SETUP_PROPS
        fdm[sp["ic_altitude_ft"]] = altitude_m * M_TO_FT
        fdm[sp["ic_vt_kts"]] = airspeed_mps / KTS_TO_MPS
        fdm[sp["ic_heading_deg"]] = heading_deg
        fdm[sp["ic_gamma_deg"]] = 0.0
        fdm[sp["ic_beta_deg"]] = 0.0
        fdm[sp["ic_phi_deg"]] = 0.0
        self.set("ap_engage", 0.0)
        self.set("actuators_external", 0.0)
        # A re-trim must not inherit the autopilot's last outputs or integrators (the gated
        # channel keeps them while disengaged), nor the fuel already burnt.
        if self.has_law:
            for p in AP_OUTPUTS:
                fdm[p] = 0.0
        if self._flown:
            fdm.reset_to_initial_conditions(0)
        elif not fdm.run_ic():
            raise TrimError("JSBSim run_ic failed")
        self._flown = True
        if self._atmosphere is not None:
            self.set_atmosphere(*self._atmosphere)
        if self._hinge_departure is not None:
            self.set_hinge_departure(*self._hinge_departure)
        fdm[sp["engines_running"]] = -1
        fdm.run()
        try:
            with _stdout_to_devnull():
                fdm[sp["trim"]] = 1
        except jsbsim.TrimFailureError as exc:
            raise TrimError(f"level trim failed at {altitude_m:.0f} m, {airspeed_mps:.1f} m/s "
                            f"(M {self.get('mach'):.2f}): {exc}") from exc
        except Exception as exc:  # JSBSim raises a plain RuntimeError on some failures
            raise TrimError(f"level trim failed at {altitude_m:.0f} m, "
                            f"{airspeed_mps:.1f} m/s: {exc}") from exc
        pos = self.surface_positions_rad()
        self.trim_result = TrimResult(
            altitude_m=self.get("altitude_ft") * FT_TO_M,
            airspeed_mps=self.get("vt_fps") * FT_TO_M, mach=self.get("mach"),
            alpha_deg=self.get("alpha_rad") * RAD_TO_DEG,
            theta_deg=self.get("theta_rad") * RAD_TO_DEG,
            surface_deg={s: p * RAD_TO_DEG for s, p in zip(self.surfaces, pos)},
            throttle=self.get("throttle"),
            thrust_n=self.get("thrust_lbf") * LBF_TO_N,
            qbar_pa=self.get("qbar_psf") * PSF_TO_PA)
        self.set_setpoints(pitch_rad=self.get("theta_rad"), roll_rad=0.0,
                           heading_rad=self.get("psi_rad"), airspeed_mps=airspeed_mps)
        self.set("ap_engage", 1.0 if self.law == "aircraft" else 0.0)
        self._apply_wind()
        return self.trim_result

    def set_turbulence(self, level: str, seed: int | None = None) -> None:
        """JSBSim's own MIL-F-8785C/MIL-HDBK-1797 (Tustin) turbulence at a named severity.
        Its random generator is JSBSim's own (platform-dependent); the seed makes runs on
        one platform repeatable."""
        if level not in TURBULENCE:
            raise AirframeError(f"unknown turbulence '{level}' (choose {list(TURBULENCE)})")
        if level == "none":
            self.fdm[SETUP_PROPS["turbulence_type"]] = 0
            return
        if seed is not None:
            self.fdm[SETUP_PROPS["random_seed"]] = int(seed) % (2**31)
        self.fdm[SETUP_PROPS["turbulence_type"]] = 4  # Tustin, milspec
        self.fdm[SETUP_PROPS["turbulence_wind_fps"]] = {
            "light": 15.0, "moderate": 30.0, "severe": 45.0}[level] * 1.6878
        self.fdm[SETUP_PROPS["turbulence_severity"]] = TURBULENCE[level]

    def set_atmosphere(self, delta_t_k: float = 0.0,
                       wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """A non-standard day (temperature bias, K) and a steady wind (towards north, east,
        down, m/s) on the truth side. Set before trimming. The trim flies in the biased
        temperature; the wind is switched on once the aircraft is trimmed in still air, so it
        meets the wind as a step at t = 0 (JSBSim's initialisation clears the wind, and its
        initial conditions with wind came out 2|w| off the requested airspeed in our tests)."""
        self._atmosphere = (float(delta_t_k), tuple(float(v) for v in wind_ned_mps))
        self.fdm[SETUP_PROPS["delta_t_r"]] = delta_t_k / RANKINE_TO_K

    def _apply_wind(self) -> None:
        if self._atmosphere is None:
            return
        for key, v in zip(("wind_north_fps", "wind_east_fps", "wind_down_fps"),
                          self._atmosphere[1]):
            self.fdm[SETUP_PROPS[key]] = v * M_TO_FT

    def set_hinge_departure(self, scale: list[float], offset_nm: list[float]) -> None:
        """The plant's hinge moments: JSBSim's design moment x scale + offset, per surface
        (manifest order). The detector's onboard tables stay the design values. Set before
        trimming, so the trimmed state's hinge moments already carry it."""
        self._hinge_departure = (list(scale), list(offset_nm))
        for node, v in zip(self._surf["hinge_scale"], scale):
            node.set_double_value(float(v))
        for node, v in zip(self._surf["hinge_offset_ftlbf"], offset_nm):
            node.set_double_value(float(v) * NM_TO_FTLBF)

    def set_setpoints(self, pitch_rad: float | None = None, roll_rad: float | None = None,
                      heading_rad: float | None = None, airspeed_mps: float | None = None
                      ) -> None:
        n = self._node
        if pitch_rad is not None:
            n["pitch_cmd_rad"].set_double_value(pitch_rad)
        if roll_rad is not None:
            n["roll_cmd_rad"].set_double_value(roll_rad)
        if heading_rad is not None:
            n["heading_cmd_rad"].set_double_value(heading_rad)
        if airspeed_mps is not None:
            n["vt_cmd_fps"].set_double_value(airspeed_mps * M_TO_FT)

    def law_nodes(self) -> dict:
        """The setpoint, engage and throttle nodes by PROPS key (LAW_PROPS and
        ``throttle_cmd``): what a law flown from Python reads and writes."""
        return {k: self._node[k] for k in (*LAW_PROPS, "throttle_cmd")}

    def use_external_actuators(self, on: bool = True) -> None:
        """From now on the aerodynamics uses the positions Python writes."""
        if on:
            for node_cmd, node_act in zip(self._surf["position_rad"],
                                          self._surf["actuator_position_rad"]):
                node_act.set_double_value(node_cmd.get_double_value())
        self.set("actuators_external", 1.0 if on else 0.0)

    def set_effectiveness(self, surface: str, value: float) -> None:
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"effectiveness of {surface} must be in [0, 1], got {value}")
        self._surf["effectiveness"][self.surfaces.index(surface)].set_double_value(value)

    # ---- per-step I/O (hot loop: property nodes only) -----------------------------------
    def get(self, key: str) -> float:
        return self._node[key].get_double_value()

    def set(self, key: str, value: float) -> None:
        self._node[key].set_double_value(value)

    def run(self) -> bool:
        return self.fdm.run()

    def read_surfaces(self) -> list[float]:
        """Commands (rad) then hinge moments (N m) of the surfaces, in one call: the
        per-step read of the lockstep."""
        return [n.get_double_value() * c for n, c in self._cmd_hinge]

    def step_inputs(self) -> tuple[list, list[float]]:
        """What the lockstep reads every step, as the property nodes' bound getters and the
        factor that takes each reading to SI: the flight state (FLIGHT_STATE order), the
        surfaces' commands (rad) and hinge moments (N m), then the static pressure (Pa) and
        the Mach number of ``pitot_pa``."""
        fs_scale = [FT_TO_M, FT_TO_M] + [1.0] * (len(self._fs_nodes) - 2)
        nodes = [*self._fs_nodes, *(n for n, _ in self._cmd_hinge), *self._pitot_nodes]
        scale = [*fs_scale, *(c for _, c in self._cmd_hinge), PSF_TO_PA, 1.0]
        return [n.get_double_value for n in nodes], scale

    def position_setters(self) -> list:
        """The bound setters of the surface positions the aerodynamics flies with (rad),
        manifest order: ``write_positions_rad``'s nodes."""
        return [n.set_double_value for n in self._surf["actuator_position_rad"]]

    def surface_positions_rad(self) -> list[float]:
        return [n.get_double_value() for n in self._surf["position_rad"]]

    def write_positions_rad(self, pos) -> None:
        for n, v in zip(self._surf["actuator_position_rad"], pos.tolist() if hasattr(pos, "tolist")
                        else pos):
            n.set_double_value(v)

    def hinge_damping_nm_s(self, out) -> None:
        """The surfaces' aerodynamic hinge damping (N m s/rad, load convention) into ``out``:
        what a floating surface feels against its rate. Looked up on first use, so aircraft
        without the property fly as long as no surface floats."""
        if self._damping_nodes is None:
            pm = self.fdm.get_property_manager()
            names = [self.manifest.optional_prop("hinge_damping_ftlbf_s", s)
                     for s in self.surfaces]
            nodes = [pm.get_node(p, False) if p else None for p in names]
            missing = [p or f"surfaces.{s}.properties.hinge_damping_ftlbf_s (surfaces.yaml)"
                       for s, p, n in zip(self.surfaces, names, nodes) if n is None]
            if missing:
                raise AirframeError(f"a floating surface needs the aircraft's hinge damping; "
                                    f"{self.aircraft_dir.name} lacks {missing}")
            self._damping_nodes = nodes
        for j, n in enumerate(self._damping_nodes):
            out[j] = n.get_double_value() * FTLBF_TO_NM

    def hinge_moments_nm(self) -> list[float]:
        return [n.get_double_value() * FTLBF_TO_NM for n in self._surf["hinge_ftlbf"]]

    def flight_state(self) -> list[float]:
        """SI flight state in FLIGHT_STATE order (m, m/s, rad, rad/s)."""
        v = [n.get_double_value() for n in self._fs_nodes]
        v[0] *= FT_TO_M
        v[1] *= FT_TO_M
        return v

    def pitot_pa(self) -> tuple[float, float]:
        """Static and total pressure (Pa) a pitot-static probe in the free stream would see.

        JSBSim has no total-pressure property; it is the isentropic stagnation pressure of
        its own static pressure and Mach number, p_t = p (1 + (g-1)/2 M^2)^(g/(g-1)), and
        above Mach 1 the Rayleigh pitot formula (the probe sits behind a normal shock)."""
        p = self._pitot_nodes[0].get_double_value() * PSF_TO_PA
        m = self._pitot_nodes[1].get_double_value()
        return p, p * pitot_total_ratio(m)

    def sim_time_s(self) -> float:
        return self._node["time_s"].get_double_value()

    def atmosphere_si(self) -> dict[str, float]:
        return {"density_kgm3": self.get("rho_slugft3") * SLUGFT3_TO_KGM3,
                "pressure_pa": self.get("pressure_psf") * PSF_TO_PA,
                "temperature_k": self.get("temperature_r") * RANKINE_TO_K}


__all__ = ["Airframe", "AirframeError", "LAW_PROPS", "LAWS", "LocalNode", "TrimError",
           "TrimResult", "PROPS", "SETUP_PROPS", "FLIGHT_STATE", "JSBSIM_GAMMA", "check_model",
           "pitot_total_ratio"]
