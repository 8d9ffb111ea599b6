"""Sensor models of the plant: true quantities in, measured samples out.

Each module is a pure core; the random numbers come from a ``numpy.random.Generator``
passed in by the caller, so a seeded run is repeatable bit for bit.

- :mod:`~sitl_plant.sensors.noise`: white-noise sigma, bias random-walk step, quantisation.
- :mod:`~sitl_plant.sensors.imu`: gyro and accelerometer triads (bias, noise, lever arm).
- :mod:`~sitl_plant.sensors.magnetometer`: a constant earth field seen in body axes.
- :mod:`~sitl_plant.sensors.air_data`: barometer, pitot (impact pressure) and alpha/beta
  vanes with their first-order lag.
- :mod:`~sitl_plant.sensors.gps`: position and velocity fixes delivered after a latency.
- :mod:`~sitl_plant.sensors.suite`: the whole suite: its state, its parameters, and one
  frame of samples per call (:func:`~sitl_plant.sensors.suite.sample_sensors`).

The plant's runtime builds the :class:`~sitl_plant.messages.SensorTruth` these read.
"""
