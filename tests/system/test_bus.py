"""vivrig on a real EtherCAT bus, with no hardware: a veth pair with one end in a network
namespace, the project's emulated SubDevices (`vivrig bus emulate`) serving there in a
process of their own, and two independent MainDevices on the other end: SOEM (through
pysoem) and vivrig's own ethercrab backend running the loop (docs/bus.md).

These tests need root (or CAP_NET_ADMIN and CAP_NET_RAW) and iproute2; without them they
fail and say so, they are not skipped."""

from __future__ import annotations

import contextlib
import csv
import itertools
import json
import math
import os
import signal
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import pytest

from vivrig.bus.config import EMULATED_FIXED_PDO_DRIVE
from vivrig.bus.vlink import VirtualLink, missing
from vivrig.shipped import find

pytestmark = pytest.mark.realtime  # the loop on the wall clock over a veth pair

VENV_BIN = Path(sys.executable).parent
VIVRIG = str(VENV_BIN / "vivrig")
# the MainDevice stands for a rig PC's loop, which a lab runs at SCHED_FIFO priority: here, on
# a VM whose SCHED_FIFO is poor (docs/bus.md, Timing), it gets the CPU before ordinary
# processes instead, so that another process keeping both cores busy does not stall it past
# the drive's 100 ms watchdog (with two busy processes a pluck on the fixed-PDO drive ended "a
# SubDevice left OP", its loop 100 ms late)
MAIN_DEVICE = ["nice", "-n", "-10", VIVRIG]
BUS_PLUCK = find("vcta-bus/pluck.toml")
BUS_FREQRESP = find("vcta-bus/freqresp.toml")
BUS_RIG = find("vcta-bus/rig.toml")


@pytest.fixture(scope="module")
def link():
    lack = missing()
    if lack is not None:
        pytest.fail(f"the EtherCAT tests need {lack}; they are not skipped", pytrace=False)
    with VirtualLink("vivrig") as vl:
        yield vl


