# SKELETON written by scripts/import_jsbsim_aircraft.py from JSBSim's A4: the surfaces it found
# (flight-control positions the aerodynamics reads) and the properties it wired.
# Check the axes, rename surfaces at will (the names are columns), and add
# hinge_damping_ftlbf_s per surface to fly floating faults.
surfaces:
  elevator:
    axis: pitch
    hinge_flow: alpha
    properties:
      command_rad: fcs/elevator-cmd-rad
      position_rad: fcs/elevator-pos-rad
      actuator_position_rad: actuators/elevator-pos-rad
      effectiveness: damage/elevator-effectiveness
      hinge_ftlbf: aero/hinge/elevator-ftlbf
      hinge_coefficient: aero/hinge/elevator-ch
      hinge_design_ftlbf: aero/hinge/elevator-aero-ftlbf
      hinge_scale: plant/elevator-hinge-scale
      hinge_offset_ftlbf: plant/elevator-hinge-offset-ftlbf
  left_aileron:
    axis: roll
    hinge_flow: alpha
    properties:
      command_rad: fcs/left-aileron-cmd-rad
      position_rad: fcs/left-aileron-pos-rad
      actuator_position_rad: actuators/left-aileron-pos-rad
      effectiveness: damage/left-aileron-effectiveness
      hinge_ftlbf: aero/hinge/left-aileron-ftlbf
      hinge_coefficient: aero/hinge/left-aileron-ch
      hinge_design_ftlbf: aero/hinge/left-aileron-aero-ftlbf
      hinge_scale: plant/left-aileron-hinge-scale
      hinge_offset_ftlbf: plant/left-aileron-hinge-offset-ftlbf
  rudder:
    axis: yaw
    hinge_flow: beta
    properties:
      command_rad: fcs/rudder-cmd-rad
      position_rad: fcs/rudder-pos-rad
      actuator_position_rad: actuators/rudder-pos-rad
      effectiveness: damage/rudder-effectiveness
      hinge_ftlbf: aero/hinge/rudder-ftlbf
      hinge_coefficient: aero/hinge/rudder-ch
      hinge_design_ftlbf: aero/hinge/rudder-aero-ftlbf
      hinge_scale: plant/rudder-hinge-scale
      hinge_offset_ftlbf: plant/rudder-hinge-offset-ftlbf
# not written by the import: size the servos with scripts/size_actuators.py once
# the hinge tables hold numbers
actuators: actuators.yaml
