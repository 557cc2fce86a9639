"""Run data for analysis: arrays plus the physical constants, from HDF5 or CSV.

A CSV from any rig needs the channels `t,y,lift` (`lift` is what the load cells report,
F_w + F_i) and may add `lift_a,lift_b,drag,f_ext,u`, under these names or the lab's own mapped
by the sidecar's `[columns]` table (with units, converted to SI). Constants come from the
sidecar `DATA.toml` beside `DATA.csv` (keys `U, D, L, rho, mass_outside, m_star, omega_n`,
optional `nu`, and the amplifier: `amplifier_cutoff_hz` with `amplifier_order`, or
`amplifier = "none"`), overridden by keyword arguments (the CLI's `--U --D …`). An HDF5 run
record (docs/run-format.md) carries all of this itself.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from vivrig.config import Ranged
from vivrig.errors import DataError, VivrigError
from vivrig.physics import displaced_volume
from vivrig.runtime.channels import CHANNELS

Pos = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]

CHANNELS_REQUIRED = ("t", "y", "lift")


class Constants(BaseModel):
    """Physical constants of a run, SI."""

    # strict: a boolean or a quoted number in a sidecar is refused, not read as a number
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    # each in the range a rig file allows for the same quantity (vivrig.config): a sidecar's
    # m_star = 1e308 is a typo, not a structure
    U: Annotated[float, Ranged(0.0, 20.0)] = Field(description="towing speed [m/s]; 0 for tests in still air")
    D: Annotated[float, Ranged(1e-3, 10.0)] = Field(description="cylinder diameter [m]")
    L: Annotated[float, Ranged(1e-3, 100.0)] = Field(description="cylinder length [m]")
    rho: Annotated[float, Ranged(0.1, 2e4)] = Field(description="fluid density [kg/m³]")
    mass_outside: Annotated[float, Ranged(0.0, 1e5)] = Field(
        description="mass outside the load cells, M_c [kg]"
    )
    m_star: Annotated[float, Ranged(1e-3, 1e4)] = Field(description="mass ratio of the simulated structure")
    omega_n: Annotated[float, Ranged(1e-3, 1e4)] = Field(
        description="simulated natural frequency ω_n [rad/s]"
    )
    nu: Annotated[float, Ranged(1e-8, 1e-2)] = Field(1.0e-6, description="kinematic viscosity [m²/s]")
    amplifier_cutoff_hz: Pos | None = Field(
        None, description="load-cell amplifier low-pass cut-off [Hz]; its phase lag is matched"
    )
    amplifier_order: Annotated[int, Field(ge=1, le=8)] | None = Field(
        None, description="order of the amplifier's Butterworth low-pass"
    )
    Re: NonNeg | None = Field(None, description="Reynolds number of the flow run, U D/ν (records state it)")
    amplifier: Literal["none"] | None = Field(
        None, description='"none": the forces were not low-passed (or their lag is already corrected)'
    )

    @model_validator(mode="after")
    def _amplifier_whole(self) -> Constants:
        if (self.amplifier_cutoff_hz is None) != (self.amplifier_order is None):
            raise ValueError("amplifier_cutoff_hz and amplifier_order go together: give both or neither")
        if self.Re is not None and abs(self.Re - self.U * self.D / self.nu) > 1e-6 * max(self.Re, 1.0):
            raise ValueError(
                f"Re = {self.Re:.6g} disagrees with U D/ν = {self.U * self.D / self.nu:.6g}: "
                "the constants contradict each other"
            )
        if self.amplifier == "none" and self.amplifier_cutoff_hz is not None:
            raise ValueError('amplifier = "none" contradicts amplifier_cutoff_hz: give one or the other')
        return self

    @property
    def amplifier_stated(self) -> bool:
        return self.amplifier == "none" or self.amplifier_cutoff_hz is not None

    @property
    def volume(self) -> float:
        """∇ [m³]."""
        return displaced_volume(self.D, self.L)

    @property
    def dynamic_pressure_area(self) -> float:
        """p_d = ½ ρ L D U² [N]."""
        return 0.5 * self.rho * self.L * self.D * self.U**2


@dataclass
class Record:
    """Equal-length channels at a fixed sample rate, and the run's constants."""

    t: np.ndarray
    y: np.ndarray
    lift: np.ndarray
    constants: Constants
    lift_a: np.ndarray | None = None
    lift_b: np.ndarray | None = None
    drag: np.ndarray | None = None
    f_ext: np.ndarray | None = None
    u: np.ndarray | None = None
    p_harvest: np.ndarray | None = None  # a virtual harvester's absorbed power [W]
    x: np.ndarray | None = None  # the in-line position of a two-axis run [m]
    source: str = "<arrays>"
    extra: dict[str, Any] = field(default_factory=dict)
    # other columns of a lab's CSV, kept as they are, averaged per cycle in the analysis
    carried: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        validate_channels(self)

    @property
    def dt(self) -> float:
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))


