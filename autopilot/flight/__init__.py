"""The flight computer's decisions, as pure functions shared by the process and log replay.

- :mod:`~autopilot.flight.step`: the flight law, one sensor frame in, one surface command
  out (estimator + controller), and :func:`~autopilot.flight.step.fly_frame`, a frame as
  the flight computer flies it;
- :mod:`~autopilot.flight.targets`: the target in force and the envelope refusal;
- :mod:`~autopilot.flight.gcs_commands`: the answer to a ground-station request (targets,
  arming, parameters), with the records of :mod:`~autopilot.flight.gcs_messages`;
- :mod:`~autopilot.flight.parameters`: the gains a ground station may read and set;
- :mod:`~autopilot.flight.failsafe`: the modes that stale links call for;
- :mod:`~autopilot.flight.lockstep`: which plant frames to fly (each ``time_usec`` once).
"""
