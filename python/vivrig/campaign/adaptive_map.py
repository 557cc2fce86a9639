"""What an adaptive campaign leaves in its folder, rewritten after every round:

- map.nc: an xarray Dataset (NetCDF4 through h5netcdf): the posterior mean and standard
  deviation of the quantity on a grid over the parameters, P(trip) where trips were seen, every
  run that taught it (its point, value, status and order), and the goal's answer (the contour's
  vertices for a 2-D contour, the optimum for a maximum);
- map.json: the same map, coarser, for the monitor's campaign page;
- map.png (at the end): the mean with the runs numbered in the order taken and the contour, and
  the standard deviation.

Every file is written to a temporary name and renamed, so a reader never sees half of one.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from vivrig.campaign.learner import p_fail

if TYPE_CHECKING:
    from vivrig.campaign.adaptive import AdaptiveResult, Problem

MAP_NC, MAP_JSON, MAP_PNG = "map.nc", "map.json", "map.png"


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


def posterior(problem: Problem, res: AdaptiveResult, per_axis: int) -> dict[str, Any] | None:
    """The grid's axes and the posterior mean and σ (once there is a model) and P(trip) (once
    a run tripped) on it; None while there is neither."""
    from vivrig.campaign.adaptive import learned

    _, _, _, failed = learned(res.samples, problem)
    if res.gp is None and not failed.any():
        return None
    axes, G = problem.domain.grid(per_axis)
    shape = tuple(len(a) for a in axes)
    out: dict[str, Any] = {"axes": axes, "mean": None, "std": None, "p_trip": None}
    if res.gp is not None:
        mu, sd = res.gp.predict(G, return_std=True)
        out["mean"], out["std"] = mu.reshape(shape), sd.reshape(shape)
    if failed.any():
        out["p_trip"] = p_fail(res.clf, G, failed).reshape(shape)
    return out


def contour_vertices(axes: list[np.ndarray], mean: np.ndarray, level: float) -> np.ndarray:
    """The level set of a 2-D mean as (x, y) vertices, its lines separated by NaN rows
    (contourpy, matplotlib's own contouring)."""
    import contourpy

    lines = contourpy.contour_generator(axes[0], axes[1], mean.T).lines(level)
    segs = []
    for line in lines:
        segs += [np.asarray(line, float), np.full((1, 2), np.nan)]
    return np.vstack(segs) if segs else np.empty((0, 2))


def dataset(problem: Problem, res: AdaptiveResult):
    """The map as an xarray Dataset."""
    import xarray as xr

    spec = problem.spec
    post = posterior(problem, res, spec.grid)
    names = list(problem.domain.names)
    ds = xr.Dataset(attrs={
        "learn": spec.learn, "goal": spec.goal, "level": spec.level, "budget": spec.budget,
        "batch": spec.batch, "seed": spec.seed, "runs": len(res.samples), "stopped": res.stopped,
        "experiment": problem.experiment,
        "accuracy": res.accuracy[-1][1] if res.accuracy else np.nan,
        "accuracy_meaning": ACCURACY_MEANING[spec.goal],
    })  # fmt: skip
    if post is not None:
        coords = {n: (n, a) for n, a in zip(names, post["axes"], strict=True)}
        ds = ds.assign_coords(coords)
        if post["mean"] is not None:
            ds["mean"] = (names, post["mean"], {"long_name": f"posterior mean of {spec.learn}"})
            ds["std"] = (names, post["std"], {"long_name": f"posterior standard deviation of {spec.learn}"})
        if post["p_trip"] is not None:
            ds["p_trip"] = (names, post["p_trip"], {"long_name": "P(the run trips or gives no result)"})
        if spec.goal == "contour" and len(names) == 2 and post["mean"] is not None:
            v = contour_vertices(post["axes"], post["mean"], spec.level)
            for j, n in enumerate(names):
                ds[f"contour_{n}"] = (
                    "vertex",
                    v[:, j],
                    {"long_name": f"{spec.learn} = {spec.level:g} contour"},
                )
        if spec.goal == "maximum" and post["mean"] is not None:
            i = np.unravel_index(int(np.argmax(post["mean"])), post["mean"].shape)
            for n, a, k in zip(names, post["axes"], i, strict=True):
                ds.attrs[f"optimum_{n}"] = float(a[k])
            ds.attrs["optimum_value"] = float(post["mean"][i])
    for n in names:
        ds[f"run_{n}"] = ("run", np.array([s.point[n] for s in res.samples], float))
    ds["run_value"] = ("run", np.array([_v(problem, s.row) for s in res.samples], float))
    ds["run_status"] = (
        "run",
        np.array([s.row.get("status", "") for s in res.samples], dtype=object).astype(str),
    )
    ds["run_order"] = ("run", np.array([s.index + 1 for s in res.samples], int))
    ds["accuracy_runs"] = ("round", np.array([n for n, _ in res.accuracy], int))
    ds["accuracy_value"] = ("round", np.array([a for _, a in res.accuracy], float))
    return ds


ACCURACY_MEANING = {
    "map": "RMS posterior standard deviation over the domain, in the quantity's units",
    "contour": "expected fraction of the domain on the wrong side of the level",
    "maximum": "posterior standard deviation at the best mean",
}


def _v(problem: Problem, row: dict[str, Any]) -> float:
    v = problem.value(row)
    return np.nan if v is None else v


def write_outputs(out: Path, problem: Problem, res: AdaptiveResult, *, final: bool = False) -> None:
    """map.nc and map.json (and at the end map.png), each written atomically."""
    ds = dataset(problem, res)
    _atomic(out / MAP_NC, lambda p: ds.to_netcdf(p, engine="h5netcdf"))
    _atomic(out / MAP_JSON, lambda p: p.write_text(json.dumps(_page_view(problem, res))))
    if final and "mean" in ds:
        _atomic(out / MAP_PNG, lambda p: figure(ds).savefig(p, format="png", dpi=110))


def _page_view(problem: Problem, res: AdaptiveResult) -> dict[str, Any]:
    """The map for the monitor: the first two parameters (others at their mid-grid values),
    31 points an axis, the runs in order, the accuracy after each round."""
    spec = problem.spec
    post = posterior(problem, res, 31)
    view: dict[str, Any] = {
        "learn": spec.learn, "goal": spec.goal, "level": spec.level, "names": list(problem.domain.names[:2]),
        "runs": [{"order": s.index + 1, "point": s.point, "value": _json(_v(problem, s.row)),
                  "status": s.row.get("status", "")} for s in res.samples],
        "accuracy": [[n, a] for n, a in res.accuracy], "budget": spec.budget, "stopped": res.stopped,
    }  # fmt: skip
    if post is not None and post["mean"] is not None:
        mid = tuple(slice(None) if j < 2 else len(a) // 2 for j, a in enumerate(post["axes"]))
        view["axes"] = [a.tolist() for a in post["axes"][:2]]
        view["mean"] = np.asarray(post["mean"][mid]).tolist()
        view["std"] = np.asarray(post["std"][mid]).tolist()
    return view


def _json(v: float) -> float | None:
    return None if not np.isfinite(v) else float(v)


def figure(ds):
    """The mean (runs numbered in the order taken, the contour where asked) and σ."""
    from matplotlib.figure import Figure

    names = list(ds["mean"].dims)
    learn, goal = ds.attrs["learn"], ds.attrs["goal"]
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    axs = fig.subplots(1, 2)
    if len(names) == 1:
        x = ds[names[0]].values
        m, s = ds["mean"].values, ds["std"].values
        for ax, what in zip(axs, ("mean", "std"), strict=True):
            if what == "mean":
                ax.fill_between(x, m - 1.96 * s, m + 1.96 * s, alpha=0.25, label="95 % band")
                ax.plot(x, m, label="posterior mean")
                ax.scatter(
                    ds[f"run_{names[0]}"], ds["run_value"], c=ds["run_order"], cmap="viridis", zorder=3
                )
                ax.set_ylabel(learn)
                ax.legend()
            else:
                ax.plot(x, s)
                ax.set_ylabel(f"σ of {learn}")
            ax.set_xlabel(names[0])
        return fig
    a, b = names[0], names[1]
    sel = {n: ds[n].size // 2 for n in names[2:]}
    mean, std = ds["mean"].isel(sel).values, ds["std"].isel(sel).values
    for ax, field, title in ((axs[0], mean, f"{learn}: posterior mean"), (axs[1], std, f"σ of {learn}")):
        pc = ax.pcolormesh(ds[a].values, ds[b].values, field.T, shading="auto", cmap="viridis")
        fig.colorbar(pc, ax=ax)
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        ax.set_title(title)
        ax.plot(ds[f"run_{a}"], ds[f"run_{b}"], "w.", ms=4)
        if goal == "contour":
            ax.contour(ds[a].values, ds[b].values, mean.T, levels=[ds.attrs["level"]], colors="r")
    for xa, yb, k in zip(ds[f"run_{a}"].values, ds[f"run_{b}"].values, ds["run_order"].values, strict=True):
        axs[0].annotate(str(k), (xa, yb), fontsize=6, color="w", xytext=(2, 2), textcoords="offset points")
    return fig