# the channel table's measured and commanded channels the analysis reads besides the required
# ones: those `Record` holds (docs/run-format.md's table is the whole list)
_HELD = {f.name for f in fields(Record)} - set(CHANNELS_REQUIRED)
CHANNELS_OPTIONAL = tuple(c.name for c in CHANNELS if c.group == "channels" and c.name in _HELD)

MIN_SAMPLES = 64


def validate_channels(r: Record) -> None:
    """Refuse data that would give a silently wrong number."""
    src = r.source
    n = len(r.t)
    for name in ("t", "y", "lift", *CHANNELS_OPTIONAL, *r.carried):
        a = r.carried[name] if name in r.carried else getattr(r, name)
        if a is None:
            continue
        a = np.asarray(a, dtype=float)
        if name in r.carried:
            r.carried[name] = a
        else:
            setattr(r, name, a)
        if a.ndim != 1 or len(a) != n:
            raise DataError(f"{src}: channel '{name}' has {a.size} samples, expected {n} like 't'")
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.argmax(bad))
            raise DataError(
                f"{src}: channel '{name}' has {int(bad.sum())} non-finite values (NaN/inf), "
                f"first at sample {i}; clean or cut the record"
            )
    if n < MIN_SAMPLES:
        raise DataError(f"{src}: record too short: {n} samples, at least {MIN_SAMPLES} are needed")
    dt = np.diff(r.t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0))
        raise DataError(f"{src}: times must increase; t[{i + 1}] = {r.t[i + 1]} <= t[{i}] = {r.t[i]}")
    med = float(np.median(dt))
    gap = dt > 1.5 * med
    if gap.any() or np.any(dt < 0.5 * med):
        i = int(np.argmax(gap)) if gap.any() else int(np.argmax(dt < 0.5 * med))
        raise DataError(
            f"{src}: uneven sampling: step {dt[i]:.6g} s at t = {r.t[i]:.6g} s against a median "
            f"step {med:.6g} s (a gap or a duplicate); the analysis needs a fixed sample rate"
        )


def _constants(data: dict[str, Any], source: str) -> Constants:
    try:
        return Constants.model_validate(data)
    except ValidationError as err:
        lines = [f"{source}: invalid constants"]
        for e in err.errors():
            key = ".".join(str(p) for p in e["loc"])
            if e["type"] == "missing":
                lines.append(f"  {key}: missing; give it in the sidecar TOML or as --{key.replace('_', '-')}")
            elif e["type"] == "extra_forbidden":
                lines.append(f"  {key}: unknown key; allowed: {', '.join(Constants.model_fields)}")
            elif not key:  # a rule across keys: its message names them
                lines.append(f"  {e['msg'].removeprefix('Value error, ')}")
            else:
                lines.append(f"  {key}: {e['msg']} (got {e.get('input')!r})")
        raise DataError("\n".join(lines)) from None


