"""Flight computer of the F-16 TSMC SITL: estimate, control law and MAVLink shell."""

from simlink.kernel_cache import configure as _configure_kernel_cache

_configure_kernel_cache()  # kernels cache by a digest of their sources (see there)
