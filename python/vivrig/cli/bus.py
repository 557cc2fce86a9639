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

from vivrig import exit_codes
from vivrig.cli.app import console, existing_input
from vivrig.errors import ConfigError

if TYPE_CHECKING:
    from vivrig._core_types import BusScan, CommissionConfig, CommissionReport, DriveProfile
    from vivrig.bus.config import EthercatBackend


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
    drive_esi: Annotated[
        Path | None,
        typer.Option(
            "--drive-esi",
            help="present the drive this ESI file describes (its identity and PDOs)",
            callback=existing_input,
        ),
    ] = None,
) -> None:
    """Serve the rig's drive and analog terminal on IFACE with the twin as their load, until
    interrupted. Events print as JSON lines."""
    from vivrig import _core
    from vivrig.bus.emulate import emulator_config, parse_fault
    from vivrig.bus.esi import read_esi
    from vivrig.runtime.experiment import load_experiment
    from vivrig.shipped import find

    L = load_experiment(find(experiment), set_ or [])
    faults = [parse_fault(f) for f in fault or []]
    try:
        profile = cast("DriveProfile", drive.value.replace("-", "_"))
        esi = read_esi(drive_esi) if drive_esi is not None else None
        emu = _core.BusEmulator(iface, emulator_config(L, faults, profile, esi))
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


