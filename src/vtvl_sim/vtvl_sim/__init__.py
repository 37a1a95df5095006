"""6-DOF VTVL model-rocket plant: dynamics, motors, aerodynamics, ISA atmosphere, wind, actuators and sensors; lockstep sim node."""
