"""What both processes need to speak MAVLink to each other, written once.

The flight computer (``autopilot``) and the plant (``sitl_plant``) never import each other;
what both must do the same way lives here, and nothing else:

- :mod:`simlink.endpoint`: the UDP MAVLink 2 endpoint (transport only).
- :mod:`simlink.timing`: the timing record of a fixed-rate loop.
- :mod:`simlink.wire`: the wire conventions both codecs must agree on (WGS-84, standard
  gravity, hPa and degC scalings, the throttle channel, the geodetic origin).
- :mod:`simlink.config`: the strict TOML reader of every config and scenario file, its
  overrides and its one :class:`~simlink.config.ConfigError`.
- :mod:`simlink.samples`: the SI content of a plant-link sensor frame (the sample types
  the plant produces and the flight computer decodes).
- :mod:`simlink.shutdown`: a clean stop on SIGINT/SIGTERM (a flag the loop reads).
- :mod:`simlink.signing`: MAVLink 2 message signing (keys, signing outgoing frames,
  verifying incoming datagrams before they are parsed).
- :mod:`simlink.kernel_cache`: where both processes cache their compiled kernels, a folder
  named by a digest of the kernels' sources, so that no kernel ever runs a stale callee.
- :mod:`simlink.frame_codec`: the frame's messages packed, scanned and parsed in compiled
  code, to pymavlink's bytes, their layouts generated from the dialect's own classes, and
  the values' round trip the in-process loop carries them through.
- :mod:`simlink.borrowed`: the frame steps' record fields as plain arrays in compiled code
  (no reference counts), and compiled calls bound to their records' types.

It imports none of ``autopilot``, ``sitl_plant`` and ``gcs_tools``, and holds no physics
and no control law (each side keeps its own model, so that the two cross-check).
"""