@bus_app.command("commission")
def commission_cmd(
    iface: Annotated[str, typer.Argument(help="network interface of the bus")],
    drive: Annotated[
        int | None,
        typer.Option(
            "--drive", min=0, max=7, help="the drive's position on the bus [0–7] [default: --rig's, or 0]"
        ),
    ] = None,
    rig: Annotated[
        Path | None,
        typer.Option(
            "--rig",
            help="rig file to take the identity, scaling, mode and start-up SDOs from",
            callback=existing_input,
        ),
    ] = None,
    esi: Annotated[
        Path | None,
        typer.Option(
            "--esi", help="the drive's ESI file: the identity it must show", callback=existing_input
        ),
    ] = None,
    counts_per_m: Annotated[
        float | None, typer.Option("--counts-per-m", help="position units per metre [1/m]")
    ] = None,
    lead: Annotated[
        float | None,
        typer.Option("--lead-m-per-rev", help="travel per output-shaft turn [m]: scale from 0x6092"),
    ] = None,
    velocity_counts: Annotated[
        float | None,
        typer.Option("--velocity-counts", help="velocity units per m/s [s/m] [default: as position]"),
    ] = None,
    mode: Annotated[str | None, typer.Option("--mode", metavar="csv|csp", help="mode of operation")] = None,
    move_m: Annotated[float, typer.Option("--move-m", help="move out, then back [m]")] = 0.01,
    speed: Annotated[float, typer.Option("--speed-m-s", help="cruise speed [m/s]")] = 0.02,
    accel: Annotated[float, typer.Option("--accel-m-s2", help="acceleration [m/s²]")] = 0.2,
    window: Annotated[
        float, typer.Option("--following-window-m", help="largest following error [m]")
    ] = 0.005,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """Bring one drive up alone, map it, enable it, move it out and back, and report what an
    axis commissioning screen shows: identity, mode in force, moved and returned distance on
    the drive's own position, following and velocity errors, and any fault (docs/bus.md)."""
    from vivrig import _core
    from vivrig.bus.config import EthercatBackend
    from vivrig.bus.esi import read_esi
    from vivrig.config import load_rig

    b: EthercatBackend | None = None
    if rig is not None:
        backend = load_rig(rig).backend
        if not isinstance(backend, EthercatBackend):
            raise ConfigError(f'{rig}: [backend] kind = "{backend.kind}"; commissioning needs "ethercat"')
        b = backend
    cpm, vel, lead_m = _scales(b, counts_per_m, velocity_counts, lead)
    chosen = mode if mode is not None else b.mode if b else "csv"
    if chosen not in ("csv", "csp"):
        raise ConfigError(f"--mode {chosen}: allowed csv or csp")
    position = drive if drive is not None else b.drive.position if b else 0
    expect: tuple[int | None, int | None] = (None, None)
    if esi is not None:
        described = read_esi(esi)
        expect = (described.vendor, described.product)
    elif b is not None and rig is not None:
        expect = b.drive.identity(rig.parent, "drive")
    config = {
        "interface": iface, "position": position, "counts_per_metre": cpm,
        "velocity_counts_per_metre_per_second": vel, "lead": lead_m, "mode": chosen,
        "startup": [e.model_dump() for e in b.drive.startup] if b else [],
        "move_m": move_m, "speed": speed, "accel": accel, "period": 0.001, "following_window": window,
        "expect_vendor": expect[0], "expect_product": expect[1],
    }  # fmt: skip
    try:
        report = _core.bus_commission(cast("CommissionConfig", config))
    except (RuntimeError, ValueError) as e:
        raise ConfigError(str(e)) from None
    if as_json:
        typer.echo(json.dumps(report, indent=2))
    else:
        console.print(commission_table(report))
    if report["stopped"]:
        raise typer.Exit(exit_codes.TRIPPED)


def _scales(
    b: EthercatBackend | None, position: float | None, velocity: float | None, lead: float | None
) -> tuple[float, float, float | None]:
    """Position and velocity units per SI unit and the lead: as given, else the rig file's.
    The velocity's default is the position's per second; 0 is a scale the drive's factor
    group gives at start-up, with the lead."""
    if position is not None and lead is not None:
        raise ConfigError("bus commission: give --counts-per-m or --lead-m-per-rev, not both")
    if position is None and lead is None:
        if b is None:
            raise ConfigError(
                "bus commission: give --counts-per-m (position units per metre), --lead-m-per-rev "
                "(travel per output-shaft revolution, with the scale from the drive's 0x6092) or --rig"
            )
        position, lead = b.counts_per_m, b.lead_m_per_rev
        velocity = velocity if velocity is not None else b.velocity_scale
    velocity = velocity if velocity is not None else position
    return position or 0.0, velocity or 0.0, lead


def commission_table(r: CommissionReport) -> Table:
    """A commissioning as two columns, with units."""
    ident = r["identity"]
    t = Table(title=f"{ident['name']}: commissioned", show_header=False, title_justify="left")
    t.add_column("", style="bold", no_wrap=True)
    t.add_column("")
    mm = lambda v: f"{v * 1e3:.3f} mm"  # noqa: E731
    rows = [
        ("identity", f"vendor {ident['vendor']}, product {ident['product']}, serial {ident['serial']}"),
        ("mode in force", f"{r['mode_in_force']} ({r['mode_name']})"),
        ("mapping", "vivrig's own (the drive's lacked an object)" if r["remapped"] else "the drive's own"),
        *(("outputs", o) for o in r["outputs"]),
        *(("inputs", i) for i in r["inputs"]),
        *_factor_rows(r),
        ("moved", mm(r["moved_m"])),
        ("returned to", mm(r["returned_m"])),
        ("max following error", mm(r["max_following_error_m"])),
    ]
    if r["velocity_error_rms_m_s"] is not None and r["velocity_error_max_m_s"] is not None:
        rms, top = r["velocity_error_rms_m_s"], r["velocity_error_max_m_s"]
        rows.append(("velocity error at cruise", f"{rms * 1e3:.3f} mm/s RMS, {top * 1e3:.3f} mm/s max"))
    rows += [(f"emergency at {e['t_s']:.3f} s", f"{e['code']} ({e['meaning']})") for e in r["emergencies"]]
    rows += [
        ("error code", r["error_code"]),
        ("stopped", r["stopped"] or "no: the move ran to its end"),
        ("bring-up", f"{r['pdu_retries']} PDU retries, {r['mode_polls']} mode polls, {r['cycles']} cycles"),
    ]
    for k, v in rows:
        t.add_row(k, v)
    return t


def _factor_rows(r: CommissionReport) -> list[tuple[str, str]]:
    """The scaling from the drive's factor group, where it came from there."""
    fg = r["factor_group"]
    if fg is None:
        return []
    feed, revs = fg["feed_constant"]
    return [
        ("feed constant", f"{feed} position units per {revs} shaft rev (0x6092)"),
        ("scale", f"{fg['counts_per_metre']:.6g} per m at a lead of {fg['lead_m_per_rev'] * 1e3:g} mm/rev"),
    ]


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