class Emulator:
    """`vivrig bus emulate` in the link's namespace; its JSON events collected as they come."""

    def __init__(
        self,
        link: VirtualLink,
        experiment: Path,
        faults: tuple[str, ...] = (),
        sets: tuple[str, ...] = (),
        drive: str = "remappable",
        drive_esi: Path | None = None,
    ):
        # the emulator stands for hardware, which never waits for a CPU: it gets the CPU first
        # among ordinary processes (docs/bus.md, Timing)
        argv = ["nice", "-n", "-15", VIVRIG, "bus", "emulate", link.sub_end, str(experiment)]
        for f in faults:
            argv += ["--fault", f]
        for s in sets:
            argv += ["--set", s]
        argv += ["--drive", drive]
        if drive_esi is not None:
            argv += ["--drive-esi", str(drive_esi)]
        self.proc = subprocess.Popen(
            link.in_namespace(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.events: list[dict] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self.wait_for(lambda e: e["event"] == "listening", 60.0)

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with contextlib.suppress(json.JSONDecodeError):
                self.events.append(json.loads(line))

    def wait_for(self, pred, timeout: float) -> dict:
        deadline = time.time() + timeout
        while time.time() < deadline:
            for e in list(self.events):
                if pred(e):
                    return e
            if self.proc.poll() is not None and not self._reader.is_alive():
                break
            time.sleep(0.02)
        err = self.proc.stderr.read() if self.proc.poll() is not None and self.proc.stderr else ""
        raise AssertionError(f"no such emulator event within {timeout} s; events {self.events}; stderr {err}")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture
def emulator(link):
    started: list[Emulator] = []

    def start(
        experiment: Path = BUS_PLUCK,
        *faults: str,
        sets: tuple[str, ...] = (),
        drive: str = "remappable",
        drive_esi: Path | None = None,
    ) -> Emulator:
        e = Emulator(link, experiment, faults, sets, drive, drive_esi)
        started.append(e)
        return e

    yield start
    for e in started:
        e.stop()
        # shown with a failed test's output: where the drive judged the MainDevice gone, and
        # where the emulator itself was held up (left out of that judgement)
        print("emulator:", [ev for ev in e.events if ev["event"] in ("held_up", "watchdog", "al_state")])


def bus_run(experiment: Path, out: Path, *sets: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """`vivrig run` over the bus, in a process of its own (one MainDevice per process)."""
    argv = [*MAIN_DEVICE, "run", str(experiment), "--out", str(out)]
    for s in sets:
        argv += ["--set", s]
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout)


def timing_of(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        return json.loads(f.attrs["timing"])


def test_soem_brings_the_emulated_bus_to_op_and_exchanges_process_data(emulator, link):
    import pysoem

    emulator()
    m = pysoem.Master()
    m.open(link.main_end)
    try:
        assert m.config_init() == 2
        drive, analog = m.slaves
        # identity and name from the SII EEPROM
        assert (drive.man, drive.id, drive.rev) == (0x0F1D, 0x04020009, 0x00010000)
        assert (analog.man, analog.id) == (0x0F1D, 0x00310004)
        assert drive.name == "vivrig CSV servo drive (emulated)"
        # SDO upload (expedited and normal) and download, and an abort with its code
        assert struct.unpack("<I", drive.sdo_read(0x1000, 0))[0] == 0x00020192
        assert drive.sdo_read(0x1008, 0) == b"vivrig CSV servo drive (emulated)"
        drive.sdo_write(0x6060, 0, bytes([9]))
        assert drive.sdo_read(0x6061, 0) == bytes([9])
        with pytest.raises(pysoem.SdoError) as err:
            drive.sdo_write(0x6041, 0, struct.pack("<H", 1))
        assert err.value.abort_code == 0x06010002
        # PDOs from CoE: 6 bytes out, 12 + 16 in
        assert m.config_map() == 34
        # distributed clocks: SOEM finds both clocks, sets their offsets and delays, and
        # SYNC0 at 1 ms on the drive
        assert m.config_dc()
        drive.dc_sync(True, 1_000_000)
        assert m.state_check(pysoem.SAFEOP_STATE, 50_000) == pysoem.SAFEOP_STATE
        m.state = pysoem.OP_STATE
        m.write_state()
        for _ in range(200):
            m.send_processdata()
            wkc = m.receive_processdata(2_000)
            if m.state_check(pysoem.OP_STATE, 1_000) == pysoem.OP_STATE:
                break
        assert m.state_check(pysoem.OP_STATE, 50_000) == pysoem.OP_STATE
        assert wkc == m.expected_wkc == 4  # drive: read + write (3), terminal: read (1)
        # each frame brings the reference clock's system time back, later every frame: over 200
        # frames at least 1 ms apart it advances by at least their 0.2 s (counted in frames, not
        # timed: a loaded machine only makes the gaps longer)
        dc = [m.dc_time]
        for _ in range(200):  # within the drive's 100 ms watchdog throughout
            m.send_processdata()
            m.receive_processdata(2_000)
            dc.append(m.dc_time)
            time.sleep(0.001)
        assert dc[0] > 0 and all(b > a for a, b in itertools.pairwise(dc)), dc[:5]
        assert (dc[-1] - dc[0]) * 1e-9 >= 0.2

        def cycles(cw: int, counts_per_s: int, n: int) -> None:
            drive.output = struct.pack("<Hi", cw, counts_per_s)
            for _ in range(n):
                m.send_processdata()
                assert m.receive_processdata(2_000) == 4
                time.sleep(0.0005)

        for cw, status in ((0x06, 0x21), (0x07, 0x23), (0x0F, 0x27)):
            cycles(cw, 0, 5)
            assert struct.unpack("<HiiH", drive.input)[0] & 0x6F == status
        # the drive follows 0.05 m/s (2e6 counts/m); the shipped bus rig is in lockstep, so
        # the emulated drive makes one 1 ms cycle per exchange
        y0 = struct.unpack("<HiiH", drive.input)[1]
        cycles(0x0F, 100_000, 400)
        _, y1, v, err_code = struct.unpack("<HiiH", drive.input)
        travelled = (y1 - y0) / 2.0e6
        # 400 cycles at 0.05 m/s less the motion still in the rig's 3.5 ms delay, the servo's
        # lag and the inputs' one cycle of age: at most 15 cycles of it
        assert 0.05 * 0.385 < travelled <= 0.05 * 0.400 * 1.001, travelled
        assert abs(v - 100_000) < 2_000 and err_code == 0
        # the terminal converts every drive cycle: its toggle bits take both values
        seen = set()
        for _ in range(20):
            cycles(0x0F, 0, 1)
            seen.add(tuple(s & 0x8000 for s in struct.unpack("<" + "Hh" * 4, analog.input)[::2]))
        assert seen == {(0x8000,) * 4, (0,) * 4}
    finally:
        m.state = pysoem.INIT_STATE
        m.write_state()
        m.close()


def _soem_to_op_and_back(link) -> None:
    """SOEM through its whole start-up to OP with process data flowing, then away."""
    import pysoem

    m = pysoem.Master()
    m.open(link.main_end)
    try:
        assert m.config_init() == 2
        assert m.config_map() == 34 and m.config_dc()
        m.state = pysoem.OP_STATE
        m.write_state()
        for _ in range(200):
            m.send_processdata()
            m.receive_processdata(2_000)
            if m.state_check(pysoem.OP_STATE, 1_000) == pysoem.OP_STATE:
                break
        assert m.state_check(pysoem.OP_STATE, 50_000) == pysoem.OP_STATE
    finally:
        m.state = pysoem.INIT_STATE
        m.write_state()
        m.close()


def test_masters_one_after_another_on_one_emulator_each_find_it_as_the_first_did(emulator, link):
    """SOEM in OP, then vivrig's scan, a commissioning, SOEM again and a scan again, against
    one emulator: a MainDevice's reset of the sync managers once let the drive's inputs
    overwrite the ESC's registers at 0x0000, and the next master's clocks and scan failed."""
    emulator()
    scan = [*MAIN_DEVICE, "bus", "scan", link.main_end, "--json"]
    for _ in range(2):
        _soem_to_op_and_back(link)
        r = subprocess.run(scan, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        found = json.loads(r.stdout)["subdevices"]
        assert [(s["product"], s["distributed_clocks"]) for s in found] == [
            ("0x04020009", "Bits64"),
            ("0x00310004", "Bits64"),
        ]
        r = subprocess.run(
            [*MAIN_DEVICE, "bus", "commission", link.main_end, "--counts-per-m", "2e6", "--move-m", "0.002", "--json"],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert abs(json.loads(r.stdout)["moved_m"] - 0.002) < 2e-5


def test_the_ethercrab_scan_lists_identities_states_and_pdos(emulator, link):
    emulator()
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "scan", link.main_end, "--json"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stderr
    found = json.loads(r.stdout)["subdevices"]
    assert [(s["vendor"], s["product"]) for s in found] == [
        ("0x00000f1d", "0x04020009"),
        ("0x00000f1d", "0x00310004"),
    ]
    assert [s["distributed_clocks"] for s in found] == ["Bits64", "Bits64"]
    drive_pdos = {p["pdo"]: p["entries"] for p in found[0]["pdos"]}
    assert drive_pdos["0x1600"] == ["0x6040:0x00 (16 bits)", "0x60ff:0x00 (32 bits)"]
    assert len(found[1]["pdos"]) == 4


def test_the_scan_reads_in_80_columns(emulator, link):
    """One row per SubDevice squeezed eight columns into 80 and cut the PDOs off; a table per
    SubDevice wraps its entries instead."""
    import os

    emulator()
    env = {k: v for k, v in os.environ.items() if k != "LINES"} | {"COLUMNS": "80"}
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "scan", link.main_end], capture_output=True, text=True, timeout=60, env=env
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert max(len(line) for line in lines) <= 80 and not [line for line in lines if "…" in line], r.stdout
    flat = " ".join(r.stdout.split())
    assert "vendor 0x00000f1d, product 0x04020009" in flat and "0x60ff:0x00 (32 bits)" in flat


def test_a_scan_of_an_empty_link_says_nothing_answered(link):
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "scan", link.main_end], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2
    assert "error:" in r.stderr and "Traceback" not in r.stderr


def with_rig(experiment: Path, folder: Path, *edits: tuple[str, str]) -> Path:
    """`experiment` beside a copy of the bus rig file with each (old, new) text replaced."""
    folder.mkdir(parents=True, exist_ok=True)
    rig = BUS_RIG.read_text()
    for old, new in edits:
        assert old in rig, old
        rig = rig.replace(old, new)
    (folder / "rig.toml").write_text(rig)
    (folder / experiment.name).write_text(experiment.read_text())
    return folder / experiment.name


def on_the_fixed_pdo_drive(experiment: Path, folder: Path, *edits: tuple[str, str]) -> Path:
    """`experiment` with its rig file naming the emulator's fixed-PDO drive."""
    product = ("product = 0x04020009", f"product = {EMULATED_FIXED_PDO_DRIVE:#010x}")
    return with_rig(experiment, folder, product, *edits)


def pdo_indices(assignment: dict) -> list[int]:
    return [p["index"] for p in assignment["pdos"]]


def decays_as_on_the_twin(
    record: Path, experiment_path: Path, folder: Path, duration: float, label: str
) -> None:
    """The bus run's pluck decay against the same pluck on the in-process twin. In lockstep the
    emulated drive cycles on the loop's frames, so a stall costs time, not physics; the
    terminal's 16 bits and the bus's own timing tell the two apart. The bounds hold on a loaded
    2-core machine (benchmarks/run.py bus gives the spread)."""
    from vivrig.analysis import analyze_decay, load_record
    from vivrig.api import experiment, run
    from vivrig.bus.emulate import twin_counterpart

    bus = load_record(record)
    twin = run(experiment(twin_counterpart(experiment_path, folder), duration_s=duration), folder / "twin.h5")
    assert twin.attrs["backend"] == "twin" and twin.verdict != "aborted"
    d_bus = analyze_decay(bus, after_s=bus.extra["release_s"])
    d_twin = analyze_decay(load_record(folder / "twin.h5"), after_s=bus.extra["release_s"])
    print(f"{label} ζ: bus {d_bus.zeta:.5f}, twin {d_twin.zeta:.5f}; ω_d: bus {d_bus.omega_d:.4f}, "
          f"twin {d_twin.omega_d:.4f} rad/s")  # fmt: skip
    assert abs(d_bus.zeta - d_twin.zeta) < 1e-3
    assert abs(d_bus.omega_d / d_twin.omega_d - 1.0) < 0.005


def a_good_bus_pluck(emulator, tmp_path: Path, *edits: tuple[str, str]) -> tuple[Path, dict]:
    """The 10 s pluck over the bus on the rig file edited so, which must end well: the
    experiment and the bring-up's log."""
    pluck = with_rig(BUS_PLUCK, tmp_path / "rig", *edits)
    emulator(pluck)
    r = bus_run(pluck, tmp_path / "bus.h5", "duration_s=10")
    timing = timing_of(tmp_path / "bus.h5")
    assert r.returncode == 0 and "verdict aborted" not in r.stdout, (r.stdout, r.stderr, timing["fault"])
    return pluck, timing["bus"]["bring_up"]


ESI = BUS_RIG.parent / "esi"


def on_the_esi_drive(experiment: Path, folder: Path) -> Path:
    """`experiment` with its rig file naming both SubDevices by their ESI files alone."""
    return with_rig(
        experiment, folder,
        ("vendor = 0x0F1D\nproduct = 0x04020009", f'esi = "{ESI / "vivrig-drive.xml"}"'),
        ("vendor = 0x0F1D\nproduct = 0x00310004", f'esi = "{ESI / "vivrig-ai4.xml"}"'),
    )  # fmt: skip


@pytest.mark.parametrize("drive", ["remappable", "fixed-pdo", "esi"])
def test_a_pluck_over_the_bus_decays_as_the_same_pluck_on_the_in_process_twin(emulator, tmp_path, drive):
    """On vivrig's own drive; on one with fixed PDOs in another order and size (7 bytes out
    with the mode in them, 13 in over two TxPDOs); and on the drive an ESI file describes, the
    rig file naming both SubDevices by their ESI alone: each read from where its mapping puts
    each object, so the three decays are the twin's."""
    pluck = {
        "remappable": lambda: BUS_PLUCK,
        "fixed-pdo": lambda: on_the_fixed_pdo_drive(BUS_PLUCK, tmp_path / "rig"),
        "esi": lambda: on_the_esi_drive(BUS_PLUCK, tmp_path / "rig"),
    }[drive]()
    if drive == "esi":
        emulator(BUS_PLUCK, sets=(), drive="remappable", drive_esi=ESI / "vivrig-drive.xml")
    else:
        emulator(BUS_PLUCK, drive=drive)
    r = bus_run(pluck, tmp_path / "bus.h5", "duration_s=14")
    timing = timing_of(tmp_path / "bus.h5")
    assert "verdict aborted" not in r.stdout, (r.stdout, r.stderr, timing["fault"], timing["bus"])
    b = timing["bus"]
    # one exchange asked for per tick: sent, or folded into the next when the last was late
    assert b["kind"] == "ethercat" and b["frames"] + b["requests_coalesced"] >= 13_990
    # on a virtual machine a frame now and then comes back after its retry: a stray count
    assert b["wkc_errors"] <= b["frames"] // 1000 and b["round_trip_s"]["p50"] < 2e-3
    # both emulated SubDevices offer distributed clocks: SYNC0 at the control period on both
    dc = b["distributed_clocks"]
    assert dc["sync0_period_s"] == 0.001 and dc["synced"] == [0, 1] and dc["why_not"] is None
    after = dc["frame_after_sync0_s"]
    print(f"SYNC0 on {dc['synced']}; frames after the pulse p50 {after['p50'] * 1e3:.3f} ms, p99 "
          f"{after['p99'] * 1e3:.3f} ms over {after['count']}")  # fmt: skip
    assert after["count"] >= 13_000 and 0.0 <= after["p50"] <= 0.001
    # the mapping each device had carries every object: used as found, nothing remapped
    up = b["bring_up"]
    print(f"{drive}: bring-up {up}")
    assert not up["drive_remapped"] and not up["analog_reassigned"]
    assert pdo_indices(up["analog_inputs"]) == [0x1A00, 0x1A01, 0x1A02, 0x1A03]
    if drive == "esi":
        # the ESI's default assignment: its CSV RxPDO with the mode in it, its one TxPDO
        assert up["drive_outputs"]["pdos"] == [
            {"index": 0x1600, "entries": [0x6040_0010, 0x60FF_0020, 0x6060_0008]}
        ]
        assert up["drive_inputs"]["pdos"][0]["entries"][-1] == 0x6061_0008
    elif drive == "remappable":
        assert pdo_indices(up["drive_outputs"]) == [0x1600] and pdo_indices(up["drive_inputs"]) == [0x1A00]
        assert up["mode_polls"] == 1  # mode 9 in force at once
    else:
        assert pdo_indices(up["drive_outputs"]) == [0x1601]
        assert pdo_indices(up["drive_inputs"]) == [0x1A01, 0x1A02]
        assert up["mode_polls"] >= 2  # 40 frames to change modes: 0x6061 polled until it showed 9
    # 0x1C32/0x1C33 at the 1 ms cycle: on SYNC0 where the device supports it; the fixed-PDO
    # drive says (0x1C32:04) it synchronises on the SM event only
    sm = {
        (p["subdevice"], p["object"]): (p["sync_mode"], p["cycle_time_ns"])
        for p in up["sync_manager_parameters"]
    }
    drive_mode = 1 if drive == "fixed-pdo" else 2
    assert sm == {("drive", 0x1C32): (drive_mode, 1_000_000), ("drive", 0x1C33): (drive_mode, 1_000_000),
                  ("analog", 0x1C33): (2, 1_000_000)}  # fmt: skip

    decays_as_on_the_twin(tmp_path / "bus.h5", BUS_PLUCK, tmp_path, 14.0, f"{drive} pluck")


def test_csp_with_the_drives_own_velocity_scale_and_a_start_up_sdo_moves_as_the_twin(emulator, tmp_path):
    """Mode 8: the loop integrates its velocity command into the target position. The drive's
    velocity unit set 20 times coarser than its position unit per second (1e5 per m/s against
    2e6 per m): were either side to use the position scale for velocities, the pluck would
    move 20 times too far or too little. The drive's default mapping has no 0x607A, so vivrig
    remaps it; a start-up SDO (the quick-stop option code) is written and read back."""
    pluck, up = a_good_bus_pluck(
        emulator,
        tmp_path,
        ('kind = "ethercat"', 'kind = "ethercat"\nmode = "csp"\nvelocity_counts_per_m_s = 1.0e5'),
        (
            "product = 0x04020009",
            'product = 0x04020009\nstartup = [{index = 0x605A, type = "i16", value = 1}]',
        ),
    )
    assert up["drive_remapped"]
    assert up["drive_outputs"]["pdos"][0]["entries"] == [0x6040_0010, 0x607A_0020, 0x6060_0008]
    assert up["startup_written"] == 1
    decays_as_on_the_twin(tmp_path / "bus.h5", pluck, tmp_path, 10.0, "CSP pluck")


FROM_THE_FACTOR_GROUP = ("counts_per_m = 2.0e6 ", "lead_m_per_rev = 0.005 ")


def test_the_scale_read_from_the_drives_factor_group_moves_the_slide_as_the_twin(emulator, link, tmp_path):
    """The rig file states the lead (5 mm of slide per output-shaft turn), not counts per metre.
    The emulated drive counts in its 17-bit encoder's increments on the output shaft, so its
    feed constant (0x6092) is 2¹⁷ per turn: 2¹⁷ / 0.005 m = 2.62144e7 position units per metre,
    13 times the example rig's 2e6. Were the scale wrong, the pluck would not decay as on the
    twin and the commissioning's 10 mm would not read 10 mm."""
    pluck, up = a_good_bus_pluck(emulator, tmp_path, FROM_THE_FACTOR_GROUP)
    fg = up["factor_group"]
    assert fg["feed_constant"] == [2**17, 1] and fg["gear_ratio"] == [1, 1]
    assert fg["encoder_resolution"] == [2**17, 1] and fg["velocity_factor"] is None
    assert fg["counts_per_metre"] == pytest.approx(2**17 / 0.005, rel=1e-12)
    assert fg["velocity_counts_per_metre_per_second"] == pytest.approx(2**17 / 0.005, rel=1e-12)
    assert fg["increments_per_metre"] == pytest.approx(2**17 / 0.005, rel=1e-12)
    decays_as_on_the_twin(tmp_path / "bus.h5", pluck, tmp_path, 10.0, "factor-group pluck")
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "commission", link.main_end, "--lead-m-per-rev", "0.005", "--json"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    c = json.loads(r.stdout)
    assert c["factor_group"]["counts_per_metre"] == pytest.approx(2**17 / 0.005, rel=1e-12)
    assert abs(c["moved_m"] - 0.010) < 2e-5 and abs(c["returned_m"]) < 2e-5 and c["stopped"] is None


def test_a_lead_on_a_drive_without_a_factor_group_is_refused_by_name(emulator, link, tmp_path):
    """The fixed-PDO drive has no feed constant: a rig file that leaves the scale to it stops
    before any motion, naming 0x6092 and the key to state instead."""
    emulator(BUS_PLUCK, drive="fixed-pdo")
    pluck = on_the_fixed_pdo_drive(BUS_PLUCK, tmp_path / "rig", FROM_THE_FACTOR_GROUP)
    r = bus_run(pluck, tmp_path / "bus.h5", "duration_s=4")
    err = " ".join(r.stderr.split())
    assert r.returncode == 2 and "Traceback" not in err, err
    assert "feed constant (0x6092), and this drive has none; state backend.counts_per_m" in err, err
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "commission", link.main_end, "--lead-m-per-rev", "0.005"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 2 and "0x6092" in " ".join(r.stderr.split()), r.stderr


def test_a_drive_that_cannot_carry_the_mode_and_a_start_up_sdo_it_refuses_are_named(emulator, tmp_path):
    """CSP on the fixed-PDO drive: its RxPDO has no target position and its mapping is
    read-only; then a start-up SDO into a read-only object of the other drive. Each run stops
    before any motion with the object named."""
    csp = on_the_fixed_pdo_drive(
        BUS_PLUCK, tmp_path / "fixed", ('kind = "ethercat"', 'kind = "ethercat"\nmode = "csp"')
    )
    e = emulator(BUS_PLUCK, drive="fixed-pdo")
    r = bus_run(csp, tmp_path / "csp.h5", "duration_s=4")
    err = " ".join(r.stderr.split())
    assert r.returncode != 0 and "Traceback" not in err, err
    assert "do not carry 0x607A (target position, 32 bits)" in err and "refuses vivrig's mapping" in err, err
    e.stop()
    bad = with_rig(
        BUS_PLUCK,
        tmp_path / "startup",
        (
            "product = 0x04020009",
            'product = 0x04020009\nstartup = [{index = 0x6041, type = "u16", value = 5}]',
        ),
    )
    emulator(BUS_PLUCK)
    r = bus_run(bad, tmp_path / "startup.h5", "duration_s=4")
    err = " ".join(r.stderr.split())
    assert r.returncode != 0 and "Traceback" not in err, err
    assert "backend.drive.startup[0] (0x6041:0 U16 = 5): writing it over CoE" in err, err


@pytest.mark.parametrize("drive", ["remappable", "fixed-pdo"])
def test_commissioning_moves_a_drive_alone_out_and_back_on_its_own_position(emulator, link, drive):
    """`vivrig bus commission`: the drive mapped, in CSV, moved +10 mm and back at 20 mm/s,
    measured on its own position; on both emulated drives. The emulated drive carries the
    twin's 3.5 ms delay and servo lag: the following error is their lag at the cruise speed."""
    emulator(BUS_PLUCK, drive=drive)
    # the drive named by the ESI of another: refused before it moves
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "commission", link.main_end, "--counts-per-m", "2e6", "--esi", str(ESI / "vivrig-drive.xml")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 2 and "expected vendor 0x00000f1d product 0x04020209" in " ".join(r.stderr.split())
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "commission", link.main_end, "--drive", "0", "--counts-per-m", "2e6", "--json"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    c = json.loads(r.stdout)
    print(f"{drive}: {c}")
    product = "0x04020009" if drive == "remappable" else f"{EMULATED_FIXED_PDO_DRIVE:#010x}"
    assert c["identity"]["product"] == product and c["identity"]["vendor"] == "0x00000f1d"
    assert (c["mode_in_force"], c["mode_name"]) == (9, "cyclic synchronous velocity")
    assert c["stopped"] is None and c["error_code"] == "0x0000 (no error)"
    # the drive's own count: 10 mm out, back to within a count or two of the start
    assert abs(c["moved_m"] - 0.010) < 2e-5 and abs(c["returned_m"]) < 2e-5
    # the lag of 3.5 ms of delay and the servo at 20 mm/s is about 0.1 mm
    assert 2e-5 < c["max_following_error_m"] < 5e-4
    assert c["velocity_error_rms_m_s"] is not None and c["velocity_error_rms_m_s"] < 1e-3
    assert not c["remapped"] and c["pdu_retries"] >= 0


def test_commissioning_a_drive_at_the_wrong_scale_stops_on_its_following_error(emulator, link):
    """Told 2e5 position counts per metre where the drive has 2e6, vivrig reads ten times the
    motion it commanded: the following error leaves its window, the drive is quick-stopped,
    the report says why and the command exits with the tripped code."""
    emulator(BUS_PLUCK)
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "commission", link.main_end, "--counts-per-m", "2e5",
         "--velocity-counts", "2e6", "--json"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 3, (r.stdout, r.stderr)
    c = json.loads(r.stdout)
    assert c["stopped"].startswith("following error") and "beyond the window 0.005 m" in c["stopped"]


def test_a_drive_that_faults_during_commissioning_is_stopped_with_its_code_and_emergency(emulator, link):
    """The emulated drive raises over-current (0x2310) 0.3 s after it is enabled: the move is
    quick-stopped, the report names the code and its meaning, and the drive's CoE emergency
    message is in it with its error register, read from the mailbox while the move ran."""
    emulator(BUS_PLUCK, "drive_fault@0.3:0x2310")
    r = subprocess.run(
        [*MAIN_DEVICE, "bus", "commission", link.main_end, "--counts-per-m", "2e6", "--json"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 3, (r.stdout, r.stderr)
    c = json.loads(r.stdout)
    assert c["stopped"] == "drive fault 0x2310 (over-current)", c["stopped"]
    codes = [(e["code"], e["meaning"]) for e in c["emergencies"]]
    assert ("0x2310", "over-current") in codes, c["emergencies"]
    e = next(e for e in c["emergencies"] if e["code"] == "0x2310")
    assert e["register"] & 0x01 and 0.3 <= e["t_s"] < 2.0, e


INCREMENTAL = ('kind = "ethercat"', 'kind = "ethercat"\nencoder = "incremental"')


def test_an_incremental_encoder_is_homed_once_a_power_cycle_and_the_run_is_in_the_homed_frame(
    emulator, tmp_path
):
    """The emulated drive's position reads 0 where it powered on (the twin's slide stands at
    the pluck's 30 mm). Homing on the current position (method 37) with the home at 30 mm, as
    a lab does with the slide placed by hand, puts the run in the slide's own frame: the pluck
    decays as on the twin. A second run on the same drive finds it homed in this power cycle
    and does not home it again."""
    from vivrig.analysis import load_record

    homed = (
        'kind = "ethercat"',
        'kind = "ethercat"\nencoder = "incremental"\nhoming = { method = 37, position_m = 0.03 }',
    )
    pluck, up = a_good_bus_pluck(emulator, tmp_path, homed)
    h = up["homing"]
    assert (h["method"], h["home_offset_counts"], h["already_homed"]) == (37, 60_000, False)
    assert abs(h["position_m"] - 0.03) < 1e-6
    decays_as_on_the_twin(tmp_path / "bus.h5", pluck, tmp_path, 10.0, "homed pluck")
    bus = load_record(tmp_path / "bus.h5")
    # the same power cycle: homed already, and the drive's frame kept: it reads where the
    # first run left the slide
    fr = with_rig(BUS_FREQRESP, tmp_path / "rig", homed)
    r = bus_run(fr, tmp_path / "again.h5", "duration_s=3")
    again = timing_of(tmp_path / "again.h5")["bus"]["bring_up"]["homing"]
    assert r.returncode == 0, (r.stdout, r.stderr)
    assert again["already_homed"] and abs(again["position_m"] - bus.y[-1]) < 2e-3, (again, bus.y[-1])


def test_a_homing_that_fails_stops_the_run_before_any_motion(emulator, tmp_path):
    """Method 1 (a limit switch the emulated drive does not have) ends in a homing error: the
    run does not start, and says why."""
    bad = with_rig(
        BUS_PLUCK, tmp_path / "rig", (INCREMENTAL[0], INCREMENTAL[1] + "\nhoming = { method = 1 }")
    )
    emulator(bad)
    r = bus_run(bad, tmp_path / "bad.h5", "duration_s=4")
    err = " ".join(r.stderr.split())
    assert r.returncode != 0 and "Traceback" not in err, err
    assert "homing error with method 1" in err and "the run does not start unhomed" in err, err
    # the run's record is kept, and holds no motion: the loop never started
    with h5py.File(tmp_path / "bad.h5", "r") as f:
        assert f.attrs["verdict"] == "failed" and f["channels/t"].shape == (0,)


def test_a_drive_another_master_left_without_an_object_is_remapped_and_a_strict_drive_refuses_bad_sdos(
    emulator, link, tmp_path
):
    """SOEM maps the drive's inputs to statusword and error code alone, as a lab's other tool
    might leave it; vivrig finds the position missing and writes its own mapping. On the way,
    the emulated drive answers as a real one: a write of the wrong size, a mapping of an object
    at the wrong size and an assignment of an absent PDO are aborted with CiA 301's codes."""
    import pysoem

    emulator(BUS_PLUCK)
    m = pysoem.Master()
    m.open(link.main_end)
    try:
        assert m.config_init() == 2
        drive = m.slaves[0]

        def refused(index: int, sub: int, data: bytes) -> int:
            with pytest.raises(pysoem.SdoError) as err:
                drive.sdo_write(index, sub, data)
            return err.value.abort_code

        assert refused(0x607F, 0, struct.pack("<H", 1000)) == 0x06070013  # u32 written as 2 bytes
        assert refused(0x1A00, 1, struct.pack("<I", 0x6064_0010)) == 0x06040041  # 32-bit object at 16
        assert refused(0x1C13, 1, struct.pack("<H", 0x1A07)) == 0x06090030  # no such PDO
        for index, sub, data in (
            (0x1C13, 0, b"\x00"),
            (0x1A00, 0, b"\x00"),
            (0x1A00, 1, struct.pack("<I", 0x6041_0010)),
            (0x1A00, 2, struct.pack("<I", 0x603F_0010)),
            (0x1A00, 0, b"\x02"),
            (0x1C13, 1, struct.pack("<H", 0x1A00)),
            (0x1C13, 0, b"\x01"),
        ):
            drive.sdo_write(index, sub, data)
        assert struct.unpack("<B", drive.sdo_read(0x1A00, 0))[0] == 2
    finally:
        m.close()
    out = tmp_path / "remapped.h5"
    r = bus_run(BUS_PLUCK, out, "duration_s=4")
    timing = timing_of(out)
    assert r.returncode == 0 and "verdict aborted" not in r.stdout, (r.stdout, r.stderr, timing["fault"])
    up = timing["bus"]["bring_up"]
    assert up["drive_remapped"] and not up["analog_reassigned"]
    entries = up["drive_inputs"]["pdos"][0]["entries"]
    assert entries == [0x6041_0010, 0x6064_0020, 0x606C_0020, 0x603F_0010, 0x6061_0008]


# The emulated rig differs from its rig file as test_identify's twin does: 0.25 ms more
# delay (the bus's own cycle comes on top of both), 2.5 % less M_c and a 30 Hz amplifier.
# No backlash: its apparent damping in air (docs/experiments.md) would swamp a 5e-4 target.
BUS_TRUTH = (
    "twin.substeps=4",
    "twin.backlash_m=0",
    'twin.truth={"loop.delay_s"=0.00475,"cylinder.M_c"=7.8,"load_cells.filter_cutoff_hz"=30.0}',
)
# what the shipped bus experiments set for a virtual machine's stalls in lockstep
BUS_SUPERVISOR = (
    "supervisor.deadline_tolerance_periods=50",
    "supervisor.max_missed_deadlines=2000",
    "supervisor.max_stale_ticks=400",
)


def test_calibrate_over_the_bus_finds_the_delay_and_auto_from_it_meets_the_damping_target(emulator, tmp_path):
    import numpy as np

    from vivrig.bus.emulate import twin_counterpart
    from vivrig.config import load_rig, read_toml, rig_from_dict
    from vivrig.design import Compensation, design_controller, from_nondimensional, predict
    from vivrig.experiments.freqresp import run_series

    emulator(BUS_FREQRESP, sets=BUS_TRUTH)
    ident_path = tmp_path / "identified.toml"
    sets = [a for s in BUS_SUPERVISOR for a in ("--set", s)]
    r = subprocess.run(
        [*MAIN_DEVICE, "calibrate", str(BUS_RIG), "--out", str(ident_path), "--omega-min", "10", "--points", "8",
         *sets],
        capture_output=True, text=True, timeout=400,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    ident = load_rig(ident_path)
    print(f"identified over the bus: delay {ident.loop.delay_s * 1e3:.4f} ms (truth 4.75), M_c "
          f"{ident.cylinder.M_c:.4f} kg (7.8), cut-off {ident.load_cells.filter_cutoff_hz:.3f} Hz (30)")  # fmt: skip
    # the emulated hardware's 3.75 ms and the bus's one cycle; the bound is 0.1 ms
    assert ident.loop.delay_s == pytest.approx(0.00475, abs=1e-4)
    assert ident.cylinder.M_c == pytest.approx(7.8, rel=0.02)
    assert ident.load_cells.filter_cutoff_hz == pytest.approx(30.0, rel=0.03)
    assert ident.backend.kind == "ethercat"  # the identified rig drives the same bus

    # `auto` from the rig file as shipped misses the target on this rig (the model says so at
    # 8 rad/s); from the identified rig it meets it over the bus, at 2.5 and 8 rad/s. At
    # m* = 8: with the bus's cycle in the delay, `auto` at m* = 4 keeps under 6 dB of gain
    # margin and is refused (docs/bus.md)
    omegas = (2.5, 8.0)
    nominal = load_rig(BUS_RIG)
    d = read_toml(BUS_RIG)
    d["loop"]["delay_s"], d["cylinder"]["M_c"], d["load_cells"]["filter_cutoff_hz"] = 0.00475, 7.8, 30.0
    truth = rig_from_dict(d)
    from_nominal = design_controller(nominal, from_nondimensional(nominal, 8.0, 0.1, 5.0), Compensation.auto)
    missed = np.abs(predict(truth, from_nominal.controller, np.array(omegas)).delta_zeta)
    assert missed.max() > 5e-4, missed
    exp = tmp_path / "freqresp.toml"
    exp.write_text(BUS_FREQRESP.read_text().replace('rig = "rig.toml"', f'rig = "{ident_path.name}"')
                   .replace('compensation = "none"', 'compensation = "auto"'))  # fmt: skip
    out = tmp_path / "series"
    argv = [
        *MAIN_DEVICE,
        "freqresp-series",
        str(exp),
        "--system",
        "5:0.1",
        "--m-star",
        "8",
        "--cycles",
        "10",
        "--out",
        str(out),
    ]
    r = subprocess.run([*argv, "--omega", "2.5", "--omega", "8"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    with (out / "freqresp.csv").open() as fh:
        bus = [float(row["zeta_s"]) for row in csv.DictReader(fh)]
    # the same runs on the in-process twin with the same truth
    twin_dir = tmp_path / "twin"
    twin_dir.mkdir()
    (twin_dir / ident_path.name).write_text(ident_path.read_text())
    twin_exp = twin_counterpart(exp, twin_dir)
    twin = [
        p.zeta_s
        for p in run_series(twin_exp, list(BUS_TRUTH), ((5.0, 0.1),), omegas, min_cycles=10, m_star=8.0)
    ]
    print(f"auto from the identification: ζ_s over the bus {bus}, on the twin {twin} (ζ_c = 0.1); "
          f"the nominal design's predicted |δζ| {missed}")  # fmt: skip
    # a frame later than lockstep's wait leaves its tick on the last inputs: on this VM that
    # moved one repeat's ζ_s at 8 rad/s by 3.1e-4 (benchmarks/run.py bus-identify, three
    # repeats); the others stayed within 1e-5 of the twin
    for zb, zt in zip(bus, twin, strict=True):
        assert abs(zb - 0.1) <= 5e-4
        assert abs(zb - zt) < 5e-4


@pytest.mark.parametrize(
    ("experiment", "fault", "reason"),
    [
        (BUS_FREQRESP, "drive_fault@1.0:0x2310", "drive fault 0x2310 (over-current)"),
        (BUS_FREQRESP, "analog_error@1.0:2", "an analog input reports an error"),
        (BUS_FREQRESP, "ignore_process_data@1.0:300", "working-counter mismatch"),
        (BUS_FREQRESP, "drop_frames@1.0:3000", "lost link"),
        # the pluck's release asks for 30 mm of travel that a jammed slide cannot make
        (BUS_PLUCK, "jam@1.0", "following error"),
    ],
)
def test_each_bus_fault_ends_in_a_controlled_stop_with_its_reason_and_the_data_kept(
    emulator, tmp_path, experiment, fault, reason
):
    emulator(experiment, fault)
    out = tmp_path / "fault.h5"
    r = bus_run(experiment, out, "duration_s=6")
    assert out.is_file(), (r.returncode, r.stdout, r.stderr)
    with h5py.File(out, "r") as f:
        assert f.attrs["verdict"] == "aborted"
        t = f["channels/t"][...]
        state = f["channels/state"][...]
    timing = timing_of(out)
    assert reason in (timing["fault"] or ""), timing["fault"]
    assert timing["trip"] == "backend fault"
    emcy = timing["bus"]["emergencies"]
    if fault.startswith("drive_fault"):
        # the drive's own emergency message, taken from its mailbox within the 50 exchanges
        # between looks, recorded with its time after the enable and its meaning
        assert [(e["code"], e["meaning"], e["register"]) for e in emcy] == [("0x2310", "over-current", 0x03)]
        assert timing["bus"]["emergencies_seen"] == 1 and 0.9 < emcy[0]["t_s"] < 1.3, emcy
    else:
        assert emcy == []
    # the record holds the run up to the fault and through the stop after it
    assert t[0] == 0.0 and t[-1] > 1.0
    assert state[-1] != 0


def test_a_link_set_down_mid_run_trips_as_a_lost_link(emulator, link, tmp_path):
    emulator(BUS_FREQRESP)
    out = tmp_path / "down.h5"
    proc = subprocess.Popen([*MAIN_DEVICE, "run", str(BUS_FREQRESP), "--out", str(out), "--set", "duration_s=8"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        from conftest import wait_for_samples

        assert wait_for_samples(out, 800, proc) >= 800  # 2 s at 400 Hz
        link.set_main_end(False)
        proc.wait(60)
    finally:
        link.set_main_end(True)
    timing = timing_of(out)
    assert "lost link" in (timing["fault"] or ""), timing["fault"]
    with h5py.File(out, "r") as f:
        assert f["channels/t"][-1] > 2.0


def test_killing_the_maindevice_leaves_the_drive_watchdog_to_stop_the_motor(emulator, tmp_path):
    emu = emulator(BUS_FREQRESP)
    out = tmp_path / "killed.h5"
    proc = subprocess.Popen([*MAIN_DEVICE, "run", str(BUS_FREQRESP), "--out", str(out), "--set", "duration_s=20"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    from conftest import wait_for_samples

    assert wait_for_samples(out, 1600, proc) >= 1600  # 4 s: the forcing is under way
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    wd = emu.wait_for(lambda e: e["event"] == "watchdog", 10.0)
    stopped = emu.wait_for(lambda e: e["event"] == "motor_stopped", 10.0)
    print(f"watchdog after {wd['after_last_frame_s'] * 1e3:.1f} ms without process data; motor "
          f"stopped {stopped['after_last_frame_s'] * 1e3:.1f} ms after the last frame")  # fmt: skip
    # the configured 100 ms, then a quick-stop ramp from at most the drive's velocity limit
    # (0.6 m/s at 60 m/s²)
    assert 0.1 <= wd["after_last_frame_s"] < 0.1 + 0.05
    assert stopped["after_last_frame_s"] < 0.1 + 0.05 + 0.6 / 60.0
    # and the record written until the kill is readable
    with h5py.File(out, "r", swmr=True) as f:
        assert len(f["channels/t"]) >= 1600
    assert not math.isnan(wd["v_at_trip"])


def test_the_whole_machine_held_up_past_the_watchdog_leaves_the_drive_in_op(emulator, tmp_path):
    """A virtual machine its host throttles stops every process on it at once: with two busy
    processes the bus tests' loops stood exactly 100 ms late, and the emulated drive, waking
    as late, counted that against the MainDevice and left OP. A hardware drive is never held
    up. Here the MainDevice is stopped, then the emulator, for 150 ms (past the 100 ms
    watchdog); the emulator resumes 5 ms before the MainDevice: its watchdog leaves its own
    gap out, sees 5 ms without outputs, and the run ends as planned."""
    from conftest import wait_for_samples

    emu = emulator(BUS_FREQRESP)
    out = tmp_path / "held.h5"
    proc = subprocess.Popen([*MAIN_DEVICE, "run", str(BUS_FREQRESP), "--out", str(out), "--set", "duration_s=8"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    assert wait_for_samples(out, 1600, proc) >= 1600  # 4 s: the forcing is under way
    main, drive = proc.pid, emu.proc.pid
    # one shell ahead of every other process, so that nothing comes between the signals
    hold = f"kill -STOP {main}; kill -STOP {drive}; sleep 0.15; kill -CONT {drive}; sleep 0.005; kill -CONT {main}"
    subprocess.run(["nice", "-n", "-20", "sh", "-c", hold], check=True)
    stdout, stderr = proc.communicate(timeout=60)
    assert "verdict aborted" not in stdout, (stdout, stderr, timing_of(out)["fault"])
    emu.stop()
    held = [e for e in emu.events if e["event"] == "held_up"]
    print(f"held up: {held}")
    assert any(e["gap_s"] >= 0.15 for e in held), emu.events
    assert not [e for e in emu.events if e["event"] == "watchdog"], emu.events
    stopped = next(e for e in emu.events if e["event"] == "stopped")
    assert stopped["watchdog_trips"] == 0 and stopped["own_stalls"] >= 1
    assert stopped["longest_own_stall_s"] >= 0.15


def test_a_sigterm_mid_run_on_the_bus_stops_the_drive_under_the_supervisor(emulator, tmp_path):
    """Every stop through the supervisor on the bus too: SIGTERM to a bus run ramps the
    drive's command to zero over the bus (where before the process died and left the drive to
    its watchdog), seals the record and exits 4."""
    from conftest import wait_for_samples
    from vivrig import exit_codes
    from vivrig.analysis.record import being_written

    emulator(BUS_FREQRESP)
    out = tmp_path / "term.h5"
    proc = subprocess.Popen([*MAIN_DEVICE, "run", str(BUS_FREQRESP), "--out", str(out), "--set", "duration_s=20"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    assert wait_for_samples(out, 1600, proc) >= 1600  # 4 s: the forcing is under way
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == exit_codes.INTERRUPTED, stdout + stderr
    assert not being_written(out)
    timing = timing_of(out)
    assert timing["interrupted_by"] == "SIGTERM" and timing["trip"] == "stop requested"
    assert [e["action"] for e in timing["supervisor_events"]] == ["controlled stop"]
    with h5py.File(out, "r") as f:
        assert f["channels/v_cmd"][-1] == 0.0


def test_an_emulator_restarted_mid_run_trips_the_run(emulator, tmp_path):
    emu = emulator(BUS_FREQRESP)
    out = tmp_path / "restart.h5"
    proc = subprocess.Popen([*MAIN_DEVICE, "run", str(BUS_FREQRESP), "--out", str(out), "--set", "duration_s=10"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    from conftest import wait_for_samples

    assert wait_for_samples(out, 800, proc) >= 800
    emu.stop()
    emulator(BUS_FREQRESP)
    proc.wait(60)
    timing = timing_of(out)
    assert timing["trip"] == "backend fault"
    assert any(k in (timing["fault"] or "") for k in ("lost link", "working-counter", "left OP")), timing[
        "fault"
    ]


def test_the_monitor_shows_the_buss_working_counter_errors_while_the_run_goes(emulator, tmp_path):
    """Five cycles in which the drive ignores its process data: below `wkc_limit`, so the run
    goes on, and the live page's timing counts them while it does."""
    import asyncio
    import socket

    import aiohttp

    emulator(BUS_FREQRESP, "ignore_process_data@1.0:5")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "watched.h5"
    argv = [*MAIN_DEVICE, "run", str(BUS_FREQRESP), "--out", str(out), "--set", "duration_s=8", "--monitor",
            "--monitor-at", f"127.0.0.1:{port}", "--linger", "3"]  # fmt: skip
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    async def watch() -> dict:
        deadline = time.time() + 60
        while time.time() < deadline:
            try:
                # a handshake that a loaded VM leaves unanswered is tried again, not waited on
                # for aiohttp's default five minutes (seen once in CI)
                timeout = aiohttp.ClientTimeout(total=None, sock_connect=5, sock_read=10)
                ws_timeout = aiohttp.ClientWSTimeout(ws_receive=10, ws_close=5)
                async with (
                    aiohttp.ClientSession(timeout=timeout) as s,
                    s.ws_connect(f"ws://127.0.0.1:{port}/ws", timeout=ws_timeout) as ws,
                ):
                    async for msg in ws:
                        if msg.type != aiohttp.WSMsgType.BINARY:
                            continue
                        n = struct.unpack_from("<I", msg.data)[0]
                        head = json.loads(msg.data[4 : 4 + n])
                        if head["timing"].get("bus_wkc_errors", 0) >= 5 or head["verdict"]:
                            return head
                await asyncio.sleep(0.2)  # closed by the server: asked again, not hammered
            except (aiohttp.ClientError, TimeoutError):
                await asyncio.sleep(0.2)  # the page is not up yet, or did not answer
        raise AssertionError("the monitor never showed the bus's counters")

    try:
        head = asyncio.run(watch())
    finally:
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
    assert head["verdict"] == "", head["verdict"]  # seen while the run was going
    tm = head["timing"]
    assert tm["bus_wkc_errors"] >= 5 and tm["bus_frames"] > 1000 and tm["bus_frames_lost"] == 0, tm
    final = timing_of(out)
    assert final["trip"] is None and final["bus"]["wkc_errors"] >= 5


def _bus_rig_variant(folder: Path, old: str, new: str) -> Path:
    """The shipped bus frequency-response experiment beside a copy of its rig with `old`
    replaced by `new` once; both the emulator and the run read that rig."""
    text = BUS_RIG.read_text()
    assert old in text
    (folder / "rig.toml").write_text(text.replace(old, new, 1))
    exp = folder / "freqresp.toml"
    exp.write_text(BUS_FREQRESP.read_text())
    return exp


def test_with_the_drive_on_its_own_clock_sync0_paces_its_cycles(emulator, tmp_path):
    """`exchange = "async"`: the emulated drive keeps wall-clock time and, with SYNC0 running,
    makes its cycles on the pulses: one per millisecond over the run, however the frames come."""
    exp = _bus_rig_variant(tmp_path, 'exchange = "lockstep"', 'exchange = "async"')
    emu = emulator(exp)
    out = tmp_path / "async.h5"
    bus_run(exp, out, "duration_s=4")
    emu.stop()
    sync0 = [e for e in emu.events if e["event"] == "sync0"]
    assert sync0 and sync0[0]["running"] and sync0[0]["cycle_s"] == pytest.approx(1e-3)
    stopped = next(e for e in emu.events if e["event"] == "stopped")
    b = timing_of(out)["bus"]
    assert b["distributed_clocks"]["synced"] == [0, 1]
    # the drive ran on its pulses from the first process data to the emulator's stop: at
    # least the run's 4 s of them, one per millisecond, none of them made up by free-running
    print(f"async with SYNC0: {stopped['drive_cycles']} drive cycles, {stopped['free_run_cycles']} free-run; "
          f"first pulse {sync0[0]['first_pulse_in_s'] * 1e3:.1f} ms after activation")  # fmt: skip
    assert stopped["drive_cycles"] >= 3_900 and stopped["free_run_cycles"] == 0, stopped
    with h5py.File(out, "r") as f:
        assert f.attrs["verdict"] != "aborted"


def test_without_distributed_clocks_the_bus_runs_on_frames_alone(emulator, tmp_path):
    """`distributed_clocks = false` (or SubDevices without SYNC): no SYNC0, the plain exchange,
    and the record says why."""
    exp = _bus_rig_variant(tmp_path, "[backend]\n", "[backend]\ndistributed_clocks = false\n")
    emu = emulator(exp)
    out = tmp_path / "plain.h5"
    bus_run(exp, out, "duration_s=3")
    emu.stop()
    dc = timing_of(out)["bus"]["distributed_clocks"]
    assert dc == {"sync0_period_s": None, "synced": [], "why_not": "backend.distributed_clocks = false",
                  "frame_after_sync0_s": None}  # fmt: skip
    assert not [e for e in emu.events if e["event"] == "sync0"]
    with h5py.File(out, "r") as f:
        assert f.attrs["verdict"] != "aborted" and len(f["channels/t"]) >= 1200


STOP_DURING_BRING_UP = """
import json, sys, threading, time
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import runner_for

L = load_experiment(sys.argv[1], ["duration_s=20"])
run, _ = runner_for(L)
errors, reads, started = [], [], threading.Event()

def watch():  # the live view's and the stop button's calls, from a thread of their own
    started.set()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            reads.append((time.monotonic(), run.live()["ticks"], run.phase()))
            if len(reads) == 1:
                run.request_stop()
            if reads[-1][2] == "stopped":
                return
        except Exception as e:
            errors.append(repr(e))
        time.sleep(0.002)

t = threading.Thread(target=watch)
t.start()
started.wait()
t0 = time.monotonic()
run.start()
t1 = time.monotonic()
while not run.is_done():
    run.drain(16384)
    time.sleep(0.01)
t.join()
out = run.outcome()
during = sum(1 for r in reads if t0 <= r[0] <= t1)
print(json.dumps({"errors": errors, "reads_during_bring_up": during, "bring_up_s": t1 - t0,
                  "trip": out["trip"], "trip_time": out["trip_time"], "sim_time": out["sim_time"]}))
"""


def test_the_live_view_reads_and_a_stop_reach_a_run_while_its_bus_comes_up(emulator, tmp_path):
    """Bringing the bus to OP takes tens of milliseconds here (a rig's takes longer: the
    distributed clocks' static drift compensation, slower SubDevices). A live view reading the run's timing meanwhile gets it, not an
    error (once it got "Already mutably borrowed", which made the monitor's websocket handler
    fail on every frame); and a stop asked meanwhile stops the run on its first ticks instead
    of being lost with a handle the started run no longer used."""
    emulator(BUS_FREQRESP)
    script = tmp_path / "stop_during_bring_up.py"
    script.write_text(STOP_DURING_BRING_UP)
    p = subprocess.run([sys.executable, str(script), str(BUS_FREQRESP)], capture_output=True, text=True,
                       timeout=120)  # fmt: skip
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout.strip().splitlines()[-1])
    assert got["errors"] == [], got
    assert got["reads_during_bring_up"] >= 3, got
    assert got["trip"] == "stop requested" and got["trip_time"] < 0.05, got
    assert got["sim_time"] < 2.0, got  # the stop's ramp and the after-stop time, not 20 s
