"""A campaign's progress for the monitor, read from its folder: the plan the runner wrote, the
catalog, the rows workers left, and the records being written. Nothing is ever written here,
so watching a campaign cannot disturb it."""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path
from typing import Any

from vivrig.campaign.runner import CATALOG, PLAN
from vivrig.errors import DataError


def campaign_status(folder: Path) -> dict[str, Any]:
    """Runs done, failed (with reasons), running and left, and an estimate of the time left."""
    plan_file = folder / PLAN
    if not plan_file.is_file():
        raise DataError(
            f"{folder}: no {PLAN}; is it a campaign folder (vivrig campaign run … --out {folder})?"
        )
    plan = json.loads(plan_file.read_text())
    rows = {r["hash"]: r for r in _catalog_rows(folder / CATALOG)}
    for f in (folder / "runs").glob("*.row.json"):  # landed, perhaps not yet catalogued
        try:
            r = json.loads(f.read_text())
            rows.setdefault(r["hash"], r)
        except (json.JSONDecodeError, KeyError, OSError):
            continue
    runs, counts = [], {"done": 0, "failed": 0, "running": 0, "left": 0}
    for p in plan["runs"]:
        r = rows.get(p["hash"])
        if r is None and p["hash"].startswith("to-choose-"):  # an adaptive campaign's budget left
            counts["left"] += 1
            continue
        if r is None:
            state = "running" if (folder / "runs" / f"{p['hash']}.h5").exists() else "left"
        else:
            state = "failed" if r.get("status") == "failed" else "done"
        counts[state] += 1
        summary = (r or {}).get("summary") or {}
        runs.append({
            "hash": p["hash"], "name": p["name"], "state": state,
            "status": (r or {}).get("status", state), "reason": (r or {}).get("reason", ""),
            "A_D": _mean(summary.get("A_D")), "C_lv": _mean(summary.get("C_lv")),
            "record": (r or {}).get("path") or "", "wall_s": (r or {}).get("wall_s"),
        })  # fmt: skip
    finished = counts["done"] + counts["failed"]
    elapsed = time.time() - float(plan.get("started_at", time.time()))
    remaining = counts["left"] + counts["running"]
    eta = elapsed / finished * remaining if finished and remaining else (0.0 if not remaining else None)
    return {"folder": str(folder), "total": len(plan["runs"]), **counts, "eta_s": eta, "runs": runs,
            "adaptive": _adaptive_map(folder)}  # fmt: skip


def _adaptive_map(folder: Path) -> dict[str, Any] | None:
    """An adaptive campaign's map.json (written atomically after each round), or None."""
    from vivrig.campaign.adaptive_map import MAP_JSON

    try:
        return json.loads((folder / MAP_JSON).read_text())
    except (OSError, json.JSONDecodeError):
        return None


def _mean(pair: Any) -> float | None:
    return float(pair[0]) if isinstance(pair, list | tuple) and pair and pair[0] == pair[0] else None


def _catalog_rows(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1.0) as db:
            cur = db.execute("SELECT hash, name, status, reason, path, summary, wall_s FROM runs")
            out = []
            for h, name, status, reason, rpath, summary, wall in cur.fetchall():
                try:
                    s = json.loads(summary)
                except (TypeError, json.JSONDecodeError):
                    s = {}
                out.append({"hash": h, "name": name, "status": status, "reason": reason, "path": rpath,
                            "summary": s, "wall_s": wall})  # fmt: skip
            return out
    except sqlite3.Error:
        return []  # the campaign is committing: next poll
