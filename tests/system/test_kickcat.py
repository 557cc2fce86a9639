"""vivrig's MainDevice against an EtherCAT SubDevice this project did not write: KickCAT's
emulated ESC with its CiA 402 drive (third_party/kickcat, CeCILL-C, built by `make test`),
served by its network simulator on a veth pair in a network namespace. A relay between the
two sets the source-MAC bit KickCAT leaves clear (docs/bus.md, "Against KickCAT's
SubDevice"). What a lab's control engineer does first with a new drive is checked: the scan
reads its identity, state, clocks and PDOs over CoE, and a commissioning maps it as it is,
puts it in mode 9 and walks it through CiA 402 as far as it goes.

These tests need root, iproute2 and the built simulator; without them they fail and say so,
they are not skipped."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from vivrig.bus.vlink import VirtualLink, missing

pytestmark = pytest.mark.realtime  # a SubDevice on the wall clock over a veth pair

ROOT = Path(__file__).resolve().parents[2]
VIVRIG = str(Path(sys.executable).parent / "vivrig")
SIMULATOR = ROOT / ".venv" / "kickcat" / "simulation" / "network_simulator"
DRIVE = ROOT / "third_party" / "kickcat" / "simulation" / "slave_configs" / "ecat402-drive.json"
RELAY = Path(__file__).with_name("kickcat_relay.py")


@pytest.fixture(scope="module")
def kickcat():
    lack = missing()
    if lack is not None:
        pytest.fail(f"the KickCAT tests need {lack}; they are not skipped", pytrace=False)
    if not SIMULATOR.exists():
        pytest.fail(f"{SIMULATOR} is not built: run 'make kickcat' (make test does)", pytrace=False)
    with VirtualLink("vkc") as link:
        ns = ["ip", "-n", link.namespace]
        subprocess.run([*ns, "link", "add", "kc0", "type", "veth", "peer", "name", "kc1"], check=True)
        for i in ("kc0", "kc1"):
            subprocess.run([*ns, "link", "set", i, "up"], check=True)
        relay = subprocess.Popen(
            link.in_namespace([sys.executable, str(RELAY), link.sub_end, "kc0"]),
            stdout=subprocess.PIPE, text=True,
        )  # fmt: skip
        assert relay.stdout is not None and relay.stdout.readline().strip() == "relaying"
        sim = subprocess.Popen(
            link.in_namespace([str(SIMULATOR), "-i", "kc1", "-s", str(DRIVE)]),
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            yield link
        finally:
            for p in (sim, relay):
                p.terminate()
                p.wait(timeout=10)


def scan(link: VirtualLink) -> dict:
    """`vivrig bus scan --json`, tried until the simulator answers (it opens its socket a moment
    after it starts): at most 20 tries, each bounded by the scan's own timeouts."""
    for _ in range(20):
        r = subprocess.run(
            [VIVRIG, "bus", "scan", link.main_end, "--json"], capture_output=True, text=True, timeout=60
        )
        if r.returncode == 0 and json.loads(r.stdout)["subdevices"]:
            return json.loads(r.stdout)
    raise AssertionError(f"KickCAT's simulator never answered a scan: {r.stdout} {r.stderr}")


def test_the_scan_reads_kickcats_drive_identity_state_clocks_and_pdos(kickcat):
    """KickCAT's ESI (ecat402-drive.xml) gives vendor 0x0000029c, product 0x03b11002, 64-bit
    distributed clocks, and a CiA 402 RxPDO 0x1600 and TxPDO 0x1A00: vivrig reads them from
    its SII and over CoE, as it does on its own emulator."""
    found = scan(kickcat)
    (sd,) = found["subdevices"]
    assert (sd["vendor"], sd["product"], sd["name"]) == ("0x0000029c", "0x03b11002", "EVS-NET-01"), sd
    assert sd["state"] == "Pre-Operational" and sd["distributed_clocks"] == "Bits64", sd
    assert sd["al_status_code"] == "0x0000: No error"
    pdos = {(p["direction"], p["pdo"]): [e.split(":")[0] for e in p["entries"]] for p in sd["pdos"]}
    assert pdos == {
        ("outputs", "0x1600"): ["0x6040", "0x607a", "0x60ff", "0x6060"],
        ("inputs", "0x1a00"): ["0x6041", "0x6064", "0x606c", "0x6061"],
    }, pdos


def commission(link: VirtualLink, mode: str) -> str:
    """`vivrig bus commission` in `mode`, which must stop before any motion with the
    configuration-error code and a message, not a traceback: the message."""
    r = subprocess.run(
        [VIVRIG, "bus", "commission", link.main_end, "--counts-per-m", "1e6", "--mode", mode, "--json"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    err = " ".join(r.stderr.split())
    assert r.returncode == 2 and "Traceback" not in err and not r.stdout, (r.stdout, err)
    return err


def test_commissionings_map_kickcats_drive_as_it_is_and_stop_on_what_its_inputs_show(kickcat):
    """The drive's own mapping is used (it has every object the loop needs but 0x603F); the
    mode is written into its mapped 0x6060 and checked, in OP, in its mapped 0x6061, from
    exchanges with the right working counter only. KickCAT's DS402 motor acts on the outputs
    the previous session wrote last, not on this session's (docs/bus.md): the first
    commissioning after the simulator starts finds no mode in force; the next, asking for CSP,
    finds the first one's CSV; the third finds its CSP, is at "ready to switch on" (the last
    session's shutdown, 0x0006) and does not follow its "switch on" (0x0007). Each stops
    there, naming what it asked for and what the drive showed."""
    scan(kickcat)
    assert (
        "asked for cyclic synchronous velocity (mode 9); in OP the drive's inputs still show no mode (mode 0) in 0x6061"
        in commission(kickcat, "csv")
    )
    assert (
        "asked for cyclic synchronous position (mode 8); in OP the drive's inputs still show cyclic synchronous velocity (mode 9)"
        in commission(kickcat, "csp")
    )
    assert (
        "the drive did not reach switched on: statusword 0x0031, error code 0x0000 (no error)"
        in commission(kickcat, "csp")
    )
