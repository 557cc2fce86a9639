"""A virtual EtherCAT link: a veth pair with one end in a network namespace of its own, where
the emulator serves, and the other in this one, for the MainDevice. Made and removed with
iproute2; needs root or CAP_NET_ADMIN."""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass


class LinkError(RuntimeError):
    """iproute2 refused to make or change the link; the message is its own."""


def _quiet(*args: str) -> None:
    subprocess.run(["ip", *args], capture_output=True, text=True, check=False)


def _checked(args: tuple[str, ...]) -> subprocess.CompletedProcess[str]:
    r = subprocess.run(["ip", *args], capture_output=True, text=True, check=False)
    if r.returncode != 0:
        raise LinkError(f"ip {' '.join(args)}: {r.stderr.strip() or r.stdout.strip()}")
    return r


def missing() -> str | None:
    """What this machine lacks for a virtual link, or None."""
    if shutil.which("ip") is None:
        return "the `ip` command (Debian package iproute2)"
    if os.geteuid() != 0:
        return "root (or CAP_NET_ADMIN and CAP_NET_RAW) to make a network namespace and open raw sockets"
    return None


@dataclass
class VirtualLink:
    """`with VirtualLink("vr") as link:` makes namespace `vr-ns` holding `vr1`; `vr0` stays
    here. Both go on exit, also after an error."""

    name: str = "vivrig"

    @property
    def namespace(self) -> str:
        return f"{self.name}-ns"

    @property
    def main_end(self) -> str:
        return f"{self.name}0"

    @property
    def sub_end(self) -> str:
        return f"{self.name}1"

    def up(self) -> VirtualLink:
        lack = missing()
        if lack is not None:
            raise LinkError(f"a virtual EtherCAT link needs {lack}")
        self.down()
        _checked(("netns", "add", self.namespace))
        _checked(
            (
                "link",
                "add",
                self.main_end,
                "type",
                "veth",
                "peer",
                "name",
                self.sub_end,
                "netns",
                self.namespace,
            )
        )
        _checked(("link", "set", self.main_end, "up"))
        _checked(("-n", self.namespace, "link", "set", self.sub_end, "up"))
        _checked(("-n", self.namespace, "link", "set", "lo", "up"))
        return self

    def down(self) -> None:
        _quiet("link", "del", self.main_end)
        _quiet("netns", "del", self.namespace)

    def set_main_end(self, up: bool) -> None:
        """Set the MainDevice's end down (a cut cable) or up again."""
        _checked(("link", "set", self.main_end, "up" if up else "down"))

    def in_namespace(self, argv: list[str]) -> list[str]:
        return ["ip", "netns", "exec", self.namespace, *argv]

    def __enter__(self) -> VirtualLink:
        return self.up()

    def __exit__(self, *exc: object) -> None:
        self.down()
