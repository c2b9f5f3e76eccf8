# The paper's Fig. 7 experiment with its hardware-in-the-loop boundary: the left elevator's
# actuator is an external bench over UDP (the paper's torque motor, potentiometer and load
# motor), the other four actuators, JSBSim and the detector run here. Start the bench first:
#   ucav-jsb rig-emulator --surface elevator_left        # or the real bench on this port
#   ucav-jsb run scenarios/rig_fig7.yaml -o out/rig_fig7
name: rig-fig7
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
detector: {method: paper}   # pinned: the paper's Fig. 7 whatever the default
rig:
  surface: elevator_left          # the surface whose actuator is external
  host: 127.0.0.1
  port: 9000
  timeout_s: 0.05                 # per reply
