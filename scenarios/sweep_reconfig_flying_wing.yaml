# sweep_reconfig.yaml on the tailless flying wing (aircraft/flying_wing): its six surfaces
# (four elevons, two split drag rudders that open one way) in the same modes, flight
# conditions, inputs, damage time and uncertain plant, so the two airframes compare.
#   ucav-jsb sweep scenarios/sweep_reconfig_flying_wing.yaml -o out/reconfig_flying_wing --workers 2
#
# 12 damage cases -- a hard-over either way on the elevons and one drag rudder blown open,
# elevons jammed at trim and at +-5 deg, losses of 0.5 to 1.0 single and in pairs (two damage
# events at the same time) -- x two flight conditions x level flight and a 20 deg bank sine
# = 48 cases, each in the 10 modes = 480 flights of 14 s.
name: sweep-reconfig-flying-wing
base:
  aircraft: flying_wing
  duration_s: 14.0
  initial: {altitude_m: 3000.0, airspeed_mps: 180.0, heading_deg: 0.0}
  commands: {}
  damage:
    - {at_s: 4.0, surface: elevon_left_outboard, failure_rate: 0.5}
  sensors: {seed: 0}
  turbulence: light
  output: {rate_hz: 100}
  detector: {method: robust}   # pinned: the method the detector modes follow
  control: {allocation: wls, reconfigure: none}
grid:
  damage:
    - [{at_s: 4.0, surface: elevon_left_outboard, kind: hardover, direction: 1}]
    - [{at_s: 4.0, surface: elevon_right_inboard, kind: hardover, direction: -1}]
    - [{at_s: 4.0, surface: drag_rudder_left, kind: hardover, direction: 1}]
    - [{at_s: 4.0, surface: elevon_left_inboard, kind: stuck}]
    - [{at_s: 4.0, surface: elevon_right_outboard, kind: stuck}]
    - [{at_s: 4.0, surface: elevon_left_outboard, kind: stuck, position_deg: 5.0}]
    - [{at_s: 4.0, surface: elevon_right_inboard, kind: stuck, position_deg: -5.0}]
    - [{at_s: 4.0, surface: elevon_left_outboard, failure_rate: 0.5}]
    - [{at_s: 4.0, surface: elevon_right_inboard, failure_rate: 1.0}]
    - [{at_s: 4.0, surface: drag_rudder_right, failure_rate: 1.0}]
    - [{at_s: 4.0, surface: elevon_left_inboard, failure_rate: 0.75},
       {at_s: 4.0, surface: elevon_left_outboard, failure_rate: 0.75}]
    - [{at_s: 4.0, surface: elevon_right_outboard, failure_rate: 1.0},
       {at_s: 4.0, surface: drag_rudder_left, failure_rate: 0.5}]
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
  seed: 2032
  paired: [control]   # every mode flies the same draws and noise
  vary:
    plant.hinge_scale.elevon_left_inboard: {normal: [1.0, 0.1]}
    plant.hinge_scale.elevon_left_outboard: {normal: [1.0, 0.1]}
    plant.hinge_scale.elevon_right_inboard: {normal: [1.0, 0.1]}
    plant.hinge_scale.elevon_right_outboard: {normal: [1.0, 0.1]}
    plant.hinge_scale.drag_rudder_left: {normal: [1.0, 0.1]}
    plant.hinge_scale.drag_rudder_right: {normal: [1.0, 0.1]}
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
