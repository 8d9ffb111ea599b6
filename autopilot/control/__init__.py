"""Control cores: onboard model, command filter, NTD, NDOs, TSMC and the baseline.

Pure numerical code (numba kernels on flat float64 vectors with typed dataclass
wrappers); no IO, clocks, logging or randomness.
"""
