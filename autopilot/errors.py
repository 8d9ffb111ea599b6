"""Exception types shared by the autopilot's cores and shells."""


class ConfigError(ValueError):
    """A configuration value is missing, unknown or out of its documented range.

    The message names the file (when known) and the offending key.
    """
