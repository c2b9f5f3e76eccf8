# The detector's acceptance sweep: five surfaces x failure rates 0.1 ... 0.9 x two flight
# conditions x constant and sinusoidal inputs = 180 cases. Damage at 3 s, 9 s flights.
#   ucav-jsb sweep scenarios/sweep_damage.yaml -o out/sweep
name: sweep-damage
base:
  aircraft: ucav
  duration_s: 9.0
  initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
  commands: {}
  damage:
    - {at_s: 3.0, surface: elevator_left, failure_rate: 0.5}
  sensors: {seed: 0}
  turbulence: none
  detector: {method: paper}   # pinned (the default is robust): the paper method's figures
grid:
  damage[0].surface: [elevator_left, elevator_right, aileron_left, aileron_right, rudder]
  damage[0].failure_rate: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
  initial: [{altitude_m: 1000.0, airspeed_mps: 150.0, heading_deg: 0.0},
            {altitude_m: 6000.0, airspeed_mps: 200.0, heading_deg: 0.0}]
  commands: [{}, {roll_deg: {kind: sine, amplitude: 15.0, period_s: 6.0, start_s: 0.5}}]
monte_carlo: {runs: 1, seed: 2026}
