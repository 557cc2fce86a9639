"""Errors that reach the user as a message, never as a traceback."""


class VivrigError(Exception):
    """Base for every error vivrig reports to the user as plain text."""


class ConfigError(VivrigError):
    """A configuration file or value is missing, malformed or physically impossible."""


class DesignError(VivrigError):
    """A controller design cannot be realised safely (unstable, non-causal, ...)."""


class DataError(VivrigError):
    """A data file or array cannot be analysed (corrupt, too short, not oscillating, ...)."""


def require_file(path) -> None:
    """A data file that must exist: refused by name at once, before anything heavy (scipy,
    h5py) is imported to read it."""
    from pathlib import Path

    try:
        there = Path(path).is_file()
    except (OSError, ValueError):  # a name too long, a NUL: the reader names what is wrong with it
        return
    if not there:
        raise DataError(f"{path}: no such file")
