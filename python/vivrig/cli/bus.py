"""`vivrig bus emulate IFACE EXP.toml` and `vivrig bus scan IFACE`."""

from __future__ import annotations

import json
import signal
import time
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, cast

import typer
from rich.table import Table

from vivrig.cli.app import console
from vivrig.errors import ConfigError

if TYPE_CHECKING:
    from vivrig._core_types import BusScan, DriveProfile


class EmulatedDrive(StrEnum):
    """The drive `vivrig bus emulate` presents (crates/vivrig-emulator/src/devices.rs)."""

    remappable = "remappable"
    fixed_pdo = "fixed-pdo"


bus_app = typer.Typer(no_args_is_help=True, help="The EtherCAT bus: emulate a rig's SubDevices, scan a bus.")


@bus_app.command("emulate")
def emulate_cmd(
    iface: Annotated[str, typer.Argument(help="network interface to serve on (one end of a veth pair)")],
    experiment: Annotated[Path, typer.Argument(help="experiment TOML whose rig and twin to emulate")],
    fault: Annotated[
        list[str] | None,
        typer.Option("--fault", help="inject KIND@T[:ARG], T after the drive is enabled [s]; repeatable"),
    ] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override a dotted key")] = None,
    drive: Annotated[
        EmulatedDrive,
        typer.Option(
            "--drive",
            help="the drive presented: remappable (vivrig's own) or fixed-pdo (read-only PDOs "
            "in another order and size, slow to change modes; product 0x04020109)",
        ),
    ] = EmulatedDrive.remappable,
) -> None:
    """Serve the rig's drive and analog terminal on IFACE with the twin as their load, until
    interrupted. Events print as JSON lines."""
    from vivrig import _core
    from vivrig.bus.emulate import emulator_config, parse_fault
    from vivrig.runtime.experiment import load_experiment
    from vivrig.shipped import find

    L = load_experiment(find(experiment), set_ or [])
    faults = [parse_fault(f) for f in fault or []]
    try:
        profile = cast("DriveProfile", drive.value.replace("-", "_"))
        emu = _core.BusEmulator(iface, emulator_config(L, faults, profile))
    except (ValueError, RuntimeError) as e:
        raise ConfigError(f"bus emulator on {iface}: {e}") from None
    stop = {"now": False}

    def _stop(*_: object) -> None:
        stop["now"] = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    while not stop["now"] and not emu.is_done():
        time.sleep(0.05)
    emu.stop()
    try:
        stats = emu.join()
    except RuntimeError as e:
        raise ConfigError(f"bus emulator on {iface}: {e}") from None
    typer.echo(json.dumps({"event": "stopped", **stats}))


@bus_app.command("scan")
def scan_cmd(
    iface: Annotated[str, typer.Argument(help="network interface of the bus")],
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """The SubDevices on IFACE: position, identity, AL state, distributed clocks and PDOs."""
    from vivrig import _core

    try:
        found = _core.bus_scan(iface)
    except RuntimeError as e:
        raise ConfigError(str(e)) from None
    if as_json:
        typer.echo(json.dumps(found, indent=2))
        return
    console.print(f"EtherCAT on {iface}: {len(found['subdevices'])} SubDevice(s)", highlight=False)
    for table in scan_tables(found):
        console.print(table)


DC_NAMES = {"None": "none", "RefOnly": "receive times only", "Bits64": "64-bit", "Bits32": "32-bit"}


def scan_tables(found: BusScan) -> list[Table]:
    """A scan as one two-column table per SubDevice (identity, state, clocks, then a row per
    PDO with its entries), which wraps inside 80 columns where one row per device could not."""
    tables = []
    for s in found["subdevices"]:
        title = f"{s['position']}: {s['name']} at {s['address']}"
        t = Table(title=title, show_header=False, title_justify="left")
        t.add_column("", style="bold", no_wrap=True)
        t.add_column("")
        t.add_row("identity", f"vendor {s['vendor']}, product {s['product']}")
        t.add_row("AL state", s["state"])
        t.add_row("distributed clocks", DC_NAMES.get(s["distributed_clocks"], s["distributed_clocks"]))
        for p in s["pdos"]:
            t.add_row(f"{p['direction']} {p['pdo']}", ", ".join(p["entries"]))
        tables.append(t)
    return tables


@bus_app.command("tune")
def tune_cmd(
    priority: Annotated[
        int, typer.Option("--priority", min=1, max=99, help="SCHED_FIFO priority [1–99]")
    ] = 95,
    check: Annotated[bool, typer.Option("--check", help="only report, change nothing")] = False,
) -> None:
    """Raise the kernel's network softirq threads (ksoftirqd) above the loop, so bus frames
    are not held behind it (docs/bus.md, Timing). Lasts until reboot."""
    from vivrig.bus.tuning import LOOP_PRIORITY, network_threads, raise_network_threads

    if not check:
        try:
            raise_network_threads(priority)
        except PermissionError as e:
            raise ConfigError(str(e)) from None
    t = Table(title=f"network softirq threads (the loop runs at SCHED_FIFO {LOOP_PRIORITY})")
    for col in ("thread", "pid", "policy", "priority", "verdict"):
        t.add_column(col)
    for k in network_threads():
        policy = "SCHED_FIFO" if k.policy == 1 else "SCHED_OTHER" if k.policy == 0 else str(k.policy)
        t.add_row(k.name, str(k.pid), policy, str(k.priority), "below the loop" if k.below_loop else "ok")
    console.print(t)
