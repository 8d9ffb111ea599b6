"""Flight computer of the F-16 TSMC SITL: estimate, control law and MAVLink shell."""
