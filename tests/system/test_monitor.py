"""The live monitor against a twin run that is going on, in real Chromium (Playwright, Debian's
chromium, no `playwright install`), and its server's security and load behaviour."""

import asyncio
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from contextlib import contextmanager

import aiohttp
import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vivrig.errors import ConfigError
from vivrig.monitor.envelope import envelope
from vivrig.monitor.serve import parse_address

pytestmark = pytest.mark.realtime  # real-time runs watched by a browser


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 3000),
    bins=st.integers(1, 700),
    seed=st.integers(0, 2**31),
    lo=st.floats(0.0, 0.9),
    width=st.floats(0.05, 1.0),
)
def test_the_envelope_keeps_every_peak(n, bins, seed, lo, width):
    """Per bin min/max: over any window the bins' extremes are the samples' extremes."""
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 1.0, n))
    x = rng.normal(size=(n, 3)) * [1.0, 1e-3, 1e3]
    t0, t1 = lo, min(lo + width, 1.0)
    _, mins, maxs = envelope(t, x, t0, t1, bins)
    inside = (t >= t0) & (t <= t1)
    if inside.any():
        np.testing.assert_array_equal(np.nanmax(maxs, axis=0), x[inside].max(axis=0))
        np.testing.assert_array_equal(np.nanmin(mins, axis=0), x[inside].min(axis=0))
    else:
        assert np.isnan(maxs).all()


def test_a_bad_address_is_named():
    assert parse_address("127.0.0.1:0") == ("127.0.0.1", 0)
    for bad in ("8765", "localhost:http", ":80", "host:70000"):
        with pytest.raises(ConfigError, match="HOST:PORT"):
            parse_address(bad)


def test_the_monitor_shows_the_analysis_of_the_run_so_far():
    """Once the motion is steady the page gets the per-cycle A/D and C_lv (Eqs. 1–7): at the
    end of a run, the same numbers the analysis of its record gives."""
    from vivrig.analysis import Options, analyze
    from vivrig.monitor.sink import MonitorSink
    from vivrig.monitor.store import RunStore
    from vivrig.runtime.experiment import load_experiment
    from vivrig.runtime.run import execute
    from vivrig.runtime.sinks import ArraySink
    from vivrig.shipped import example

    store, memory = RunStore(), ArraySink()
    L = load_experiment(example("vcta/free.toml"), ["duration_s=100", "structure.omega_n=4.0"])
    # simulated time outruns any live sink, which then drops blocks (counted); a queue long
    # enough for the whole run keeps every sample, so the two analyses see the same data
    execute(L, sinks=[MonitorSink(store, max_blocks=100_000), memory])
    assert store.dropped_samples == 0
    st = store.steady
    want = analyze(memory.record(), Options(skip_s=0.0))
    assert st["cycles"] == want.n_cycles > 10
    assert st["mean"]["A_D"] == want.summary["A_D"][0] and 0.9 < st["mean"]["A_D"] < 1.3
    assert st["last"]["C_lv"] == float(want.cycles["C_lv"][-1])
    header, _ = store.frame(10.0, 100)
    assert header["steady"] == st
    y, y_cmd = memory["channels/y"], memory["channels/y_cmd"]
    last = memory["channels/t"] >= memory["channels/t"][-1] - 10.0
    assert header["following_error"]["now"] == pytest.approx(y_cmd[-1] - y[-1])
    assert header["following_error"]["max_abs_window"] == pytest.approx(np.max(np.abs(y_cmd - y)[last]))


