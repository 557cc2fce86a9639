"""The campaign catalog: one SQLite file in the campaign folder indexing every run.

Columns: hash (of the resolved configuration), name, sets, status (done, aborted,
no-steady-motion, failed), verdict, reason, path, summary (the analysis's mean and std of every
coefficient, JSON), wall time, and when it finished. Results export to CSV and Parquet, one row
per run with each set key and each coefficient's mean and std as columns.
"""

from __future__ import annotations

import csv
import json
import sqlite3
import time
from pathlib import Path
from typing import Any

from vivrig.errors import DataError

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    hash TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    sets TEXT NOT NULL,
    status TEXT NOT NULL,
    verdict TEXT,
    reason TEXT,
    path TEXT NOT NULL,
    summary TEXT NOT NULL,
    wall_s REAL,
    finished_at REAL
);
CREATE TABLE IF NOT EXISTS provenance (
    campaign_run_at TEXT NOT NULL,
    key TEXT NOT NULL,
    value TEXT NOT NULL
);
"""


class Catalog:
    """A campaign's SQLite catalog: one row per run (hash, name, set keys, status, verdict,
    reason, record path, summary), written only by the campaign's own process, and its
    provenance. Use as a context manager."""

    COLUMNS = (
        "hash",
        "name",
        "sets",
        "status",
        "verdict",
        "reason",
        "path",
        "summary",
        "wall_s",
        "finished_at",
    )

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.db = sqlite3.connect(self.path)
            self.db.executescript(SCHEMA)
            cols = tuple(r[1] for r in self.db.execute("PRAGMA table_info(runs)"))
        except sqlite3.DatabaseError as err:
            raise DataError(f"{self.path}: not a usable campaign catalog ({err})") from None
        if cols != self.COLUMNS:
            self.db.close()
            raise DataError(
                f"{self.path}: not a vivrig campaign catalog: table 'runs' has columns {', '.join(cols)}; "
                f"expected {', '.join(self.COLUMNS)}"
            )

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> Catalog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def record(self, row: dict[str, Any]) -> None:
        """Insert or replace a run's row and commit at once: a crash loses nothing finished."""
        self.db.execute(
            "INSERT OR REPLACE INTO runs VALUES (?,?,?,?,?,?,?,?,?,?)",
            (
                row["hash"],
                row["name"],
                json.dumps(row["sets"]),
                row["status"],
                row.get("verdict"),
                row.get("reason"),
                row["path"],
                json.dumps(row.get("summary", {})),
                row.get("wall_s"),
                time.time(),
            ),
        )
        self.db.commit()

    def add_provenance(self, prov: dict[str, str]) -> None:
        """What ran the campaign, once per `campaign run` (a resumed campaign has several)."""
        at = prov.get("date_utc", "")
        self.db.executemany(
            "INSERT INTO provenance VALUES (?,?,?)", [(at, k, str(v)) for k, v in prov.items()]
        )
        self.db.commit()

    def provenance(self) -> list[dict[str, str]]:
        out: dict[str, dict[str, str]] = {}
        for at, k, v in self.db.execute("SELECT campaign_run_at, key, value FROM provenance ORDER BY rowid"):
            out.setdefault(at, {})[k] = v
        return list(out.values())

    def get(self, key: str) -> dict[str, Any] | None:
        cur = self.db.execute("SELECT * FROM runs WHERE hash = ?", (key,))
        r = cur.fetchone()
        return self._row(cur, r) if r else None

    def rows(self) -> list[dict[str, Any]]:
        cur = self.db.execute("SELECT * FROM runs ORDER BY name")
        return [self._row(cur, r) for r in cur.fetchall()]

    def _row(self, cur, r) -> dict[str, Any]:
        d = dict(zip([c[0] for c in cur.description], r, strict=True))
        try:
            d["sets"] = json.loads(d["sets"])
            d["summary"] = json.loads(d["summary"])
        except (TypeError, json.JSONDecodeError):
            raise DataError(
                f"{self.path}: run {d.get('name')!r} has a damaged row (sets or summary is not JSON)"
            ) from None
        if not isinstance(d["sets"], list) or not isinstance(d["summary"], dict):
            raise DataError(
                f"{self.path}: run {d.get('name')!r} has a damaged row (sets or summary of the wrong shape)"
            )
        return d

    def table(self) -> list[dict[str, Any]]:
        """Flat rows: run identity, each `--set` key, each coefficient's mean and std."""
        return [flat_row(r) for r in self.rows()]

    def export_csv(self, path: str | Path) -> Path:
        rows = self.table()
        cols = _columns(rows)
        with Path(path).open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols)
            w.writeheader()
            for r in rows:
                w.writerow(r)
        return Path(path)

    def export_parquet(self, path: str | Path) -> Path:
        import pyarrow as pa
        import pyarrow.parquet as pq

        rows = self.table()
        cols = _columns(rows)
        data = {c: [r.get(c) for r in rows] for c in cols}
        # a column mixing numbers and words (a set key given both ways) is stored as text
        arrays = {}
        for c, vals in data.items():
            try:
                arrays[c] = pa.array(vals)
            except (pa.ArrowInvalid, pa.ArrowTypeError):
                arrays[c] = pa.array([None if v is None else str(v) for v in vals])
        pq.write_table(pa.table(arrays), path)
        return Path(path)


IDENTITY = ("name", "hash", "status", "verdict", "reason", "path")


def flat_row(r: dict[str, Any]) -> dict[str, Any]:
    """A run's row with each `--set` key and each coefficient's mean and std as columns; a set
    key that would shadow an identity column is prefixed `set.`."""
    flat: dict[str, Any] = {k: r.get(k) for k in IDENTITY}
    for s in r["sets"]:
        k, _, v = s.partition("=")
        k = k.strip()
        flat[f"set.{k}" if k in IDENTITY else k] = _number(v)
    for k, (m, sd) in r.get("summary", {}).items():
        flat[k], flat[f"{k}_std"] = m, sd
    return flat


def _number(v: str) -> Any:
    try:
        return float(v)
    except ValueError:
        return v


def _columns(rows: list[dict[str, Any]]) -> list[str]:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    return cols
