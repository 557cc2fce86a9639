"""The experiments, rig and campaign that ship inside the package, found from any directory.

`vivrig examples DEST` copies them out for editing; a run, design or campaign started from a
copy resolves its `rig = "rig.toml"` beside the file as usual. Importing this module pulls in
nothing heavy, so the CLI can use it before numpy is loaded.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from vivrig.errors import ConfigError

EXAMPLES = Path(__file__).parent / "examples"


def example(name: str) -> Path:
    """The shipped file `name`, e.g. ``"vcta/freqresp.toml"``.

    Raises
    ------
    ConfigError
        If no such file ships, naming the ones that do.
    """
    p = EXAMPLES / name
    if not p.is_file():
        raise ConfigError(f"no shipped example {name!r}; there are: {', '.join(names())}")
    return p


def find(path: str | Path) -> Path:
    """`path` where it exists; else the shipped example of that name (``vcta/pluck.toml``
    from any directory, and ``examples/vcta/pluck.toml`` as the README and docs write it from
    the checkout); else `path` as given, for the reader to refuse by name. Every verb and the
    API resolve files through this one function."""
    p = Path(path)
    try:
        if p.exists():
            return p
        names = [p, Path(*p.parts[1:])] if p.parts[:1] == ("examples",) and len(p.parts) > 1 else [p]
        for name in names:
            if (EXAMPLES / name).is_file():
                return EXAMPLES / name
    except (OSError, ValueError):  # a name too long, a NUL: the reader names the problem
        return p
    return p


def names() -> list[str]:
    """Every shipped example, as a path relative to the examples folder."""
    return sorted(str(p.relative_to(EXAMPLES)) for p in EXAMPLES.rglob("*") if p.is_file())


def did_you_mean(path: str | Path) -> str:
    """ "; did you mean vcta/free.toml?" for a name close to a shipped example's (difflib),
    else ""."""
    import difflib

    stem = Path(path).stem  # compared by stem: "vcta/" and ".toml" alone would match anything
    scored = sorted(
        (difflib.SequenceMatcher(None, stem, Path(n).stem).ratio(), n) for n in names() if n.endswith(".toml")
    )
    close = [n for r, n in reversed(scored) if r >= 0.75][:2]
    return f"; did you mean {' or '.join(close)}?" if close else ""


def copy_examples(dest: Path, overwrite: bool = False) -> list[Path]:
    """Copy every shipped example into `dest` (created), keeping the folder layout.

    Existing files are left alone and named in the error unless `overwrite` is given, so a
    lab's edited copy is never replaced by surprise.
    """
    targets = [(EXAMPLES / n, dest / n) for n in names()]
    clash = [str(t) for _, t in targets if t.exists()]
    if clash and not overwrite:
        raise ConfigError(f"{len(clash)} file(s) exist already, e.g. {clash[0]}; --force replaces them")
    for src, dst in targets:
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
    return [t for _, t in targets]
