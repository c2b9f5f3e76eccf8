# Damage already there when the robust method calibrates: a tuning sweep of losses present
# from the first sample (at_s 0) or struck inside the 1 s calibration (0.3 s), on the uncertain
# plant of sweep_uncertainty_robust.yaml. A calibration fitted on a damaged line cannot tell
# the loss from a model error; the method must flag the surface (calibration_suspect) or
# grade it right, never give a silent wrong grade.
#   ucav-jsb sweep scenarios/sweep_damage_start_robust.yaml -o out/damage_start_robust
name: sweep-damage-start-robust
base:
  aircraft: ucav
  duration_s: 6.0
  initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
  commands: {}
  damage:
    - {at_s: 0.0, surface: elevator_left, failure_rate: 0.5}
  sensors: {seed: 0}
  turbulence: light
  detector: {method: robust}
grid:
  damage[0].surface: [elevator_left, elevator_right, aileron_left, aileron_right, rudder]
  damage[0].failure_rate: [0.3, 0.5, 0.7, 0.9]
  damage[0].at_s: [0.0, 0.3]
  commands: [{}, {roll_deg: {kind: sine, amplitude: 15.0, period_s: 6.0, start_s: 0.5}}]
monte_carlo:
  runs: 1
  seed: 3301
  vary:
    initial.altitude_m: {uniform: [1000.0, 7000.0]}
    initial.airspeed_mps: {uniform: [150.0, 210.0]}
    plant.hinge_scale.elevator_left: {normal: [1.0, 0.1]}
    plant.hinge_scale.elevator_right: {normal: [1.0, 0.1]}
    plant.hinge_scale.aileron_left: {normal: [1.0, 0.1]}
    plant.hinge_scale.aileron_right: {normal: [1.0, 0.1]}
    plant.hinge_scale.rudder: {normal: [1.0, 0.1]}
    plant.hinge_offset_nm: {uniform: [-3.0, 3.0]}
    plant.motor.resistance_scale: {uniform: [0.95, 1.05]}
    plant.motor.torque_constant_scale: {uniform: [0.97, 1.03]}
    plant.motor.coulomb_friction_nm: {uniform: [0.0, 0.05]}
    plant.current_sensor.offset_a: {uniform: [-0.005, 0.005]}
    plant.current_sensor.gain: {uniform: [0.99, 1.01]}
    plant.potentiometer.offset_deg: {uniform: [-0.1, 0.1]}
    atmosphere.delta_t_k: {uniform: [-15.0, 15.0]}
