"""MAVLink shell of the plant: the codec (stock ardupilotmega dialect) and the endpoint."""
