"""The notebook-first API: the verbs `import vivrig` exposes.

>>> import vivrig
>>> d = vivrig.design_for(m_star=4, zeta_c=0.02, omega_n=5, compensation="auto")
>>> run = vivrig.run("vcta/pluck.toml", mode="free", duration_s=30)
>>> res = vivrig.analyze(run)

Experiments come from a TOML file, a shipped example's name (`vivrig.shipped.names()`) or a
plain dict, with keyword updates on top (`structure={"zeta_c": 0.02}` or
`updates={"structure.zeta_c": 0.02}`); they are checked as the CLI checks them, and a bad key
is a `ConfigError` that names it. A run returns its data in memory and writes an HDF5 record
only when given `out`. Nothing here draws or changes matplotlib's backend.

The verbs are `design_for`, `experiment`, `run`, `analyze`, `load_record` and `run_campaign`:
`vivrig.design` and `vivrig.campaign` are the subpackages they use.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vivrig.errors import ConfigError

PathLike = str | Path


def design_for(
    m_star: float,
    zeta_c: float,
    omega_n: float,
    *,
    rig: Any = None,
    compensation: str = "none",
    allow_unstable_controller: bool = False,
):
    """Design the controller for a simulated structure and predict its fidelity.

    Parameters
    ----------
    m_star
        Mass ratio m* = M/(ρ∇) of the simulated structure [–].
    zeta_c
        Commanded damping ratio ζ_c [–], > 0 unless `allow_unstable_controller`.
    omega_n
        Natural frequency ω_n of the simulated structure in vacuum [rad/s].
    rig
        A `vivrig.config.Rig`, a rig TOML path, or None for the built-in reference rig.
    compensation
        ``"none"`` (the paper's Eq. 29), ``"lead"``, ``"filter-cutoff"`` or ``"auto"``.
    allow_unstable_controller
        Accept a controller pole outside the unit circle when the closed loop is stable, as
        the paper ran ζ_c = 0 (docs/design.md, "Refusals").

    Returns
    -------
    vivrig.design.Design
        Controller, margins, prediction; shows itself as a table in a notebook.

    Examples
    --------
    >>> d = vivrig.design_for(m_star=4, zeta_c=0.02, omega_n=5)
    >>> d.stable, d.controller_radius < 1.0
    (True, True)
    >>> vivrig.design_for(m_star=4, zeta_c=0.02, omega_n=5, compensation="lag")
    Traceback (most recent call last):
    vivrig.errors.ConfigError: compensation 'lag': allowed none, lead, filter-cutoff, auto
    """
    from vivrig.choices import Compensation
    from vivrig.design import design_controller, from_nondimensional

    if compensation not in {c.value for c in Compensation}:
        allowed = ", ".join(c.value for c in Compensation)
        raise ConfigError(f"compensation {compensation!r}: allowed {allowed}")
    r = _rig(rig)
    st = from_nondimensional(r, m_star, zeta_c, omega_n)
    return design_controller(r, st, compensation, allow_unstable_controller=allow_unstable_controller)


def experiment(source: PathLike | Mapping[str, Any] = "vcta/pluck.toml", /, updates=None, **keys):
    """A checked run request: an experiment file, a shipped example or a dict, with updates.

    Parameters
    ----------
    source
        A TOML path; a shipped example's name such as ``"vcta/free.toml"``; or the experiment
        as a dict (its ``rig`` relative to the working directory, the reference rig if absent).
    updates
        Dotted keys and typed values, ``{"structure.zeta_c": 0.02}`` (SI units, as in the
        file: docs/config.md).
    **keys
        Top-level keys, tables as dicts: ``mode="free"``, ``duration_s=30`` [s],
        ``structure={"omega_n": 4.0}`` [rad/s].

    Returns
    -------
    vivrig.runtime.experiment.RunRequest

    Examples
    --------
    >>> req = vivrig.experiment("vcta/free.toml", structure={"omega_n": 4.0}, duration_s=30)
    >>> req.exp.mode, req.exp.structure.omega_n, req.exp.duration_s
    ('free', 4.0, 30.0)
    >>> vivrig.experiment("vcta/free.toml", structure={"zeta": 0.02})
    Traceback (most recent call last):
    vivrig.errors.ConfigError: ...structure.zeta: unknown key; did you mean zeta_c?...
    """
    from vivrig.runtime.experiment import RunRequest, load_experiment

    dotted = {**_dotted(keys), **dict(updates or {})}
    if isinstance(source, Mapping):
        from vivrig.config import read_toml, reference_rig_path

        data = dict(source)
        rig_path = Path(data.setdefault("rig", str(reference_rig_path()))).resolve()
        req = RunRequest(data, "<dict>", read_toml(rig_path), str(rig_path))
        return req.with_updates(dotted) if dotted else req
    return load_experiment(_experiment_path(source), updates=dotted)


@dataclass
class RunData:
    """One run's samples in memory, its verdict and timing: what `vivrig.run` returns."""

    channels: dict[str, np.ndarray]  # by record path, "channels/y", "truth/y_c", …
    units: dict[str, str]
    attrs: dict[str, Any]
    verdict: str
    reason: str
    timing: dict[str, Any]
    path: Path | None

    def __getitem__(self, name: str) -> np.ndarray:
        """A channel by its name (``"y"``) or record path (``"truth/y_c"``)."""
        for key in (name, f"channels/{name}"):
            if key in self.channels:
                return self.channels[key]
        raise KeyError(f"{name}: no such channel; there are: {', '.join(self.channels)}")

    def frame(self):
        """Every channel as one pandas DataFrame indexed by t [s]."""
        import pandas as pd

        cols = {k.split("/", 1)[1] if k.startswith("channels/") else k: v for k, v in self.channels.items()}
        t = cols.pop("t")
        return pd.DataFrame(cols, index=pd.Index(t, name="t"))

    def record(self):
        """The run as an analysis record (`vivrig.analysis.Record`), as `load_record` would read
        it from the HDF5 file."""
        from vivrig.analysis.record import record_in_memory

        source = str(self.path or "<run in memory>")
        return record_in_memory(self.channels, {**self.attrs, "verdict": self.verdict}, source)

    def plot(self, channels: tuple[str, ...] = ("y", "lift", "v_cmd")):
        """Channels of the run against time, one axis each, with units: a matplotlib Figure
        of its own (the notebook's backend is left alone). `channels` by name or record path."""
        from vivrig.report.notebook_plots import run_figure

        for name in channels:
            self[name]  # an unknown channel is a KeyError naming the ones there are
        return run_figure(self.channels, self.units, channels, repr(self))

    def __repr__(self) -> str:
        t = self.channels["channels/t"]
        span = f"{t[-1]:.1f} s" if len(t) else "empty"
        return f"RunData({self.attrs.get('mode')!r}, {len(t)} samples, {span}, verdict={self.verdict!r})"

    def _repr_html_(self) -> str:
        from vivrig.reprs import html_table

        t = self.channels["channels/t"]
        rows = [
            ("mode", str(self.attrs.get("mode", ""))),
            ("verdict", self.verdict + (f": {self.reason}" if self.reason else "")),
            ("samples", f"{len(t)} over {t[-1] if len(t) else 0:.2f} s"),
            ("record", str(self.path) if self.path else "in memory only"),
        ]
        for name in ("y", "lift", "v_cmd"):
            v = self[name]
            if len(v):
                rows.append(
                    (f"{name} range", f"{v.min():.4g} … {v.max():.4g} {self.units[f'channels/{name}']}")
                )
        return html_table("vivrig run", rows)


def run(
    source: Any = "vcta/pluck.toml",
    /,
    out: PathLike | None = None,
    *,
    progress: Callable[[float], None] | None = None,
    updates=None,
    **keys,
) -> RunData:
    """Run an experiment on the digital twin in simulated time and keep its data in memory.

    Parameters
    ----------
    source
        What `experiment` takes, or a request it returned.
    out
        Also write the HDF5 run record here (docs/run-format.md).
    progress
        Called with the simulated time [s] as the run goes.
    updates
        Dotted keys and typed values, as for `experiment`: ``{"structure.zeta_c": 0.02}``.
    **keys
        Top-level keys, tables as dicts, as for `experiment`: ``duration_s=30`` [s],
        ``structure={"omega_n": 4.0}`` [rad/s].

    Returns
    -------
    RunData
        Channels by record path, units, verdict and timing; `plot()` draws them.

    Examples
    --------
    >>> r = vivrig.run("vcta/pluck.toml", duration_s=10)
    >>> r.verdict, len(r["y"]), r.units["channels/y"]
    ('valid', 4001, 'm')
    """
    from vivrig.runtime.experiment import RunRequest
    from vivrig.runtime.run import execute
    from vivrig.runtime.sinks import ArraySink

    req = source if isinstance(source, RunRequest) else experiment(source, updates=updates, **keys)
    if isinstance(source, RunRequest) and (keys or updates):
        req = req.with_updates({**_dotted(keys), **dict(updates or {})})
    sink = ArraySink()
    res = execute(req, out, sinks=[sink], progress=progress)
    data = sink.data
    return RunData(
        channels={c.key: data[:, c.column].copy() for c in sink.channels},
        units={c.key: c.unit for c in sink.channels},
        attrs=dict(sink.attrs),
        verdict=res.verdict,
        reason=res.abort_reason,
        timing=res.timing,
        path=res.path,
    )


def analyze(data: Any, **options):
    """Force coefficients per oscillation cycle (the paper's Eqs. 1–7); for a pluck record, its
    free decay, as `vivrig analyze` gives them.

    Parameters
    ----------
    data
        A `RunData`, a `vivrig.analysis.Record`, or a path to a run record (.h5) or a lab's
        CSV with its sidecar.
    **options
        Fields of `vivrig.analysis.Options`: ``skip_s``, ``min_cycles``, ``cutoff_hz``,
        ``force_channel``, ``end_mass_fraction``.

    Returns
    -------
    vivrig.analysis.Analysis
        Per-cycle table (`cycles_frame()`), summary (`summary_frame()`), notes, figures
        (`plot()`, `plot_cycles()`).
    vivrig.analysis.Decay
        For a pluck record: ζ by logarithmic decrement, ω_d and the backbone (`plot()`), after
        the release (and after ``skip_s``, the one option a decay takes).

    Examples
    --------
    >>> free = vivrig.run("vcta/free.toml", duration_s=60, structure={"omega_n": 4.0})
    >>> a = vivrig.analyze(free)
    >>> 1.0 < a.summary["A_D"][0] < 1.3, a.summary["C_lv"][0] > 0  # lock-in: the fluid drives it
    (True, True)
    >>> decay = vivrig.analyze(vivrig.run("vcta/pluck.toml", duration_s=20))
    >>> decay.cycles > 5 and 0 < decay.zeta < 0.1
    True
    """
    from dataclasses import fields

    from vivrig.analysis import Options, Record, load_record
    from vivrig.analysis import analyze as per_cycle

    allowed = {f.name for f in fields(Options)}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ConfigError(
            f"analyze: unknown option(s) {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}"
        )
    if isinstance(data, RunData):
        rec = data.record()
    elif isinstance(data, Record):
        rec = data
    else:
        rec = load_record(data)
    if rec.extra.get("mode") == "pluck":  # a free decay: no steady forcing for Eq. 7
        from vivrig.analysis import analyze_decay

        if set(options) - {"skip_s"}:
            raise ConfigError(f"analyze: a pluck record takes only skip_s; got {', '.join(sorted(options))}")
        return analyze_decay(rec, after_s=max(rec.extra["release_s"], options.get("skip_s", 0.0)))
    return per_cycle(rec, Options(**options))


def load_record(path: PathLike):
    """A run record (HDF5) or a lab's CSV with its sidecar, as a `vivrig.analysis.Record`.

    Parameters
    ----------
    path
        The record (``.h5``, docs/run-format.md) or the CSV (docs/analysis.md).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> r = vivrig.run("vcta/pluck.toml", folder / "pluck.h5", duration_s=10)
    >>> rec = vivrig.load_record(folder / "pluck.h5")
    >>> len(rec.t) == len(r["t"]), float(rec.y[-1]) == float(r["y"][-1])
    (True, True)
    >>> vivrig.load_record(folder / "nothere.h5")
    Traceback (most recent call last):
    vivrig.errors.DataError: ...nothere.h5...
    """
    from vivrig.analysis import load_record as load

    return load(path)


def run_campaign(path: PathLike, out: PathLike | None = None, *, workers: int = 1):
    """Run a campaign file (docs/campaigns.md) and return one row per run as a DataFrame.

    Parameters
    ----------
    path
        The campaign TOML, or a shipped one's name (``"vcta/campaign.toml"``).
    out
        Its folder (catalog and records); by default beside the file, as `vivrig campaign run`.
    workers
        Local worker processes [processes], ≥ 1.

    Returns
    -------
    pandas.DataFrame
        One row per run: name, status, verdict, reason, record path, the matrix keys, and each
        summary quantity with its ``_std``. Runs already complete in the folder are kept; a
        failed run is a row with its reason, never an exception. For an ``[adaptive]``
        campaign, the runs its Gaussian process chose, in the order taken; the map is then in
        the folder's ``map.nc`` (``xarray.open_dataset(folder / "map.nc")``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> free = vivrig.shipped.example("vcta/free.toml")
    >>> lines = ['name = "two"', f'experiment = "{free}"', 'set = ["duration_s=60"]',
    ...          '[matrix]', '"structure.omega_n" = [4.0, 4.5]']
    >>> _ = (folder / "two.toml").write_text(chr(10).join(lines))
    >>> df = vivrig.run_campaign(folder / "two.toml")
    >>> list(df["status"]), sorted(df["structure.omega_n"])
    (['done', 'done'], [4.0, 4.5])
    """
    import pandas as pd

    from vivrig.campaign import load_campaign, make_executor, run_jobs
    from vivrig.campaign.catalog import flat_row

    p = _experiment_path(path)
    spec, jobs = load_campaign(p)
    folder = Path(out) if out is not None else p.with_suffix("")
    ex = make_executor(None, workers, None)
    if spec.adaptive is not None:  # the runs its GP chose, in the order taken; the map in map.nc
        from vivrig.campaign import load_adaptive, run_adaptive

        res = run_adaptive(load_adaptive(p)[1], folder, ex, inputs={"campaign": p})
        rows = [s.row for s in res.samples]
    else:
        rows = run_jobs(jobs, folder, ex, inputs={"campaign": p})
    return pd.DataFrame([flat_row(r) for r in rows])


def _rig(rig: Any):
    from vivrig.config import Rig, load_rig, reference_rig

    if rig is None:
        return reference_rig()
    if isinstance(rig, Rig):
        return rig
    return load_rig(Path(rig))


def _experiment_path(source: PathLike) -> Path:
    from vivrig.shipped import find

    if not isinstance(source, str | Path):
        raise ConfigError(
            f"experiment: {type(source).__name__} given; allowed a TOML path, a shipped example's "
            "name, a dict or a run request"
        )

    p = find(source)
    if not p.is_file():
        from vivrig.shipped import did_you_mean

        hint = did_you_mean(source) or " (see vivrig.shipped)"
        raise ConfigError(f"{source}: no such experiment file, nor a shipped example{hint}")
    return p


def _dotted(keys: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in keys.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_dotted(v, f"{key}."))
        else:
            out[key] = v
    return out
