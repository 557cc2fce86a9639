"""Passes EtherCAT frames between the MainDevice's link and KickCAT's simulator, setting on each
frame coming back the locally administered bit of its source MAC address, as a real ESC does
on port 0 and KickCAT does not (docs/bus.md, "Against KickCAT's SubDevice"). ethercrab tells
its own outgoing frames from answered ones by that bit.

    python kickcat_relay.py MAIN_SIDE_IFACE SIMULATOR_SIDE_IFACE
"""

from __future__ import annotations

import select
import socket
import sys

ETHERCAT = 0x88A4


def raw(iface: str) -> socket.socket:
    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETHERCAT))
    s.bind((iface, ETHERCAT))
    return s


def relay(main_side: str, simulator_side: str) -> None:
    main, sim = raw(main_side), raw(simulator_side)
    print("relaying", flush=True)
    while True:
        for s in select.select([main, sim], [], [])[0]:
            frame, addr = s.recvfrom(2048)
            if addr[2] == socket.PACKET_OUTGOING:
                continue
            if s is main:
                sim.send(frame)
            else:
                main.send(bytes([*frame[:6], frame[6] | 0x02, *frame[7:]]))


if __name__ == "__main__":
    relay(sys.argv[1], sys.argv[2])
