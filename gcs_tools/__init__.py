"""Ground-station tools: commands, telemetry, logs, replay, reports, in-process closed loop."""

from simlink.kernel_cache import configure as _configure_kernel_cache

_configure_kernel_cache()  # compiled kernels cache by a digest of every source (see there)
