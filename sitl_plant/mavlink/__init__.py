"""MAVLink shell of the plant: its codec, in the stock ardupilotmega dialect.

The endpoint it sends through is the shared :class:`simlink.endpoint.MavlinkEndpoint`.
"""
