# The paper's Fig. 7 experiment: level flight, constant attitude input, the left elevator
# hit twice -- 20 % failure near the 7th second, 70 % near the 24th.
name: paper-fig7
aircraft: ucav
duration_s: 40.0
dt_s: 0.001
initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
commands:
  pitch_deg: 2.0
  heading_deg: 0.0
damage:
  - {at_s: 7.0, surface: elevator_left, failure_rate: 0.2}
  - {at_s: 24.0, surface: elevator_left, failure_rate: 0.7}
sensors: {seed: 1}
turbulence: none
output: {rate_hz: 200}
detector: {method: paper}   # pinned: these reproduce the paper whatever the default
