"""Layout of the plant's packed state vector (the integrator's working array).

Only the plant package indexes it (the kernels in ``sitl_plant.dynamics``, the trim, the
model's face and the frame step); everywhere else, the in-process loops of ``gcs_tools``
included, it travels inside :class:`sitl_plant.messages.PlantState`, which names every
part. Frames: quaternion body->NED ``[w, x, y, z]``; velocity and rates in body FRD;
position NED from the start point.
"""

QW, QX, QY, QZ = 0, 1, 2, 3  #: attitude quaternion body->NED, [w, x, y, z]
U, V, W = 4, 5, 6  #: body velocity (FRD), m/s
P, Q, R = 7, 8, 9  #: body rates (FRD), rad/s
NORTH, EAST, DOWN = 10, 11, 12  #: NED position, m
POWER = 13  #: engine power level, percent
ELEVATOR, AILERON, RUDDER = 14, 15, 16  #: actual surface deflections, rad
N_STATES = 17

#: Command vector layout: surface commands (rad) and throttle (0-1).
CMD_ELEVATOR, CMD_AILERON, CMD_RUDDER, CMD_THROTTLE = 0, 1, 2, 3
N_COMMANDS = 4
