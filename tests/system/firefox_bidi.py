"""Debian's Firefox ESR driven over WebDriver BiDi, the W3C protocol Firefox serves itself
(`--remote-debugging-port`): no geckodriver and no Playwright build of Firefox, neither of
which exists here. Just what the monitor's tests need: open a page, evaluate an expression,
take a screenshot."""

from __future__ import annotations

import asyncio
import base64
import contextlib
import json
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import aiohttp


class BidiError(AssertionError):
    """Firefox answered a command with an error, or never answered."""


class Firefox:
    """`async with Firefox() as ff: await ff.goto(url); await ff.evaluate("1 + 1")`."""

    def __init__(self, width: int = 1280, height: int = 900):
        self.size = (width, height)
        self._n = 0

    async def __aenter__(self) -> Firefox:
        exe = shutil.which("firefox-esr") or shutil.which("firefox")
        assert exe, "Debian's firefox-esr is missing: `make test` installs it (apt-get install firefox-esr)"
        self._profile = tempfile.TemporaryDirectory()
        w, h = self.size
        self._proc = subprocess.Popen(
            [exe, "--headless", "--no-remote", "--profile", self._profile.name, "--remote-debugging-port", "0",
             "--width", str(w), "--height", str(h)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        url, seen = None, []
        deadline = time.time() + 60
        assert self._proc.stdout is not None
        while url is None and time.time() < deadline:
            line = self._proc.stdout.readline()
            if not line:
                break
            seen.append(line)
            m = re.search(r"WebDriver BiDi listening on (ws://\S+)", line)
            url = m.group(1) if m else None
        if url is None:
            self._proc.kill()
            raise BidiError(f"Firefox did not offer WebDriver BiDi: {''.join(seen)[-2000:]}")
        self._http = aiohttp.ClientSession()
        self._ws = await self._http.ws_connect(url + "/session", max_msg_size=0)
        await self.call("session.new", {"capabilities": {}})
        tree = await self.call("browsingContext.getTree", {})
        self.context = tree["contexts"][0]["context"]
        return self

    async def __aexit__(self, *exc: object) -> None:
        with contextlib.suppress(TimeoutError, BidiError, aiohttp.ClientError):
            await self.call("session.end", {})
        await self._ws.close()
        await self._http.close()
        self._proc.kill()
        self._proc.wait(10)
        self._profile.cleanup()

    async def call(self, method: str, params: dict[str, Any], timeout: float = 30.0) -> dict[str, Any]:
        """One BiDi command; its result, or a BidiError with Firefox's message."""
        self._n += 1
        await self._ws.send_json({"id": self._n, "method": method, "params": params})
        deadline = time.time() + timeout
        while time.time() < deadline:
            msg = await self._ws.receive_json(timeout=max(deadline - time.time(), 0.01))
            if msg.get("id") == self._n:
                if msg.get("type") == "error":
                    raise BidiError(f"{method}: {msg.get('error')}: {msg.get('message')}")
                return msg["result"]
        raise BidiError(f"{method}: no answer within {timeout} s")

    async def goto(self, url: str) -> None:
        await self.call("browsingContext.navigate", {"context": self.context, "url": url, "wait": "complete"})

    async def evaluate(self, expression: str) -> Any:
        """The expression's value in the page, through JSON (promises awaited)."""
        r = await self.call("script.evaluate", {
            "expression": f"Promise.resolve({expression}).then(v => JSON.stringify(v === undefined ? null : v))",
            "target": {"context": self.context}, "awaitPromise": True,
        })  # fmt: skip
        if r.get("type") == "exception":
            raise BidiError(f"{expression}: {r['exceptionDetails'].get('text')}")
        return json.loads(r["result"]["value"])

    async def wait_for(self, expression: str, timeout: float = 20.0) -> Any:
        """Poll until the expression is truthy; its value."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            try:
                v = await self.evaluate(expression)
            except BidiError:
                v = None  # the page's script is not there yet
            if v:
                return v
            await asyncio.sleep(0.05)
        raise BidiError(f"{expression} stayed false for {timeout} s")

    async def screenshot(self, path: Path) -> None:
        r = await self.call(
            "browsingContext.captureScreenshot", {"context": self.context, "origin": "document"}
        )
        path.write_bytes(base64.b64decode(r["data"]))
