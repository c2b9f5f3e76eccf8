# False alarms on a plant with wider departures than sweep_healthy_robust.yaml: 72 healthy
# flights of 60 s (1.2 h), a tuning sweep (the robust method's rules and constants are set on
# it; the validation set, scenarios/validation/, is not).
#   ucav-jsb sweep scenarios/sweep_healthy_wide_robust.yaml -o out/healthy_wide_robust
#
# Each case draws its flight: altitude 800-8000 m, airspeed 150-215 m/s; a gentle pitch
# manoeuvre (0.5-5 deg, period 4-20 s) and a bank manoeuvre (0-25 deg, period 5-30 s), each
# starting at a drawn time. The plant departs from the onboard model as in
# sweep_healthy_robust.yaml with every spread about half as wide again: hinge scale
# N(1, 0.15) per surface and offset +-4 N m, winding +-8 %, torque constant +-5 %, shaft
# friction up to 0.08 N m, current sensor +-8 mA and +-1.5 %, potentiometer +-0.15 deg, a day
# +-20 K off standard, a wind up to 7 m/s. Turbulence none, light or moderate. No damage:
# every graded output or named kind is a false alarm.
name: sweep-healthy-wide-robust
base:
  aircraft: ucav
  duration_s: 60.0
  initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
  damage: []
  sensors: {seed: 0}
  output: {rate_hz: 10}
  detector: {method: robust}
grid:
  turbulence: [none, light, moderate]
  commands:
    - {pitch_deg: {kind: sine, amplitude: 2.0, period_s: 10.0},
       roll_deg: {kind: sine, amplitude: 15.0, period_s: 6.0}}
    - {pitch_deg: {kind: square, amplitude: 2.0, period_s: 10.0},
       roll_deg: {kind: square, amplitude: 15.0, period_s: 6.0}}
monte_carlo:
  runs: 12
  seed: 4411
  vary:
    initial.altitude_m: {uniform: [800.0, 8000.0]}
    initial.airspeed_mps: {uniform: [150.0, 215.0]}
    commands.pitch_deg.amplitude: {uniform: [0.5, 5.0]}
    commands.pitch_deg.period_s: {uniform: [4.0, 20.0]}
    commands.pitch_deg.offset: {uniform: [0.0, 3.0]}
    commands.pitch_deg.start_s: {uniform: [0.5, 6.0]}
    commands.roll_deg.amplitude: {uniform: [0.0, 25.0]}
    commands.roll_deg.period_s: {uniform: [5.0, 30.0]}
    commands.roll_deg.start_s: {uniform: [0.5, 6.0]}
    plant.hinge_scale.elevator_left: {normal: [1.0, 0.15]}
    plant.hinge_scale.elevator_right: {normal: [1.0, 0.15]}
    plant.hinge_scale.aileron_left: {normal: [1.0, 0.15]}
    plant.hinge_scale.aileron_right: {normal: [1.0, 0.15]}
    plant.hinge_scale.rudder: {normal: [1.0, 0.15]}
    plant.hinge_offset_nm: {uniform: [-4.0, 4.0]}
    plant.motor.resistance_scale: {uniform: [0.92, 1.08]}
    plant.motor.torque_constant_scale: {uniform: [0.95, 1.05]}
    plant.motor.coulomb_friction_nm: {uniform: [0.0, 0.08]}
    plant.motor.viscous_friction_nm_s: {uniform: [0.0, 0.003]}
    plant.current_sensor.offset_a: {uniform: [-0.008, 0.008]}
    plant.current_sensor.gain: {uniform: [0.985, 1.015]}
    plant.potentiometer.offset_deg: {uniform: [-0.15, 0.15]}
    atmosphere.delta_t_k: {uniform: [-20.0, 20.0]}
    atmosphere.wind_mps.north: {uniform: [-5.0, 5.0]}
    atmosphere.wind_mps.east: {uniform: [-5.0, 5.0]}