def _sidecar(p: Path) -> tuple[Path, dict[str, Any]]:
    import tomllib

    sidecar = p.with_suffix(".toml")
    if not sidecar.is_file():
        return sidecar, {}
    try:
        return sidecar, tomllib.loads(sidecar.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise DataError(f"{sidecar}: not valid TOML: {err}") from None
    except UnicodeDecodeError as err:
        raise DataError(f"{sidecar}: not UTF-8 text (byte {err.start}); save it as UTF-8") from None


def load_csv(
    path: str | Path, overrides: dict[str, Any] | None = None, columns: dict[str, Any] | None = None
) -> Record:
    """A CSV from any rig, with its sidecar DATA.toml (constants, `[columns]`); `overrides`
    and `columns` (the CLI's) win over the sidecar's."""
    from vivrig.analysis.columns import column_map, scale

    p = Path(path)
    if not p.is_file():
        raise DataError(f"{p}: no such file")
    try:
        with p.open(encoding="utf-8") as fh:
            header = fh.readline().strip()
    except UnicodeDecodeError:
        raise DataError(f"{p}: not a text CSV file") from None
    sidecar, consts = _sidecar(p)
    where = str(sidecar if sidecar.is_file() else p)
    table = consts.pop("columns", {})
    if not isinstance(table, dict):
        raise DataError(
            f'{where}: columns: a table is needed, e.g. [columns] y = {{name = "y_mm", unit = "mm"}}'
        )
    cmap = column_map({**table, **(columns or {})}, where)
    names = [h.strip() for h in header.split(",")]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise DataError(f"{p}: column(s) {', '.join(twice)} appear more than once in the header {header!r}")
    mapped = cmap.columns()
    sources = [c.name for c in mapped.values()]
    shared = sorted({n for n in sources if sources.count(n) > 1})
    if shared:
        raise DataError(f"{where}: columns: {', '.join(shared)} is mapped to more than one channel")
    source_of = {
        ch: (mapped[ch].name if ch in mapped else ch) for ch in (*CHANNELS_REQUIRED, *CHANNELS_OPTIONAL)
    }
    for ch, col in mapped.items():
        if col.name not in names:
            raise DataError(
                f"{p}: columns.{ch} names column {col.name!r}, which the header lacks ({header!r})"
            )
    missing = [ch for ch in CHANNELS_REQUIRED if source_of[ch] not in names]
    if missing:
        raise DataError(
            f"{p}: missing column(s) {', '.join(missing)}; the header must name t,y,lift "
            f"(optional: {','.join(CHANNELS_OPTIONAL)}), or the sidecar's [columns] map them, got {header!r}"
        )
    channelish = [c for c in cmap.carry if c in source_of or c in sources]
    if channelish:
        raise DataError(
            f"{where}: columns.carry: {', '.join(channelish)} is a channel already read; carry other columns"
        )
    absent = [c for c in cmap.carry if c not in names]
    if absent:
        raise DataError(f"{p}: columns.carry names {', '.join(absent)}, which the header lacks")
    try:
        with warnings.catch_warnings():  # an empty file is named below, not warned about
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as err:
        raise DataError(f"{p}: malformed CSV data: {err}") from None
    if data.shape[0] == 0:
        raise DataError(f"{p}: a header and no data rows")
    if data.shape[1] != len(names):
        raise DataError(f"{p}: {data.shape[1]} columns of data but {len(names)} names in the header")
    consts.update({k: v for k, v in (overrides or {}).items() if v is not None})
    index = {n: i for i, n in enumerate(names)}
    cols = {}
    for ch, src in source_of.items():
        if src in index:
            factor = scale(ch, mapped[ch], where) if ch in mapped else 1.0
            cols[ch] = data[:, index[src]] * factor
    carried = {c: data[:, index[c]] for c in cmap.carry}
    constants = _constants(consts, where)
    if not constants.amplifier_stated:
        raise DataError(
            f"{where}: say how the load-cell forces were filtered. A charge amplifier's low-pass "
            "lags the force behind the motion, and that lag moves force from C_la into C_lv: at "
            "C_la ≈ −3, a 33 Hz 3rd-order amplifier at 0.5 Hz puts about 0.06 into C_lv, a quarter "
            "of its value at ζ = 0.01. Give amplifier_cutoff_hz and amplifier_order (the analysis "
            'then matches the lag), or amplifier = "none" if the forces were not low-passed or '
            "are already corrected (CLI: --amplifier-cutoff-hz and --amplifier-order, or --amplifier none)"
        )
    plausible_units(cols, constants, p, where)
    return Record(constants=constants, source=str(p), carried=carried, **cols)  # type: ignore[arg-type]


# what a towing-tank record's SI values can be: samples 10 µs to 0.2 s apart, motion within
# 5 D of its mean (the largest VIV responses reach 1.5–2 D)
SAMPLE_STEP_S = (1e-5, 0.2)
MAX_EXCURSION_D = 5.0


def plausible_units(cols: dict[str, np.ndarray], c: Constants, p: Path, where: str) -> None:
    """Refuse a CSV whose time or position, read as SI, cannot be a towing-tank run, and name the
    unit it most likely is: a time in ms (step 2.5 at 400 Hz) or a position in mm (A/D in the
    hundreds) once gave ω = 0.004 rad/s, C_m = 874 932 and A/D = 654 without a word."""
    t, y = cols["t"], cols["y"]
    if len(t) > 1:
        step = float(np.median(np.diff(t)))
        if not step > 0:
            raise DataError(f"{p}: t does not increase (its median step is {step:.4g}); t is time in seconds")
        if step < SAMPLE_STEP_S[0]:
            raise DataError(
                f"{p}: t's step is {step:.4g} s, a sample rate of {1 / step:.4g} Hz (allowed steps "
                f"{SAMPLE_STEP_S[0]:g}–{SAMPLE_STEP_S[1]:g} s); is t in seconds? State its unit in {where}: "
                '[columns] t = { name = "t", unit = "s" }'
            )
        if step > SAMPLE_STEP_S[1]:
            unit = "ms" if step * 1e-3 <= SAMPLE_STEP_S[1] else "a unit other than s"
            raise DataError(
                f"{p}: t looks like {unit}: its step is {step:.4g}, which in seconds is one sample every "
                f"{step:.4g} s (allowed {SAMPLE_STEP_S[0]:g}–{SAMPLE_STEP_S[1]:g} s); state its unit in "
                f'{where}: [columns] t = {{ name = "t", unit = "ms" }}'
            )
    if len(y):
        excursion = float(np.max(np.abs(y - np.mean(y)))) / c.D
        if excursion > MAX_EXCURSION_D:
            # the unit that puts the motion where VIV responses lie (up to about 2 D)
            scales = (("mm", 1e-3), ("cm", 1e-2))
            guess = next((u for u, f in scales if 1e-3 <= excursion * f <= 2.0), None)
            unit = f"y looks like {guess}" if guess else "y is not in metres"
            raise DataError(
                f"{p}: {unit}: it moves {excursion:.4g} D from its mean with D = {c.D:g} m (a cylinder "
                f"moves at most about 2 D; allowed <= {MAX_EXCURSION_D:g} D); state its unit in {where}: "
                f'[columns] y = {{ name = "y", unit = "{guess or "mm"}" }}'
            )


HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
# what h5py raises on damaged metadata or data, to be reported as the file's problem
H5_ERRORS = (OSError, RuntimeError, KeyError, ValueError, TypeError)


def _stored_eof(head: bytes) -> int | None:
    """The end-of-file address the superblock records (versions 2 and 3, which vivrig and
    libver="latest" write), or None for older superblocks."""
    if len(head) < 36 or head[8] < 2:
        return None
    return int.from_bytes(head[28:36], "little")


READ_TIMEOUT_S = 30.0  # a record being written, or left by a killed writer, is read within this


def _superblock(path: str | Path) -> bytes:
    """The file's first 48 bytes: signature, superblock version, flags, end of file."""
    try:
        with Path(path).open("rb") as fh:
            return fh.read(48)
    except OSError:
        return b""


def being_written(path: str | Path) -> bool:
    """True when the superblock says a writer has the file open, or had it when it was killed:
    such a file is read in SWMR mode, where HDF5 may retry damaged metadata without end."""
    head = _superblock(path)
    return head.startswith(HDF5_SIGNATURE) and len(head) > 11 and head[8] >= 2 and head[11] != 0


def _named(fn, path: str | Path, *args):
    """`fn(path, *args)`, with what h5py raises on damaged metadata or data named as the file's
    problem."""
    try:
        return fn(path, *args)
    except H5_ERRORS as err:
        raise DataError(f"{path}: damaged HDF5 record ({type(err).__name__}: {err})") from None


def _child(conn, fn, path, args) -> None:
    try:
        conn.send(("ok", _named(fn, path, *args)))
    except VivrigError as err:
        conn.send(("error", err))


def bounded_read(fn, path: str | Path, *args):
    """`fn(path, *args)` with damage named (a DataError), in a child process with a time limit
    where the file is read in SWMR mode (see `being_written`): a read that does not finish in
    `READ_TIMEOUT_S` is a named error, never a hang. A closed record is read in this process,
    with no such risk."""
    import multiprocessing as mp

    if not being_written(path) or "fork" not in mp.get_all_start_methods():
        return _named(fn, path, *args)
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, fn, path, args), daemon=True)
    proc.start()
    send.close()
    try:
        if not recv.poll(READ_TIMEOUT_S):
            raise DataError(
                f"{path}: reading did not finish within {READ_TIMEOUT_S:g} s; the record was left "
                "by a writer that is still running or was killed, and its metadata is damaged"
            )
        status, value = recv.recv()
    except EOFError:
        raise DataError(f"{path}: the reader stopped without an answer; the record is damaged") from None
    finally:
        proc.kill()
        proc.join()
        recv.close()
    if status == "error":
        raise value
    return value


