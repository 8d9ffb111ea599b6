"""Control cores: onboard model, command filter, NTD, NDOs, TSMC and the baseline.

Pure numerical code: numba kernels on flat float64 vectors that read them by name
through the records of ``layout.py``; the config-side gains in ``gains.py``. No IO,
clocks, logging or randomness.
"""
