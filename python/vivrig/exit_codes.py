"""The `vivrig` command's exit codes (docs/runtime.md, "Interrupts and exit codes"): a script
running a series of tows can tell a finished run from a tripped, an interrupted or a failed
one without reading the record."""

DONE = 0  # the run went to its end (its verdict, valid or invalid, is in the record)
USAGE = 2  # a configuration, a file or an argument was refused before anything ran
TRIPPED = 3  # the supervisor stopped the run on a trip of its own; the record is kept
INTERRUPTED = 4  # SIGINT, SIGTERM or SIGHUP asked the supervisor to stop; the record is kept
FAILED = 5  # the backend could not go on (a drive fault, a lost bus); the record is kept


def for_run(verdict: str, interrupted: str | None) -> int:
    """The exit code of a run that ended with `verdict`, stopped by a signal or not."""
    if interrupted is not None:
        return INTERRUPTED
    return {"aborted": TRIPPED, "failed": FAILED}.get(verdict, DONE)
