"""Control-surface actuators."""