def open_h5(path: str | Path):
    """Open a run record for reading, refusing files that are not complete vivrig records.

    A truncated file is refused from its superblock before HDF5 reads it (read in SWMR mode,
    HDF5 would retry past the end of a truncated file without end). A closed record opens
    normally, with every check HDF5 has; only a record whose writer is still running, or was
    killed, is opened in SWMR mode.
    """
    import h5py

    p = Path(path)
    long = [part for part in p.parts if len(part.encode("utf-8", "surrogateescape")) > 255]
    if long or "\0" in str(p):
        why = f"the name {long[0][:40]!r}… is longer than 255 bytes" if long else "a path cannot hold a NUL"
        raise DataError(f"{str(p)[:80]!r}: {why}")
    if not p.is_file():
        raise DataError(f"{p}: no such file")
    size = p.stat().st_size
    head = _superblock(p)
    if not head.startswith(HDF5_SIGNATURE):
        raise DataError(f"{p}: not a readable HDF5 run record (no HDF5 signature in its first bytes)")
    eof = _stored_eof(head)
    if eof is not None and eof > size:
        raise DataError(
            f"{p}: truncated: the file has {size} bytes of the {eof} its HDF5 superblock records "
            "(a copy or transfer cut short); it cannot be read as a run record"
        )
    try:
        f = h5py.File(p, "r")
    except OSError as err:
        if "already open for write" not in str(err):
            raise DataError(f"{p}: not a readable HDF5 run record ({err})") from None
        try:  # a record being written, or left by a killed writer: SWMR reads up to its last flush
            f = h5py.File(p, "r", swmr=True)
        except OSError as err2:
            raise DataError(f"{p}: not a readable HDF5 run record ({err2})") from None
    if "channels" not in f:
        f.close()
        raise DataError(f"{p}: no 'channels' group; not a vivrig run record")
    return f


