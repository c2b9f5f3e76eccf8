# JSBSim's own A-4 (aircraft/A4, brought in by scripts/derive_a4.py) flown with the generic
# flight-control law (it carries no ap/* law): half its elevator lost at 3 s in a bank sine.
# scripts/a4_results.py flies it and sweep_a4_generic.yaml beside the ucav (docs/aircraft-import.md).
name: a4-generic-damage
aircraft: A4
duration_s: 9.0
initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
control: {law: generic}
commands: {roll_deg: {kind: sine, amplitude: 10.0, period_s: 6.0, start_s: 0.5}}
damage:
  - {at_s: 3.0, surface: elevator, failure_rate: 0.5}
sensors: {seed: 0}
turbulence: none
