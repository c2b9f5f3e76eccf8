"""Active probing (`detector.probe`): what it buys and what it costs.

Flies the same level flight (3000 m, 180 m/s, a fault on one surface at 5 s), without and
with the probe, and prints that surface's diagnoses and the flight's cost: peak sideslip,
heading excursion, the attitude error (bank, pitch against its trim value) and the peak
pitch and roll rates, each as the largest absolute value after the first second (the
healthy flight's row is the probe's own cost).

    python scripts/probe_cost.py [--amplitude-deg 1] [--frequency-hz 2] [--turbulence none]
    python scripts/probe_cost.py --when always --amplitude-deg 0.4 --frequency-hz 2 \
        --method paper --kind stuck --surface elevator_left \
        --probe-surfaces elevator_left,elevator_right,aileron_left,aileron_right  # jam probe
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import ucav_jsb


def fly(probe: dict | None, failure_rate: float, turbulence: str, method: str = "robust",
        kind: str = "loss", surface: str = "rudder") -> dict:
    det: dict = {"method": method}
    if probe is not None:
        det["probe"] = probe
    sc = {"name": "probe-cost", "aircraft": "ucav", "duration_s": 10.0,
          "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
          "commands": {}, "turbulence": turbulence, "sensors": {"seed": 0},
          "damage": ([] if failure_rate <= 0 else
                     [{"at_s": 5.0, "surface": surface, "failure_rate": failure_rate}]
                     if kind == "loss" else [{"at_s": 5.0, "surface": surface, "kind": kind}]),
          "output": {"rate_hz": 100}, "detector": det}
    r = ucav_jsb.simulate(sc)
    ts = r.timeseries
    late = ts[ts.index >= 1.0]
    theta0 = float(ts["theta_deg"].iloc[0])
    psi = np.unwrap(np.radians(late["psi_deg"].to_numpy()))
    ev = r.events.to_dict("records")
    return {
        "outputs": [(round(o["time_s"], 3), o["kind"], o["grade"])
                    for o in r.summary.get("detector_outputs") or []
                    if o["surface"] == surface],
        "event": {k: ev[0][k] for k in ("outcome", "detected_kind", "detected_grade",
                                        "detection_time_s")}
        if ev else None,
        "false_alarms": len(r.false_alarms),
        "peak_beta_deg": float(late["beta_deg"].abs().max()),
        "heading_excursion_deg": float(np.degrees(np.abs(psi - psi[0]).max())),
        "peak_bank_deg": float(late["phi_deg"].abs().max()),
        "peak_pitch_error_deg": float((late["theta_deg"] - theta0).abs().max()),
        "peak_pitch_rate_dps": float(late["q_dps"].abs().max()),
        "peak_roll_rate_dps": float(late["p_dps"].abs().max()),
        f"{surface}_deflection_rms_deg": float(np.sqrt(np.mean(late[f"{surface}_pos_deg"] ** 2))),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--amplitude-deg", type=float, default=1.0)
    ap.add_argument("--frequency-hz", type=float, default=2.0)
    ap.add_argument("--failure-rate", type=float, default=0.5)
    ap.add_argument("--turbulence", default="none")
    ap.add_argument("--when", choices=("light_load", "always"), default="light_load")
    ap.add_argument("--method", choices=("paper", "robust"), default="robust")
    ap.add_argument("--kind", choices=("loss", "stuck"), default="loss",
                    help="the fault at 5 s (stuck: jammed where it is)")
    ap.add_argument("--surface", default="rudder")
    ap.add_argument("--probe-surfaces", default=None,
                    help="comma-separated surfaces to probe (default: the probe's own)")
    a = ap.parse_args()
    probe = {"amplitude_deg": a.amplitude_deg, "frequency_hz": a.frequency_hz,
             "when": a.when}
    if a.probe_surfaces:
        probe["surfaces"] = a.probe_surfaces.split(",")
    for name, p in (("no probe", None), ("probe", probe)):
        for f in (0.0, a.failure_rate):
            out = fly(p, f, a.turbulence, a.method, a.kind, a.surface)
            print(f"{name:8s} f={f:.1f} " + json.dumps(out, default=float))


if __name__ == "__main__":
    main()
