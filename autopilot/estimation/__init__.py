"""Estimation core: the error-state EKF turning sensor frames into a ``StateEstimate``.

Pure numerical code (numba kernels on flat float64 vectors, typed frozen dataclasses at
the boundary); no IO, clocks, logging or randomness. Entry points are in ``ekf.py``
(``step``) and ``initialisation.py`` (``initial_state``, ``state_from_known``).
"""
