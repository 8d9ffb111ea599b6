"""Engine: throttle gearing, power lag, thrust."""
