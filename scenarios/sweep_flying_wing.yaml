# The detector's acceptance sweep on the tailless flying wing (aircraft/flying_wing): its six
# surfaces (four elevons, two split drag rudders) x failure rates 0.1 ... 0.9 x two flight
# conditions x constant and sinusoidal bank inputs = 216 cases, scored the strict way
# (ucav_jsb/results/scoring.py). The same grid, flight conditions, damage time and flight
# length as the conventional ucav's sweep_damage.yaml, so the two headlines compare.
#   ucav-jsb sweep scenarios/sweep_flying_wing.yaml -o out/sweep_fw
name: sweep-flying-wing
base:
  aircraft: flying_wing
  duration_s: 9.0
  initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
  commands: {}
  damage:
    - {at_s: 3.0, surface: elevon_left_outboard, failure_rate: 0.5}
  sensors: {seed: 0}
  turbulence: none
  detector: {method: paper}   # pinned (the default is robust): the paper method's figures
grid:
  damage[0].surface: [elevon_left_inboard, elevon_left_outboard, elevon_right_inboard,
                      elevon_right_outboard, drag_rudder_left, drag_rudder_right]
  damage[0].failure_rate: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
  initial: [{altitude_m: 1000.0, airspeed_mps: 150.0, heading_deg: 0.0},
            {altitude_m: 6000.0, airspeed_mps: 200.0, heading_deg: 0.0}]
  commands: [{}, {roll_deg: {kind: sine, amplitude: 15.0, period_s: 6.0, start_s: 0.5}}]
monte_carlo: {runs: 1, seed: 2026}
