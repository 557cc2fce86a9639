"""EtherCAT SubDevice Information (ESI) files (ETG.2000): the XML a device's maker ships with
its identity, its sync managers and its PDOs with their default assignment, as TwinCAT and
other MainDevices read them. vivrig takes from one the identity a rig file's SubDevice must
show, the PDOs it offers (fixed or not) and those assigned by default; the emulator can
present what one describes (docs/bus.md, "ESI files")."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from vivrig.errors import ConfigError


@dataclass(frozen=True)
class EsiEntry:
    """One entry of a PDO as the ESI lists it: the object (index, subindex), its size in bits
    and its name."""

    index: int
    sub: int
    bits: int
    name: str

    @property
    def mapping(self) -> int:
        """The entry as a mapping object holds it: index << 16 | subindex << 8 | bits."""
        return (self.index << 16) | (self.sub << 8) | self.bits


@dataclass(frozen=True)
class EsiPdo:
    """A PDO the device offers: its mapping object's index, its name, where it is assigned by
    default, whether its mapping is fixed, and its entries in order."""

    index: int
    name: str
    #: the sync manager it is assigned to by default (2 outputs, 3 inputs), or None
    sm: int | None
    fixed: bool
    entries: tuple[EsiEntry, ...]


@dataclass(frozen=True)
class EsiDevice:
    """A device as its ESI file (ETG.2000) describes it: identity, names, and the PDOs it
    offers for outputs (`rx`) and inputs (`tx`)."""

    source: str
    vendor: int
    product: int
    revision: int
    name: str
    order: str
    rx: tuple[EsiPdo, ...] = field(default=())
    tx: tuple[EsiPdo, ...] = field(default=())

    @property
    def fixed(self) -> bool:
        """Whether every PDO is fixed: the device cannot be remapped."""
        return all(p.fixed for p in (*self.rx, *self.tx))

    def assigned(self, direction: str) -> tuple[EsiPdo, ...]:
        """The PDOs assigned by default, outputs (`rx`) or inputs (`tx`)."""
        return tuple(p for p in (self.rx if direction == "rx" else self.tx) if p.sm is not None)


def _number(text: str | None, where: str, source: str) -> int:
    """An ESI number: decimal, or hexadecimal as `#x1A00`."""
    t = (text or "").strip()
    try:
        return int(t[2:], 16) if t.lower().startswith("#x") else int(t)
    except ValueError:
        raise ConfigError(f"{source}: {where} = {t!r}: allowed a number, decimal or #x hexadecimal") from None


def _child(el: ET.Element, tag: str, where: str, source: str) -> ET.Element:
    found = el.find(tag)
    if found is None:
        raise ConfigError(f"{source}: {where} has no <{tag}>")
    return found


def _pdo(el: ET.Element, kind: str, source: str) -> EsiPdo:
    index = _number(_child(el, "Index", f"a <{kind}>", source).text, f"<{kind}><Index>", source)
    where = f"<{kind}> {index:#06x}"
    entries = []
    for e in el.findall("Entry"):
        ei = _number(_child(e, "Index", f"{where} <Entry>", source).text, f"{where} <Entry><Index>", source)
        bits = _number(
            _child(e, "BitLen", f"{where} <Entry>", source).text, f"{where} <Entry><BitLen>", source
        )
        sub_el = e.find("SubIndex")
        sub = _number(sub_el.text, f"{where} <Entry><SubIndex>", source) if sub_el is not None else 0
        if not (0 <= ei <= 0xFFFF and 0 <= sub <= 0xFF and 0 < bits <= 64):
            raise ConfigError(f"{source}: {where}: entry {ei:#06x}:{sub} of {bits} bits is out of range")
        entries.append(EsiEntry(ei, sub, bits, (e.findtext("Name") or "").strip()))
    sm = el.get("Sm")
    return EsiPdo(
        index=index,
        name=(el.findtext("Name") or "").strip(),
        sm=_number(sm, f"{where} Sm", source) if sm is not None else None,
        fixed=el.get("Fixed", "0").strip().lower() in ("1", "true"),
        entries=tuple(entries),
    )


def read_esi(path: str | Path, product: int | None = None) -> EsiDevice:
    """The device an ESI file describes; where it describes several, the one with `product`
    (an error lists them when that is not given or not there). Errors name the file and the
    element."""
    source = str(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise ConfigError(f"{source}: no such ESI file") from None
    except ET.ParseError as e:
        raise ConfigError(f"{source}: not a well-formed ESI (XML) file: {e}") from None
    if root.tag != "EtherCATInfo":
        raise ConfigError(f"{source}: the root element is <{root.tag}>; an ESI file's is <EtherCATInfo>")
    vendor = _number(root.findtext("Vendor/Id"), "<Vendor><Id>", source)
    devices = root.findall("Descriptions/Devices/Device")
    if not devices:
        raise ConfigError(f"{source}: no <Descriptions><Devices><Device>")
    parsed = []
    for d in devices:
        t = _child(d, "Type", "a <Device>", source)
        code = _number(t.get("ProductCode"), "<Type> ProductCode", source)
        parsed.append((code, d, t))
    if product is None and len(parsed) > 1:
        codes = ", ".join(f"{c:#010x}" for c, _, _ in parsed)
        raise ConfigError(f"{source}: describes {len(parsed)} devices ({codes}); name the product")
    chosen = [p for p in parsed if product is None or p[0] == product]
    if not chosen:
        codes = ", ".join(f"{c:#010x}" for c, _, _ in parsed)
        raise ConfigError(f"{source}: no device with product {product:#010x}; it describes {codes}")
    code, d, t = chosen[0]
    return EsiDevice(
        source=source,
        vendor=vendor,
        product=code,
        revision=_number(t.get("RevisionNo", "0"), "<Type> RevisionNo", source),
        name=(d.findtext("Name") or t.text or "").strip(),
        order=(t.text or "").strip(),
        rx=tuple(_pdo(p, "RxPdo", source) for p in d.findall("RxPdo")),
        tx=tuple(_pdo(p, "TxPdo", source) for p in d.findall("TxPdo")),
    )
