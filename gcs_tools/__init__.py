"""Ground-station tools: commands, telemetry, logs, replay, reports, in-process closed loop."""

from simlink.kernel_cache import configure as _configure_kernel_cache

_configure_kernel_cache()  # kernels cache by a digest of their sources (see there)