def test_a_busy_port_is_a_message_not_a_traceback():
    from vivrig.monitor.server import MonitorServer
    from vivrig.monitor.store import RunStore

    first = MonitorServer(RunStore(), "127.0.0.1", 0).start()
    try:
        with pytest.raises(ConfigError, match=f"127.0.0.1:{first.port}.*another HOST:PORT"):
            MonitorServer(RunStore(), "127.0.0.1", first.port).start()
    finally:
        first.stop()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(tmp_path, name, sets, *flags, linger: str | None = "30", sigint_ignored: bool = False):
    port = _free_port()
    out = tmp_path / f"{name}.h5"
    cmd = [sys.executable, "-m", "vivrig.cli", "run", "vcta/free.toml", "--realtime", "--out", str(out),
           "--monitor", "--monitor-at", f"127.0.0.1:{port}", *(("--linger", linger) if linger else ()), *flags]  # fmt: skip
    for s in sets:
        cmd += ["--set", s]
    # a job a shell starts in the background without job control inherits SIGINT ignored
    ignore = (lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if sigint_ignored else None
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                            preexec_fn=ignore)  # fmt: skip
    url = f"http://127.0.0.1:{port}/"
    deadline = time.time() + 60
    while time.time() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                break
        except OSError:
            time.sleep(0.2)
    else:
        proc.kill()
        raise AssertionError(f"the monitor never came up: {proc.stderr.read()[-2000:]}")
    return proc, url, out


def _said(proc, text: str) -> None:
    """Read the process's output until a line holds `text` (its end without it fails)."""
    line = proc.stdout.readline()
    while line and text not in " ".join(line.split()):
        line = proc.stdout.readline()
    assert line, f"the process ended without saying {text!r}: {proc.stderr.read()[-2000:]}"


def _token(proc) -> str:
    line = proc.stdout.readline()
    while line and "stop token:" not in line:
        line = proc.stdout.readline()
    return line.split("stop token:")[1].split()[0]


def _browser(pw):
    chromium = shutil.which("chromium")
    assert chromium, "Debian's chromium is missing: `make test` installs it (apt-get install chromium)"
    return pw.chromium.launch(executable_path=chromium, args=["--no-sandbox"])


async def _clients(url: str, n: int, seconds: float) -> dict:
    """`n` clients reading frames and one that connects and never reads."""
    ws_url = url.replace("http", "ws") + "ws"
    frames = [0] * n

    async def reader(i):
        async with aiohttp.ClientSession() as s, s.ws_connect(ws_url) as ws:
            end = time.time() + seconds
            while time.time() < end:
                m = await ws.receive(timeout=20)  # frames come at 20 Hz; a busy 2-core VM may lag
                frames[i] += m.type == aiohttp.WSMsgType.BINARY

    async def stalled():
        async with aiohttp.ClientSession() as s, s.ws_connect(ws_url, max_msg_size=0) as ws:
            ws._response.connection.transport.pause_reading()  # reads nothing from now on
            await asyncio.sleep(seconds)

    await asyncio.gather(*(reader(i) for i in range(n)), stalled())
    return {"frames": frames}


