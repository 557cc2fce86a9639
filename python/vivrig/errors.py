"""Errors that reach the user as a message, never as a traceback."""


class VivrigError(Exception):
    """Base for every error vivrig reports to the user as plain text."""


class ConfigError(VivrigError):
    """A configuration file or value is missing, malformed or physically impossible."""


class DesignError(VivrigError):
    """A controller design cannot be realised safely (unstable, non-causal, ...)."""


class DataError(VivrigError):
    """A data file or array cannot be analysed (corrupt, too short, not oscillating, ...)."""
