"""The one exception type users see: a clear message, shown by the CLI with a non-zero exit."""


class PovskyError(Exception):
    """A user-facing error. The message names the file, line or option and what to do."""


class RankDeficientError(PovskyError, ValueError):
    """A set of basis directions does not span the steerable space."""
