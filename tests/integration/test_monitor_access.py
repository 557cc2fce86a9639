"""Who the monitor answers: the Host header held to the served address (DNS rebinding), the
Origin held to the same names, never to the client's own Host, and an address beyond loopback
only with --public, which warns."""

import http.client
import subprocess
import sys

import pytest

from vivrig.errors import ConfigError
from vivrig.monitor.serve import parse_address, public_warning
from vivrig.monitor.server import MonitorServer, is_loopback, served_names
from vivrig.monitor.store import RunStore


@pytest.fixture
def server():
    s = MonitorServer(RunStore(), "127.0.0.1", 0, allow_stop=True).start()
    yield s
    s.stop()


def _get(port: int, path: str, host: str, origin: str | None = None, method: str = "GET") -> int:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    headers = {"Host": host} | ({"Origin": origin} if origin else {})
    conn.request(method, path, headers=headers)
    status = conn.getresponse().status
    conn.close()
    return status


def test_a_rebound_name_is_refused_and_the_served_names_are_answered(server):
    p = server.port
    assert _get(p, "/", f"127.0.0.1:{p}") == 200
    assert _get(p, "/", f"localhost:{p}") == 200
    # a page of attacker.example whose name now resolves to 127.0.0.1 sends its own name
    assert _get(p, "/", f"attacker.example:{p}") == 421
    assert _get(p, "/static/monitor.js", f"attacker.example:{p}") == 421
    assert _get(p, "/", "127.0.0.1:1") == 421  # another port is another origin


def test_the_origin_is_held_to_the_served_address_not_to_the_clients_host(server):
    p = server.port
    # before: Origin == "http://" + Host passed, so a rebound page (Host and Origin both its
    # own name) was let through; now the Host check refuses it first, and an Origin that is not
    # a served name is refused even with a good Host
    assert _get(p, "/stop", f"attacker.example:{p}", f"http://attacker.example:{p}", "POST") == 421
    assert _get(p, "/stop", f"127.0.0.1:{p}", f"http://attacker.example:{p}", "POST") == 403
    assert _get(p, "/stop", f"127.0.0.1:{p}", f"http://localhost:{p}", "POST") == 403  # the token, now
    assert not any(name.startswith("attacker") for name in server.hosts)


def test_served_names():
    assert served_names("127.0.0.1", 8765) == {"127.0.0.1:8765", "localhost:8765", "[::1]:8765"}
    anywhere = served_names("0.0.0.0", 8765)
    assert {"127.0.0.1:8765", "localhost:8765"} <= anywhere
    assert "0.0.0.0:8765" not in anywhere and all(n.endswith(":8765") for n in anywhere)
    assert served_names("192.0.2.7", 80) == {"192.0.2.7:80", "192.0.2.7"}  # a browser omits :80
    assert is_loopback("127.0.0.2") and is_loopback("localhost") and is_loopback("[::1]")
    assert not is_loopback("0.0.0.0") and not is_loopback("lab-pc.example")


def test_beyond_loopback_needs_public_and_is_warned():
    assert parse_address("127.0.0.1:8765") == ("127.0.0.1", 8765)
    with pytest.raises(ConfigError, match=r"--monitor-at '0\.0\.0\.0:8765' serves the page beyond.*--public"):
        parse_address("0.0.0.0:8765")
    assert parse_address("0.0.0.0:8765", public=True) == ("0.0.0.0", 8765)
    assert public_warning("127.0.0.1", True) is None
    warning = public_warning("0.0.0.0", True)
    assert warning and "plain HTTP" in warning and "stop token travels unencrypted" in warning


def test_the_cli_refuses_a_public_address_without_public(tmp_path):
    got = subprocess.run([sys.executable, "-m", "vivrig.cli", "run", "vcta/free.toml", "--monitor",
                          "--monitor-at", "0.0.0.0:0", "--allow-stop", "--out", str(tmp_path / "r.h5")],
                         capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert got.returncode != 0 and "--public" in got.stdout + got.stderr
    assert "Traceback" not in got.stderr and not (tmp_path / "r.h5").exists()


def test_public_serves_and_warns(tmp_path):
    got = subprocess.run([sys.executable, "-m", "vivrig.cli", "run", "vcta/free.toml", "--monitor", "--public",
                          "--monitor-at", "0.0.0.0:0", "--linger", "0", "--set", "duration_s=2",
                          "--out", str(tmp_path / "r.h5")], capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert got.returncode == 0, got.stderr[-2000:]
    assert "warning: the monitor is served on 0.0.0.0 over plain HTTP" in " ".join(got.stdout.split())
