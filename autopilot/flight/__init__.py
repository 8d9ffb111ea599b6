"""The flight computer's decisions, as pure functions shared by the process and log replay.

- :mod:`~autopilot.flight.frame_step`: the frame step, compiled: every step decision
  (estimate, target, engagement and holds, autothrottle, the command's guard, the onboard
  actuator model) over named records;
- :mod:`~autopilot.flight.link_frame`: a plant datagram through the frame's messages, the
  step and the answer, compiled; :mod:`~autopilot.flight.onboard`: the flight computer's
  memory and its events around it (the process and log replay each fly one);
- :mod:`~autopilot.flight.step`: the flight law and the frame step's typed face
  (:func:`~autopilot.flight.step.fly_frame`), for callers that hold a flight as values;
- :mod:`~autopilot.flight.targets`: the target in force and the envelope refusal;
- :mod:`~autopilot.flight.gcs_commands`: the answer to a ground-station request (targets,
  arming, parameters), with the records of :mod:`~autopilot.flight.gcs_messages`;
- :mod:`~autopilot.flight.parameters`: the gains a ground station may read and set;
- :mod:`~autopilot.flight.failsafe`: the modes that stale links call for;
- :mod:`~autopilot.flight.lockstep`: which plant frames to fly (each ``time_usec`` once).
"""
