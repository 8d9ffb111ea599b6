"""MAVLink shell of the flight computer: the vehicle's dialect, the codec and the endpoint."""