def is_run_record(path: str | Path) -> bool:
    """True for an HDF5 file with a `channels` group: something vivrig may overwrite."""
    try:
        return bounded_read(_has_channels, path)
    except DataError:
        return False


def _has_channels(path: str | Path) -> bool:
    with open_h5(path):
        return True


def record_complete(path: str | Path) -> bool:
    """A record is complete when its writer sealed it (sample count, then the verdict, last),
    the verdict is valid, and every dataset holds the sealed count and reads back through its
    checksum."""
    if being_written(path):  # not sealed: its writer is running, or was killed
        return False
    try:
        with open_h5(path) as f:
            n = f.attrs.get("n_samples")
            if f.attrs.get("verdict") != "valid" or n is None:
                return False
            groups = [f["channels"], *([f["truth"]] if "truth" in f else [])]
            return all(len(g[k]) == n and g[k][...].size == n for g in groups for k in g)
    except (DataError, *H5_ERRORS):
        return False


def _pluck_release_s(config: Any, p: Path) -> float:
    """When a pluck record's hold force is gone: hold plus release, from its configuration."""
    try:
        pl = json.loads(config)["experiment"]["pluck"]
        return float(pl["hold_s"]) + float(pl["release_s"])
    except (TypeError, KeyError, ValueError, json.JSONDecodeError):
        raise DataError(f"{p}: a pluck record whose 'config' lacks pluck.hold_s and release_s") from None


