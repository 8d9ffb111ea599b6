"""The plant's core, as the process and the in-process loops call it (pure).

- :mod:`~sitl_plant.simulation.model`: build a :class:`PlantModel`, :func:`step` it by one
  integration step, read its outputs;
- :mod:`~sitl_plant.simulation.frame`: one sensor-frame period, top to bottom as the
  physics (servos, forces, rigid body, then the sensors), :func:`advance_frame`.
"""
