"""A lab's CSV columns onto vivrig's channels: names and units, from the sidecar's
`[columns]` table or the CLI's `--column`.

    [columns]
    t = "time_s"                                 # a name alone: already SI
    y = { name = "y_mm", unit = "mm" }
    lift = { name = "lift_kN", unit = "kN" }
    carry = ["water_temp_C"]                     # other columns, averaged per cycle in the output

Every channel is converted to SI on reading; a unit that does not fit the channel is refused
with the units allowed.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from vivrig.analysis.record import CHANNELS_OPTIONAL, CHANNELS_REQUIRED
from vivrig.errors import DataError
from vivrig.runtime.channels import CHANNELS

UNITS = {
    "time": {"s": 1.0, "ms": 1e-3},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6},
    "force": {"N": 1.0, "kN": 1e3, "mN": 1e-3},
    "speed": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
}
# each channel the analysis reads, by the quantity its unit in the channel table measures
QUANTITY = {"s": "time", "m": "length", "N": "force", "m/s": "speed"}
KIND = {
    c.name: QUANTITY[c.unit]
    for c in CHANNELS
    if c.group == "channels" and c.name in (*CHANNELS_REQUIRED, *CHANNELS_OPTIONAL) and c.unit in QUANTITY
}


class Column(BaseModel):
    """One of a lab's CSV columns: its name and, where it is not SI, its unit."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    name: str = Field(min_length=1)
    unit: str | None = None


class _ColumnMap(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
    carry: list[str] = Field(default_factory=list)

    def columns(self) -> dict[str, Column]:
        out = {}
        for ch in KIND:
            v = getattr(self, ch)
            if v is not None:
                out[ch] = Column(name=v) if isinstance(v, str) else v
        return out


# vivrig channel → the lab's column (and its unit), one field per channel of `KIND`; `carry`:
# other columns to keep
ColumnMap = create_model(
    "ColumnMap",
    __base__=_ColumnMap,
    __doc__="vivrig channel → the lab's column (and its unit); `carry`: other columns to keep.",
    **dict[str, Any]({ch: (str | Column | None, None) for ch in KIND}),
)


def column_map(data: Any, where: str) -> ColumnMap:
    """Check a sidecar's or the CLI's `[columns]` table; a bad entry is a `DataError` that names
    it and what is allowed (`where` names the file)."""
    try:
        return ColumnMap.model_validate(data or {})
    except ValidationError as err:
        lines = [f"{where}: invalid [columns] table"]
        for e in err.errors():
            key = ".".join(str(p) for p in e["loc"])
            extra = f"; allowed: {', '.join((*KIND, 'carry'))}" if e["type"] == "extra_forbidden" else ""
            lines.append(f"  columns.{key}: {e['msg']}{extra}")
        raise DataError("\n".join(lines)) from None


def parse_cli(columns: list[str], carry: list[str]) -> dict[str, Any]:
    """`--column y=y_mm:mm` and `--carry NAME` as a `[columns]` table."""
    out: dict[str, Any] = {}
    for item in columns:
        ch, sep, rest = item.partition("=")
        if not sep or not rest:
            raise DataError(f"--column {item!r}: expected CHANNEL=NAME or CHANNEL=NAME:UNIT, e.g. y=y_mm:mm")
        name, _, unit = rest.partition(":")
        out[ch.strip()] = {"name": name.strip(), "unit": unit.strip()} if unit else name.strip()
    if carry:
        out["carry"] = list(carry)
    return out


def scale(channel: str, col: Column, where: str) -> float:
    """Factor from the lab's unit to SI for this channel."""
    if col.unit is None:
        return 1.0
    allowed = UNITS[KIND[channel]]
    if col.unit not in allowed:
        raise DataError(
            f"{where}: columns.{channel}: unit {col.unit!r} is not a {KIND[channel]} unit; "
            f"allowed: {', '.join(allowed)}"
        )
    return allowed[col.unit]