def load_h5(path: str | Path, overrides: dict[str, float] | None = None) -> Record:
    """Read a run record (docs/run-format.md)."""
    return bounded_read(_read_h5, Path(path), overrides)


def _read_h5(p: Path, overrides: dict[str, float] | None) -> Record:
    with open_h5(p) as f:
        g = f["channels"]
        cols: dict[str, np.ndarray] = {}
        for name in (*CHANNELS_REQUIRED, *CHANNELS_OPTIONAL):
            if name in g:
                try:
                    cols[name] = np.asarray(g[name][...], dtype=float)
                except (OSError, TypeError, ValueError) as err:
                    why = (
                        "its Fletcher32 checksum fails: the data changed after they were written"
                        if "filter returned failure" in str(err)
                        else str(err)
                    )
                    raise DataError(f"{p}: channel '{name}' cannot be read ({why})") from None
            elif name in CHANNELS_REQUIRED:
                raise DataError(f"{p}: channel 'channels/{name}' is missing")
        attrs = {
            k: f.attrs[k]
            for k in ("constants", "mode", "verdict", "abort_reason", "config", "inline", "water_fidelity")
            if k in f.attrs
        }
    return record_from(cols, attrs, str(p), overrides)


def record_in_memory(channels: dict[str, np.ndarray], attrs: dict[str, Any], source: str) -> Record:
    """A record from a run's channels held in memory, keyed by record path (`channels/y`), and
    its record attributes: what `load_record` would read had the run been written to a file."""
    names = [n for n in (*CHANNELS_REQUIRED, *CHANNELS_OPTIONAL) if f"channels/{n}" in channels]
    return record_from({n: channels[f"channels/{n}"] for n in names}, attrs, source)


def json_table(attrs: Any, key: str, source: str) -> dict[str, Any]:
    """A root attribute that holds a JSON object (`constants`, `timing`, `inline`), as a dict;
    absent, an empty one. Anything else is a named error, never an AttributeError later."""
    text = attrs.get(key, "{}") or "{}"
    try:
        got = json.loads(text)
    except (TypeError, json.JSONDecodeError):
        raise DataError(f"{source}: root attribute '{key}' is not JSON") from None
    if not isinstance(got, dict):
        raise DataError(
            f"{source}: root attribute '{key}' is JSON of type {type(got).__name__}; allowed: an object "
            "({...}, docs/run-format.md)"
        )
    return got


def record_from(
    cols: dict[str, np.ndarray], attrs: dict[str, Any], source: str, overrides: dict[str, Any] | None = None
) -> Record:
    """A record from its channels and a run record's attributes (docs/run-format.md), as read
    from an HDF5 file or held in memory by a run's `ArraySink`."""
    n = min(len(c) for c in cols.values())
    cols = {k: v[:n] for k, v in cols.items()}  # a record cut short by a crash: common length
    consts = json_table(attrs, "constants", source)
    extra: dict[str, Any] = {
        k: attrs[k] for k in ("mode", "verdict", "abort_reason", "water_fidelity") if k in attrs
    }
    if "inline" in attrs:  # a two-axis run: the in-line structure's m*_x, ζ_x, ω_nx
        extra["inline"] = json_table(attrs, "inline", source)
    if extra.get("mode") == "pluck":
        extra["release_s"] = _pluck_release_s(attrs.get("config"), Path(source))
    consts.update({k: v for k, v in (overrides or {}).items() if v is not None})
    return Record(constants=_constants(consts, source), source=source, extra=extra, **cols)  # type: ignore[arg-type]


def load_record(
    path: str | Path, overrides: dict[str, Any] | None = None, columns: dict[str, Any] | None = None
) -> Record:
    """A run record (HDF5) or a lab's CSV with its sidecar; `columns` maps a CSV's columns."""
    p = Path(path)
    if p.suffix.lower() in (".h5", ".hdf5"):
        if columns:
            raise DataError(
                f"{p}: --column and --carry are for CSV files; a run record names its own channels"
            )
        return load_h5(p, overrides)
    if p.suffix.lower() == ".csv":
        return load_csv(p, overrides, columns)
    raise DataError(f"{p}: unknown file type '{p.suffix}'; allowed: .h5, .hdf5, .csv")
