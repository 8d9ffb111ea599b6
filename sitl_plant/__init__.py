"""The F-16 plant process: Stevens & Lewis 6-DOF, actuators, sensors, simulated time."""
