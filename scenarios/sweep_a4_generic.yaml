# The A-4 with the generic law: each of its surfaces lost 30, 50 or 80 % at 3 s, level and in
# a bank sine (18 cases). scripts/a4_results.py flies it, and the ucav on the same grid (its
# surface of the same axis), for the table of docs/aircraft-import.md.
name: sweep-a4-generic
base:
  aircraft: A4
  duration_s: 9.0
  initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
  control: {law: generic}
  commands: {}
  damage:
    - {at_s: 3.0, surface: elevator, failure_rate: 0.5}
  sensors: {seed: 0}
  turbulence: none
grid:
  damage[0].surface: [elevator, left_aileron, rudder]
  damage[0].failure_rate: [0.3, 0.5, 0.8]
  commands: [{}, {roll_deg: {kind: sine, amplitude: 10.0, period_s: 6.0, start_s: 0.5}}]
monte_carlo: {runs: 1, seed: 2026}
