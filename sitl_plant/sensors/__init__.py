"""Sensor models of the plant: true quantities in, measured samples out.

The arithmetic of every sensor is one compiled kernel
(:func:`~sitl_plant.sensors.compiled.sample_packed`); the random numbers come from a
``numpy.random.Generator`` of the caller's, so a seeded run is repeatable bit for bit.
Each sensor's module holds its parameters, its error model's description and the draws
one sample takes:

- :mod:`~sitl_plant.sensors.imu`: gyro and accelerometer triads (bias, noise, lever arm).
- :mod:`~sitl_plant.sensors.magnetometer`: a constant earth field seen in body axes.
- :mod:`~sitl_plant.sensors.air_data`: barometer, pitot (impact pressure) and alpha/beta
  vanes with their first-order lag.
- :mod:`~sitl_plant.sensors.gps`: position and velocity fixes delivered after a latency.
- :mod:`~sitl_plant.sensors.suite`: the whole suite: its state, its parameters, and one
  frame of samples per call (:func:`~sitl_plant.sensors.suite.sample_sensors`).

The plant's runtime builds the :class:`~sitl_plant.messages.SensorTruth` these read.
"""
