"""The F-16 plant process: Stevens & Lewis 6-DOF, actuators, sensors, simulated time."""

from simlink.kernel_cache import configure as _configure_kernel_cache

_configure_kernel_cache()  # kernels cache by a digest of their sources (see there)
