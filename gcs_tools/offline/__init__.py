"""The in-process loop: both processes' compiled frame steps composed, no sockets.

:mod:`~gcs_tools.offline.loop` is the compiled loop, :mod:`~gcs_tools.offline.run` flies a
scenario through it from Python.
"""
