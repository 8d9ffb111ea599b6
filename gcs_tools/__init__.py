"""Ground-station tools: commands, telemetry, logs, replay, reports, in-process closed loop."""
