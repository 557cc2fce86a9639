"""The bus emulator's configuration from an experiment and its rig: the twin it puts behind
the emulated drive and terminal, with the rig's bus scaling, and the faults it injects."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from vivrig.bus.config import EthercatBackend
from vivrig.bus.esi import EsiDevice
from vivrig.config import read_toml
from vivrig.errors import ConfigError
from vivrig.runtime.experiment import RunRequest

if TYPE_CHECKING:
    from vivrig._core_types import DeviceDescription, DriveProfile, EmulatorConfig

FAULT_KINDS = {
    "drive_fault": "code",
    "analog_error": "channel",
    "analog_stale": None,
    "drop_frames": "count",
    "ignore_process_data": "count",
    "jam": None,
}


def parse_fault(text: str) -> dict[str, Any]:
    """`KIND@T[:ARG]`, T in seconds after the drive is enabled, e.g. `drive_fault@2:0x2310`,
    `analog_error@1.5:3`, `drop_frames@2:20`, `jam@1`."""
    kind, _, rest = text.partition("@")
    if kind not in FAULT_KINDS or not rest:
        raise ConfigError(f"--fault {text!r}: allowed KIND@T[:ARG] with KIND one of {', '.join(FAULT_KINDS)}")
    at_text, _, arg = rest.partition(":")
    try:
        at = float(at_text)
        out: dict[str, Any] = {"kind": kind, "at": at}
        key = FAULT_KINDS[kind]
        if key is not None:
            if not arg:
                raise ValueError
            out[key] = int(arg, 0)
    except ValueError:
        raise ConfigError(
            f"--fault {text!r}: T must be seconds and {kind} needs :{FAULT_KINDS[kind]}"
        ) from None
    return out


def bus_of(L: RunRequest) -> EthercatBackend:
    """The request's `[backend]` table; a clear error if the rig is not on a bus."""
    b = L.rig.backend
    if not isinstance(b, EthercatBackend):
        raise ConfigError(f'{L.rig_source}: [backend] kind = "{b.kind}"; the bus needs kind = "ethercat"')
    return b


def drive_description(esi: EsiDevice) -> DeviceDescription:
    """What the emulator needs of a drive's ESI: its identity and every PDO it has, each with
    whether it is assigned at power-on and whether it is fixed."""
    pdos = lambda ps: [  # noqa: E731
        {"index": p.index, "name": p.name, "assigned": p.sm is not None, "fixed": p.fixed,
         "entries": [e.mapping for e in p.entries]}
        for p in ps
    ]  # fmt: skip
    return cast("DeviceDescription", {
        "vendor": esi.vendor, "product": esi.product, "revision": esi.revision, "name": esi.name,
        "order": esi.order, "rx": pdos(esi.rx), "tx": pdos(esi.tx),
    })  # fmt: skip


EMULATED_LEAD_M = 0.01
"""The emulated drive's travel per output-shaft revolution where the rig file states none."""
EMULATED_INCREMENTS_PER_REV = 2**17
"""Its feed constant (0x6092) where the rig file leaves the scale to it: a 17-bit encoder."""


def emulator_config(
    L: RunRequest,
    faults: list[dict[str, Any]] | None = None,
    drive: DriveProfile = "remappable",
    drive_esi: EsiDevice | None = None,
) -> EmulatorConfig:
    """The emulator's configuration, presenting the `drive` profile (`remappable` or
    `fixed_pdo`), or the drive `drive_esi` describes. Its twin's delay is the rig's
    `loop.delay_s` less the one control period the bus itself adds (docs/bus.md, Timing), so
    the loop sees the rig file's delay."""
    from vivrig.runtime.configure import configure, controller_for

    b, T = bus_of(L), L.rig.loop.period
    truth = dict(L.exp.twin.truth)
    hardware_delay = L.truth.loop.delay_s - T
    if hardware_delay < 0.5 * T - 1e-12:
        raise ConfigError(
            f"{L.rig_source}: loop.delay_s = {L.truth.loop.delay_s} s leaves less than half a period once "
            f"the bus's one period ({T:g} s) is taken out; allowed: loop.delay_s >= {1.5 * T:g} s on a bus"
        )
    truth["loop.delay_s"] = hardware_delay
    twin = L.with_updates({"twin.truth": truth})
    cfg = configure(twin, controller_for(L), twin=True).config.to_core()
    # a rig file that leaves the scale to the drive's factor group meets a drive counting in
    # its encoder's increments, direct on the output shaft
    lead = b.lead_m_per_rev if b.lead_m_per_rev is not None else EMULATED_LEAD_M
    counts = b.counts_per_m if b.counts_per_m is not None else EMULATED_INCREMENTS_PER_REV / lead
    return cast("EmulatorConfig", {
        "run": cfg,
        "scaling": {"counts_per_metre": counts,
                    "velocity_counts_per_metre_per_second": b.velocity_scale or counts,
                    "channels": list(b.channels), "volts_per_unit": list(b.volts_per_unit)},
        "lead": lead,
        "max_velocity": b.max_velocity_m_s, "quick_stop_decel": b.quick_stop_decel_m_s2,
        "faults": faults or [], "clock": "frames" if b.exchange == "lockstep" else "wall",
        "drive": drive, "drive_description": drive_description(drive_esi) if drive_esi else None,
        "incremental_encoder": b.encoder == "incremental",
    })  # fmt: skip


def twin_counterpart(experiment: Path, folder: Path) -> Path:
    """The same experiment on the in-process twin: its rig file with the `[backend]` table
    taken out (the same rig, delay included), written beside a copy of the experiment in
    `folder`. What a run over the emulated bus is compared with."""
    rig_name = read_toml(experiment).get("rig", "rig.toml")
    text = (experiment.parent / rig_name).read_text()
    cut = text.find("\n[backend]")
    (folder / "rig.toml").write_text(text if cut < 0 else text[:cut] + "\n")
    out = folder / experiment.name
    out.write_text(experiment.read_text().replace(f'rig = "{rig_name}"', 'rig = "rig.toml"'))
    return out
