"""The plant's core, as the process and the in-process loops call it (pure).

- :mod:`~sitl_plant.simulation.model`: build a :class:`PlantModel`, :func:`step` it by one
  integration step, read its outputs;
- :mod:`~sitl_plant.simulation.period`: one sensor-frame period, compiled, top to bottom
  as the physics (servos, forces, rigid body, then the sensors), over the plant's record.
"""
