"""6-DOF VTVL model-rocket plant (dynamics, motors, aerodynamics, atmosphere, wind, actuators, sensors)
and the lockstep sim node."""
