"""What both processes need to speak MAVLink: the endpoint, loop timing, config, signing."""
