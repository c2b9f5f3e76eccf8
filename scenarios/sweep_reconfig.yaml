# What the flight computer's reconfiguration buys, on the ucav: each damage case flown in
# every command-path mode (the control grid key), so survival and tracking can be compared
# mode by mode (the report's "Recovery by mode").
#   ucav-jsb sweep scenarios/sweep_reconfig.yaml -o out/reconfig --workers 2
# The flying wing's twin is sweep_reconfig_flying_wing.yaml (its surfaces are its own).
#
# Damage at 4 s (after the robust method's 1 s calibration and the wind step's transient),
# assessed over the 10 s that follow (control.assess_s): 20 damage cases -- a hard-over
# either way on every surface, jams at trim and at offsets, losses of 0.5 to 1.0 single and
# in pairs (a pair: two damage events at the same time) -- x two flight conditions across the
# envelope (1000 m / 150 m/s, 6000 m / 200 m/s) x level flight and a 20 deg bank sine
# = 80 cases, each in 10 modes: the mixer; wls without reconfiguration; wls after the
# detector's graded output and after its raw estimate; wls after the true fault at 0, 0.1,
# 0.2, 0.5, 1 and 2 s (the latency curve) = 800 flights of 14 s.
#
# Every flight is on sweep_uncertainty's uncertain plant (its monte_carlo vary keys, the
# failure rate left to the damage cases): hinge scale and offset, winding resistance and
# torque constant, shaft friction, current-sensor offset and gain, potentiometer offset, a
# non-standard day and a steady wind; light turbulence. The control key is paired
# (monte_carlo.paired): the ten modes of one damage case fly the same draws and noise seed,
# so each mode is compared with the others on the same flight.
name: sweep-reconfig
base:
  aircraft: ucav
  duration_s: 14.0
  initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
  commands: {}
  damage:
    - {at_s: 4.0, surface: elevator_left, failure_rate: 0.5}
  sensors: {seed: 0}
  turbulence: light
  output: {rate_hz: 100}
  detector: {method: robust}   # pinned: the method the detector modes follow
  control: {allocation: wls, reconfigure: none}
grid:
  damage:
    - [{at_s: 4.0, surface: elevator_left, kind: hardover, direction: 1}]
    - [{at_s: 4.0, surface: elevator_right, kind: hardover, direction: -1}]
    - [{at_s: 4.0, surface: aileron_left, kind: hardover, direction: -1}]
    - [{at_s: 4.0, surface: aileron_right, kind: hardover, direction: 1}]
    - [{at_s: 4.0, surface: rudder, kind: hardover, direction: 1}]
    - [{at_s: 4.0, surface: elevator_left, kind: stuck}]
    - [{at_s: 4.0, surface: aileron_right, kind: stuck}]
    - [{at_s: 4.0, surface: rudder, kind: stuck}]
    - [{at_s: 4.0, surface: elevator_right, kind: stuck, position_deg: 5.0}]
    - [{at_s: 4.0, surface: aileron_left, kind: stuck, position_deg: -8.0}]
    - [{at_s: 4.0, surface: rudder, kind: stuck, position_deg: 10.0}]
    - [{at_s: 4.0, surface: elevator_left, failure_rate: 0.5}]
    - [{at_s: 4.0, surface: aileron_left, failure_rate: 0.75}]
    - [{at_s: 4.0, surface: aileron_right, failure_rate: 1.0}]
    - [{at_s: 4.0, surface: elevator_right, failure_rate: 1.0}]
    - [{at_s: 4.0, surface: rudder, failure_rate: 1.0}]
    - [{at_s: 4.0, surface: elevator_left, failure_rate: 0.75},
       {at_s: 4.0, surface: aileron_left, failure_rate: 0.75}]
    - [{at_s: 4.0, surface: aileron_left, failure_rate: 1.0},
       {at_s: 4.0, surface: aileron_right, failure_rate: 0.5}]
    - [{at_s: 4.0, surface: elevator_left, failure_rate: 1.0},
       {at_s: 4.0, surface: elevator_right, failure_rate: 0.5}]
    - [{at_s: 4.0, surface: elevator_right, failure_rate: 0.6},
       {at_s: 4.0, surface: rudder, failure_rate: 0.9}]
  initial: [{altitude_m: 1000.0, airspeed_mps: 150.0, heading_deg: 0.0},
            {altitude_m: 6000.0, airspeed_mps: 200.0, heading_deg: 0.0}]
  commands: [{}, {roll_deg: {kind: sine, amplitude: 20.0, period_s: 10.0, start_s: 0.5}}]
  control:
    - {allocation: mixer, reconfigure: none}
    - {allocation: wls, reconfigure: none}
    - {allocation: wls, reconfigure: detector}
    - {allocation: wls, reconfigure: detector_raw}
    - {allocation: wls, reconfigure: truth, latency_s: 0.0}
    - {allocation: wls, reconfigure: truth, latency_s: 0.1}
    - {allocation: wls, reconfigure: truth, latency_s: 0.2}
    - {allocation: wls, reconfigure: truth, latency_s: 0.5}
    - {allocation: wls, reconfigure: truth, latency_s: 1.0}
    - {allocation: wls, reconfigure: truth, latency_s: 2.0}
monte_carlo:
  runs: 1
  seed: 2031
  paired: [control]   # every mode flies the same draws and noise
  vary:
    plant.hinge_scale.elevator_left: {normal: [1.0, 0.1]}
    plant.hinge_scale.elevator_right: {normal: [1.0, 0.1]}
    plant.hinge_scale.aileron_left: {normal: [1.0, 0.1]}
    plant.hinge_scale.aileron_right: {normal: [1.0, 0.1]}
    plant.hinge_scale.rudder: {normal: [1.0, 0.1]}
    plant.hinge_offset_nm: {uniform: [-3.0, 3.0]}
    plant.motor.resistance_scale: {uniform: [0.95, 1.05]}
    plant.motor.torque_constant_scale: {uniform: [0.97, 1.03]}
    plant.motor.coulomb_friction_nm: {uniform: [0.0, 0.05]}
    plant.motor.viscous_friction_nm_s: {uniform: [0.0, 0.002]}
    plant.current_sensor.offset_a: {uniform: [-0.005, 0.005]}
    plant.current_sensor.gain: {uniform: [0.99, 1.01]}
    plant.potentiometer.offset_deg: {uniform: [-0.1, 0.1]}
    atmosphere.delta_t_k: {uniform: [-15.0, 15.0]}
    atmosphere.wind_mps.north: {uniform: [-3.5, 3.5]}
    atmosphere.wind_mps.east: {uniform: [-3.5, 3.5]}