def _aside(coro):
    """Run a coroutine on a thread of its own: Playwright's sync API holds this thread's loop."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as ex:
        return ex.submit(asyncio.run, coro).result()


async def _cross_origin(url: str) -> int:
    async with aiohttp.ClientSession() as s:
        try:
            async with s.ws_connect(
                url.replace("http", "ws") + "ws", headers={"Origin": "http://evil.example"}
            ):
                return 101
        except aiohttp.WSServerHandshakeError as err:
            return err.status


def test_a_running_twin_in_the_browser(tmp_path):
    """One real-time run with --allow-stop: every channel shown, the envelope's extremes equal
    the record's, a reconnect, 20 clients and a stalled one, cross-origin refused, the wrong
    token refused and the right one stopping the run through the supervisor."""
    from playwright.sync_api import sync_playwright

    # the stop ends it; a VM's scheduling stalls must not end it first by missed deadlines
    # (seen once in CI): this test is about the page, tests/integration/test_safety.py about deadlines
    sets = ["duration_s=60", "supervisor.max_missed_deadlines=1000000"]
    proc, url, out = _start(tmp_path, "run", sets, "--allow-stop")
    try:
        token = _token(proc)
        with sync_playwright() as pw:
            browser = _browser(pw)
            page = browser.new_page(
                viewport={"width": 1280, "height": 900}, bypass_csp=True
            )  # lets the test wait on page state
            page.goto(url)
            page.wait_for_function("window.vivrig.frames > 5", timeout=20000)
            channels = page.evaluate("window.vivrig.header.channels")
            shown = page.eval_on_selector_all("#numbers div", "els => els.map(e => e.dataset.channel)")
            assert (
                shown == channels
                and len(channels) >= 15
                and {"y", "lift_a", "lift_b", "drag", "v_cmd"} <= set(channels)
            )
            assert page.is_visible("#stop")
            # the loop's timing as it accumulates: ticks, compute, lateness, overruns
            page.wait_for_function("window.vivrig.header.timing.ticks > 1000", timeout=20000)
            assert "compute p50" in page.text_content("#timing") and "overruns" in page.text_content(
                "#timing"
            )
            # a page that loses its socket reconnects and carries on
            before = page.evaluate("window.vivrig.frames")
            page.evaluate("window.vivrig.ws.close()")
            page.wait_for_function(
                f"window.vivrig.connected && window.vivrig.frames > {before + 5}", timeout=20000
            )
            load = _aside(_clients(url, 20, 6.0))
            assert min(load["frames"]) > 20, load
            assert _aside(_cross_origin(url)) == 403
            # the wrong token does nothing; the right one asks the supervisor for its stop
            wrong = page.evaluate(
                "fetch('/stop', {method: 'POST', headers: {'X-Vivrig-Token': 'nope'}}).then(r => r.status)"
            )
            assert wrong == 403
            assert page.evaluate("window.vivrig.header.verdict") == ""
            page.fill("#token", token)
            page.click("#stop")
            page.wait_for_function("window.vivrig.header.verdict !== ''", timeout=20000)
            header = page.evaluate("window.vivrig.header")
            assert header["verdict"] == "aborted" and "requested" in header["reason"]
            assert header["dropped_clients"] >= 1 and header["dropped_samples"] == 0
            latency = page.evaluate("window.vivrig.latency")
            # the whole run, against its record
            page.click("button[data-window='0']")
            page.wait_for_function("window.vivrig.header.window[0] === 0", timeout=10000)
            page.wait_for_timeout(500)
            got = page.evaluate(
                "(() => { const v = window.vivrig, h = v.header; const r = {}; for (const c of h.channels)"
                " r[c] = [Math.min(...v.mins[c].filter(x => !isNaN(x))), Math.max(...v.maxs[c].filter(x => !isNaN(x)))];"
                " return [h.window, r]; })()"
            )
            page.screenshot(path=str(tmp_path / "monitor.png"), full_page=True)
            browser.close()
        with h5py.File(out) as f:
            t = f["channels/t"][...]
            (t0, t1), extremes = got
            inside = (t >= t0) & (t <= t1)
            for c, (lo, hi) in extremes.items():
                v = f[c if "/" in c else f"channels/{c}"][...][inside]
                assert lo == pytest.approx(v.min(), rel=1e-6, abs=1e-9), c
                assert hi == pytest.approx(v.max(), rel=1e-6, abs=1e-9), c
            assert f.attrs["verdict"] == "aborted"
            monitored = {k: f["channels"][k][...] for k in f["channels"]}
        # the display latency is wall-clock time, so the benchmark measures it (`benchmarks/run.py
        # monitor`); here, only that the page measured it on every frame it drew
        assert len(latency) > 20 and np.all(np.isfinite(latency))
        # the page, its 20 readers and the stalled one changed nothing the loop recorded: up to
        # the stop, the record equals the same run's without a monitor, in simulated time
        alone = tmp_path / "alone.h5"
        subprocess.run([sys.executable, "-m", "vivrig.cli", "run", "vcta/free.toml", "--out", str(alone),
                        *(a for s in sets for a in ("--set", s))], check=True, capture_output=True, cwd=tmp_path)  # fmt: skip
        t_stop = header["trips"][0]["t"]
        before = monitored["t"] < t_stop
        assert before.sum() > 4000  # ten seconds of it at least
        with h5py.File(alone) as f:
            for c, v in monitored.items():
                assert np.array_equal(v[before], f["channels"][c][...][: before.sum()]), c
    finally:
        proc.kill()


def _tick_rows(png: bytes, gutter: int) -> int:
    """Read off a chart's screenshot: how many separate rows of dark text its value axis (the
    left `gutter` pixels) holds, i.e. how many tick labels a reader sees."""
    from io import BytesIO

    from PIL import Image

    im = np.asarray(Image.open(BytesIO(png)).convert("L"))
    top = 40  # below the title
    dark = (im[top:, 8:gutter] < 110).any(axis=1)
    return int(np.sum(np.diff(dark.astype(int)) == 1) + dark[0])


_AXES = """Object.values(window.vivrig.charts).map(c => ({title: c.plot.root.querySelector('.u-title').textContent,
  key: c.group.title, values: c.plot.axes[1]._values || [], levels: c.group.levels || null}))"""


def test_every_panel_reads_and_the_end_stays_on_the_page(tmp_path):
    """Each panel: a unit in its title and at least two tick labels, read off its screenshot;
    `state` as named steps. After the run the page keeps the verdict and the record's path,
    the server stays (no --linger: until the page is closed) until Ctrl-C, and the page still
    shows the end once the server has gone. Then `vivrig monitor RUN.h5` on the sealed record
    shows its timing and its per-cycle analysis, and ends when its page is closed."""
    from playwright.sync_api import sync_playwright

    from vivrig.runtime.channels import PHASES

    sets = ["duration_s=20", "structure.omega_n=4.5", "supervisor.max_missed_deadlines=1000000"]
    # started with SIGINT ignored, as CI's background jobs are: Ctrl-C must end the kept page all the same
    proc, url, out = _start(tmp_path, "end", sets, linger=None, sigint_ignored=True)
    try:
        with sync_playwright() as pw:
            browser = _browser(pw)
            page = browser.new_page(viewport={"width": 1280, "height": 900}, bypass_csp=True)
            page.goto(url)
            page.wait_for_function(
                "window.vivrig.frames > 5 && window.vivrig.header.t_run > 3", timeout=30000
            )
            page.wait_for_timeout(300)  # one more draw
            page.screenshot(path=str(tmp_path / "mid-run.png"), full_page=True)
            axes = page.evaluate(_AXES)
            assert len(axes) >= 10
            for a in axes:
                assert re.search(r"\[[^\]]+\]$", a["title"]), a["title"]  # a unit (or "phase", "–")
                assert len([v for v in a["values"] if v]) >= 2, a
                if not a["levels"]:  # written exactly: equal steps between the labels as read
                    read = np.array([float(v) for v in a["values"] if v])
                    steps = np.diff(read)
                    assert np.all(steps > 0) and np.ptp(steps) <= 1e-9 * max(1.0, np.abs(read).max()), a
            state = next(a for a in axes if a["key"] == "state")
            assert state["title"] == "state [phase]" and state["levels"] == list(PHASES)
            assert state["values"] == list(PHASES)
            u = next(a for a in axes if a["key"] == "u")  # the tow speed of 0.25 m/s, not at a lone "0" tick
            assert u["title"] == "u [m/s]" and 0.2 <= max(float(v) for v in u["values"] if v) < 0.4
            charts = page.query_selector_all("#charts > div")
            for div, a in zip(charts, axes, strict=True):
                assert _tick_rows(div.screenshot(), 72) >= 2, a["key"]
            page.wait_for_function("window.vivrig.header.verdict !== ''", timeout=60000)
            page.wait_for_timeout(300)
            live_steady = page.text_content("#steady")
            live_limits = page.evaluate("window.vivrig.header.limits")
            assert proc.poll() is None  # the page is open: the server stays
            # Ctrl-C once the run is over and the page is kept: a SIGINT while the run is still
            # ending is the run's controlled stop, which it no longer needs (seen once in CI)
            _said(proc, "monitor: the page stays up at")
            proc.send_signal(signal.SIGINT)
            assert proc.wait(60) == 0, proc.stderr.read()[-2000:]
            page.wait_for_function("document.querySelector('#link').textContent.includes('stopped serving')",
                                   timeout=30000)  # fmt: skip
            verdict = page.text_content("#verdict")
            assert page.is_visible("#verdict") and verdict.startswith("run over: ")
            assert f"record: {out}" in verdict
            page.screenshot(path=str(tmp_path / "after-end.png"), full_page=True)
            with h5py.File(out) as f:
                assert f"run over: {f.attrs['verdict']}" in verdict
            # the sealed record, as `vivrig monitor RUN.h5` shows it
            port = _free_port()
            mon = subprocess.Popen([sys.executable, "-m", "vivrig.cli", "monitor", str(out), "--at", f"127.0.0.1:{port}"],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
            for _ in range(300):
                try:
                    with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                        break
                except OSError:
                    time.sleep(0.1)
            rec = browser.new_page(viewport={"width": 1280, "height": 900}, bypass_csp=True)
            rec.goto(f"http://127.0.0.1:{port}/")
            rec.wait_for_function(
                "window.vivrig.header && window.vivrig.header.verdict !== ''", timeout=30000
            )
            rec.wait_for_function("window.vivrig.header.steady.cycles !== undefined", timeout=30000)
            rec.wait_for_timeout(300)
            timing, steady = rec.text_content("#timing"), rec.text_content("#steady")
            with h5py.File(out) as f:
                ticks = json.loads(f.attrs["timing"])["ticks"]
            assert f"loop: {ticks} ticks" in timing and "overruns" in timing
            assert steady == live_steady and "steady cycles" in steady and "mean A/D" in steady
            assert rec.evaluate("window.vivrig.header.limits") == live_limits  # the same limit lines
            assert f"record: {out}" in rec.text_content("#verdict")
            rec.screenshot(path=str(tmp_path / "record.png"), full_page=True)
            rec.close()  # the last page closed: the follower's server ends by itself
            assert mon.wait(60) == 0, mon.stderr.read()[-2000:]
            browser.close()
    finally:
        proc.kill()


def test_a_two_axis_run_shows_its_in_line_axis_with_its_own_travel(tmp_path):
    """A two-axis tow: the page charts the in-line position against the in-line travel and the
    in-line command, beside the cross-flow ones."""
    from playwright.sync_api import sync_playwright

    sets = [
        "duration_s=15",
        "supervisor.max_missed_deadlines=1000000",
        "structure.inline={frequency_ratio=2.0}",
    ]
    proc, url, _ = _start(tmp_path, "two", sets)
    try:
        with sync_playwright() as pw:
            browser = _browser(pw)
            page = browser.new_page(viewport={"width": 1280, "height": 900}, bypass_csp=True)
            page.goto(url)
            page.wait_for_function("window.vivrig.frames > 5", timeout=20000)
            h = page.evaluate("window.vivrig.header")
            assert {"x", "x_cmd", "vx_cmd", "y", "v_cmd"} <= set(h["channels"])
            assert h["limits"]["inline_soft_travel"] == 0.09 and h["limits"]["inline_hard_travel"] == 0.15
            titles = page.evaluate("Object.keys(window.vivrig.charts)")
            assert "in-line position" in titles and "in-line velocity command" in titles
            assert "x" not in titles  # grouped, not left as a small chart of its own
            browser.close()
    finally:
        proc.kill()


def _frames_late(v: dict, trip_t: float) -> tuple[int, int]:
    """Counted, not timed: how many frames after the first whose data reached the trip's run
    time the page first carried the trip (at most 0, whatever the machine's load: the trip
    comes with its sample's frame, and `t_run` may trail it by a sample), and which draw after the trip arrived first showed the banner (1: the next; the
    browser chooses when to draw, so draws, not frames, are what the page controls)."""
    times, frames = v["runTimes"], v["frames"]
    reached = frames - len(times) + 1 + next(i for i, t in enumerate(times) if t >= trip_t)
    return v["tripFrame"] - reached, v["bannerDraw"] - v["tripDraw"]


def test_a_trip_shows_in_the_banner_on_the_frame_that_carries_it_and_the_page_is_read_only(tmp_path):
    """A travel runaway injected through the fault wrapper; no --allow-stop: no control."""
    from playwright.sync_api import sync_playwright

    # Chromium shares the two cores with the run: a deadline trip before the fault would test
    # the wrong trip, so deadlines are counted but do not trip here.
    sets = ["duration_s=8", 'faults=[{kind="velocity",at_s=3.0}]', "supervisor.max_missed_deadlines=1000000"]
    procs = []
    try:
        with sync_playwright() as pw:
            # Chromium first, then the run: a loaded machine may take seconds to start it, and
            # those must not come out of the 3 s before the trip
            browser = _browser(pw)
            page = browser.new_page(bypass_csp=True)
            proc, url, _ = _start(tmp_path, "trip", sets)
            procs.append(proc)
            page.goto(url)
            page.wait_for_function("window.vivrig.frames > 2", timeout=20000)
            assert page.is_hidden("#control")
            status = page.evaluate(
                "fetch('/stop', {method: 'POST', headers: {'X-Vivrig-Token': 'x'}}).then(r => r.status)"
            )
            assert status == 403
            page.wait_for_selector("#banner:not([hidden])", timeout=20000)
            v = page.evaluate("window.vivrig")
            browser.close()
        h = v["header"]
        trip = h["trips"][0]
        assert trip["phase"] in ("stopping", "e-stopped")
        carried, shown = _frames_late(v, trip["t"])
        assert carried <= 0 and shown == 1, (carried, shown)  # never withheld; the next draw
        assert 3.0 <= trip["t"] < 4.0
    finally:
        for proc in procs:
            proc.kill()


def test_the_page_works_in_firefox(tmp_path):
    """Debian's Firefox ESR over WebDriver BiDi (tests/system/firefox_bidi.py): every channel with its
    number and unit, the strip charts drawn, a reconnect, and a trip in the banner on the
    frame that carries it, as in Chromium."""
    from firefox_bidi import Firefox

    sets = ["duration_s=14", 'faults=[{kind="velocity",at_s=8.0}]', "supervisor.max_missed_deadlines=1000000"]
    procs = []

    async def look() -> dict:
        # Firefox first, then the run: a loaded machine may take seconds to start Firefox, and
        # those must not come out of the 8 s before the trip
        async with Firefox() as ff:
            proc, url, _ = _start(tmp_path, "firefox", sets)
            procs.append(proc)
            await ff.goto(url)
            await ff.wait_for("window.vivrig && window.vivrig.frames > 5")
            got = {
                "agent": await ff.evaluate("navigator.userAgent"),
                "channels": await ff.evaluate("window.vivrig.header.channels"),
                "units": await ff.evaluate("window.vivrig.header.units"),
                "numbers": await ff.evaluate(
                    "[...document.querySelectorAll('#numbers div')].map(e => [e.dataset.channel, e.textContent])"
                ),
                "charts": await ff.evaluate(
                    "[...document.querySelectorAll('canvas')].filter(c => c.width > 100 && c.height > 50).length"
                ),
            }
            before = await ff.evaluate("window.vivrig.frames")
            await ff.evaluate("window.vivrig.ws.close()")
            await ff.wait_for(f"window.vivrig.connected && window.vivrig.frames > {before + 5}")
            await ff.wait_for("!document.querySelector('#banner').hidden", timeout=30.0)
            got["page"] = await ff.evaluate(
                "(({header, frames, runTimes, tripFrame, tripDraw, bannerDraw}) =>"
                " ({header, frames, runTimes, tripFrame, tripDraw, bannerDraw}))(window.vivrig)"
            )
            await ff.screenshot(tmp_path / "firefox.png")
            return got

    try:
        got = _aside(look())
    finally:
        for proc in procs:
            proc.kill()
    assert "Firefox/" in got["agent"]
    assert [c for c, _ in got["numbers"]] == got["channels"]
    assert {"y", "lift_a", "lift_b", "drag", "v_cmd"} <= set(got["channels"])
    levels = got["page"]["header"]["levels"]
    for c, text in got["numbers"]:
        unit = got["units"].get(c, "")
        if c in levels:  # a discrete channel reads by its level's name (state = running)
            assert text.startswith(f"{c} = ") and text.split(" = ")[1] in levels[c], (c, text)
        else:
            assert text.startswith(f"{c} = ") and text.rstrip().endswith(unit), (c, text)
    assert got["charts"] >= 4  # position, lift, drag, velocity command (and timing)
    trip = got["page"]["header"]["trips"][0]
    assert 8.0 <= trip["t"] < 9.0
    carried, shown = _frames_late(got["page"], trip["t"])
    assert carried <= 0 and shown == 1, (carried, shown)
    assert (tmp_path / "firefox.png").stat().st_size > 10_000


def test_a_record_is_followed_as_it_is_written_and_to_its_seal(tmp_path):
    """`vivrig monitor RUN.h5`: the follower sees the record grow while the run writes it (the
    recorder flushes at least every second) and ends with every sample and the verdict."""
    from vivrig.monitor.follow import follow
    from vivrig.monitor.store import RunStore

    out = tmp_path / "live.h5"
    cmd = [sys.executable, "-m", "vivrig.cli", "run", "vcta/free.toml", "--realtime", "--set", "duration_s=8",
           "--set", "supervisor.max_missed_deadlines=1000000", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    store = RunStore()
    follower = follow(out, store)
    seen = set()
    deadline = time.time() + 60
    while follower.is_alive() and time.time() < deadline:
        seen.add(len(store.data()))
        time.sleep(0.2)
    proc.wait(30)
    assert proc.returncode == 0, proc.stderr.read()[-2000:]
    assert len({n for n in seen if n > 0}) >= 3  # grew in steps while the run went on
    with h5py.File(out) as f:
        n = len(f["channels/t"])
        np.testing.assert_array_equal(store.data()[:, store.channels.index("y")], f["channels/y"][...])
        assert store.verdict == f.attrs["verdict"] and n == len(store.data())
    assert "truth/y_c" in store.channels and store.units["y"] == "m"


class _HeldCampaign:
    """`vivrig campaign run` in a process group of its own, held (SIGSTOP) from the moment its
    plan exists and let go (SIGCONT) only until one more run lands: a page polling it then sees
    the runs land one by one however slow the browser is to start (a fast machine finishes a
    small campaign in a few seconds)."""

    def __init__(self, camp, folder):
        from vivrig.monitor.campaign import campaign_status

        self.status = lambda: campaign_status(folder)
        self.proc = subprocess.Popen([sys.executable, "-m", "vivrig.cli", "campaign", "run", str(camp), "--out", str(folder)],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True)  # fmt: skip
        deadline = time.time() + 60
        while not (folder / "plan.json").exists() and time.time() < deadline:
            time.sleep(0.01)
        os.killpg(self.proc.pid, signal.SIGSTOP)

    def _finished(self) -> int:
        st = self.status()
        return st["done"] + st["failed"]

    def let_one_land(self) -> None:
        before = self._finished()
        os.killpg(self.proc.pid, signal.SIGCONT)
        deadline = time.time() + 120
        while self._finished() == before and self.proc.poll() is None and time.time() < deadline:
            time.sleep(0.02)
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGSTOP)

    def finish(self) -> int:
        os.killpg(self.proc.pid, signal.SIGCONT)
        return self.proc.wait(120)

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)


def _campaign_page(pw, folder):
    port = _free_port()
    mon = subprocess.Popen([sys.executable, "-m", "vivrig.cli", "monitor", str(folder), "--at", f"127.0.0.1:{port}"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
    browser = _browser(pw)
    page = browser.new_page(bypass_csp=True)
    for _ in range(100):
        try:
            page.goto(f"http://127.0.0.1:{port}/")
            break
        except Exception:
            time.sleep(0.2)
    return mon, browser, page


@contextmanager
def _watched(camp, folder):
    """A held campaign (`_HeldCampaign`) and Chromium on `vivrig monitor DIR` of it; both
    ended, whatever the test did."""
    from playwright.sync_api import sync_playwright

    runner, mon = _HeldCampaign(camp, folder), None
    try:
        with sync_playwright() as pw:
            mon, browser, page = _campaign_page(pw, folder)
            yield runner, page
            browser.close()
    finally:
        if mon is not None:
            mon.kill()
        runner.kill()


def test_a_campaign_view_counts_runs_as_they_land(tmp_path):
    """`vivrig monitor DIR`: done, failed with its reason, running, left, and a record to click."""

    from vivrig.shipped import example

    camp = tmp_path / "c.toml"
    camp.write_text(
        f'experiment = "{example("vcta/free.toml")}"\n[matrix]\n'
        '"structure.omega_n" = [3.0, 3.25, 3.5, 3.75, 4.0, 4.25, 4.5, 4.75, 5.0, 5.25, 5.5, 5.75, -1.0]\n'
    )
    folder = tmp_path / "c"
    with _watched(camp, folder) as (runner, page):
        seen = []
        while True:
            page.wait_for_function(f"window.vivrig.polls > {len(seen)}", timeout=10000)
            st = page.evaluate("window.vivrig.status")
            seen.append(st)
            if st["left"] == 0 and st["running"] == 0:
                break
            runner.let_one_land()
        shown = page.eval_on_selector_all("#runs tbody tr", "rs => rs.map(r => r.dataset.state)")
        reason = page.text_content("#runs tbody tr[data-state='failed'] td:nth-child(6)")
        link = page.get_attribute("#runs tbody tr[data-state='done'] a", "href")
        head = page.evaluate(
            f"fetch('{link}').then(r => r.arrayBuffer()).then(b => Array.from(new Uint8Array(b, 0, 8)))"
        )
        hidden = page.evaluate("document.getElementById('adaptive').hidden")
        runner.finish()
    done = [s["done"] for s in seen]
    assert done == sorted(done) and any(0 < d < 12 for d in done), done  # counted as they landed
    assert seen[-1]["done"] == 12 and seen[-1]["failed"] == 1 and seen[-1]["total"] == 13
    assert sorted(shown) == ["done"] * 12 + ["failed"] and "omega_n" in reason
    assert head == [0x89, 0x48, 0x44, 0x46, 0x0D, 0x0A, 0x1A, 0x0A]  # an HDF5 file
    assert hidden  # a matrix campaign has no map


def test_an_adaptive_campaign_page_redraws_its_map_after_every_round(tmp_path):
    """`vivrig monitor DIR` of an adaptive forced map: the budget counts as left until chosen,
    the map's mean and σ are drawn after each round (more runs each time, the accuracy
    reported), with axis ticks and the runs numbered; the canvas read back has the colour range
    of a heat map, not a blank."""

    from vivrig.shipped import example

    camp = tmp_path / "a.toml"
    camp.write_text(
        f'experiment = "{example("vcta/forced-water.toml")}"\n[adaptive]\nlearn = "C_lv"\ngoal = "contour"\n'
        "budget = 10\nbatch = 2\nseed = 1\n[adaptive.parameters]\nA_star = [0.1, 1.2]\nV_r = [4.0, 8.0]\n"
        '[analysis]\nskip_s = 15.0\nforce_channel = "lift"\n'
    )
    folder = tmp_path / "a"
    with _watched(camp, folder) as (runner, page):
        page.wait_for_function("window.vivrig.polls > 0", timeout=10000)
        first = page.evaluate("window.vivrig.status")
        drawn = []
        while True:
            runner.let_one_land()
            n = page.evaluate("window.vivrig.polls")
            page.wait_for_function(f"window.vivrig.polls > {n}", timeout=10000)
            st = page.evaluate("window.vivrig.status")
            drawn.append(page.evaluate("[window.vivrig.mapDraws, window.vivrig.mapRuns]"))
            if st["left"] == 0 and st["running"] == 0:
                break
        code = runner.finish()  # the last round's map is written after its last run lands
        page.wait_for_function("window.vivrig.mapRuns === 10", timeout=10000)
        acc = page.text_content("#accuracy")
        title = page.text_content("#map-title")
        colours = page.evaluate(
            """() => { const c = document.getElementById('map-mean');
            const d = c.getContext('2d').getImageData(48, 10, c.width - 60, c.height - 44).data;
            const s = new Set(); for (let i = 0; i < d.length; i += 4) s.add(d[i] << 16 | d[i+1] << 8 | d[i+2]);
            return s.size; }"""
        )
        page.screenshot(path=str(tmp_path / "adaptive.png"))
    assert code == 0
    assert first["total"] == 10 and first["left"] >= 6  # the budget's runs not yet chosen count as left
    runs_drawn = sorted({r for d, r in drawn if d > 0})
    assert runs_drawn == [6, 8], (
        drawn
    )  # redrawn as each round landed (6 first, then 2 a round; 10 waited above)
    assert "accuracy after" in acc and "contour of C_lv: 10 runs of 10" in title
    assert colours > 50, colours
    assert (tmp_path / "adaptive.png").stat().st_size > 20_000
