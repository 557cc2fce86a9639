"""Where a result came from: the software, its commit, the input files' hashes, the date, the
command and the host. Every run record, results file, summary and campaign catalog carries it,
so a number can always be traced back to what made it."""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import platform
import shlex
import subprocess
import sys
from pathlib import Path

from vivrig import __version__


@functools.cache
def git_commit() -> str:
    """The commit of the source tree vivrig runs from, with '+dirty' for uncommitted changes;
    empty when it is not a git checkout (an installed wheel)."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        if head.returncode != 0:
            return ""
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return ""
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes, hex."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return ""


def provenance(inputs: dict[str, str | Path] | None = None) -> dict[str, str]:
    """Provenance as flat strings: `inputs` maps a role (rig, experiment) to its file."""
    out = {
        "vivrig_version": __version__,
        "git_commit": git_commit(),
        "date_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "command": shlex.join(sys.argv),
        "host": platform.node(),
        "python": platform.python_version(),
    }
    for role, path in (inputs or {}).items():
        out[f"{role}_file"] = str(path)
        out[f"{role}_sha256"] = file_sha256(path)
    return out
