"""`vivrig monitor`: the live page of a running test, or of a record."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from vivrig.cli.app import app, console


@app.command("monitor")
def monitor_cmd(
    record: Annotated[Path, typer.Argument(help="a run record (HDF5) being written, or a campaign folder")],
    at: Annotated[
        str, typer.Option("--at", help="HOST:PORT of the page; a HOST beyond loopback needs --public")
    ] = ("127.0.0.1:8765"),
    public: Annotated[
        bool, typer.Option("--public", help="serve the page beyond this machine (plain HTTP: warned)")
    ] = False,
    linger: Annotated[
        float | None,
        typer.Option("--linger", min=0.0, help="keep the page up after the seal [s]; default: until closed"),
    ] = None,
) -> None:
    """Serve a live page of a run record as it is written (SWMR), or of a campaign folder's
    runs (done, failed with reasons, running, left, time left); read-only."""

    from vivrig.monitor.follow import follow
    from vivrig.monitor.serve import linger as keep_page
    from vivrig.monitor.serve import parse_address, public_warning, until_stopped
    from vivrig.monitor.server import MonitorServer
    from vivrig.monitor.store import RunStore

    host, port = parse_address(at, public, flag="--at")
    if warning := public_warning(host, allow_stop=False):
        console.print(warning, style="yellow", highlight=False)
    if record.is_dir():
        from vivrig.monitor.campaign import campaign_status

        campaign_status(record)  # a folder that is not a campaign is refused now, by name
        server = MonitorServer(None, host, port, campaign=record).start()
        console.print(
            f"monitor: {server.url} watching the campaign in {record}; Ctrl-C ends it", highlight=False
        )
        try:
            until_stopped(lambda: True)
        finally:
            server.stop()
        return
    store = RunStore(record=str(record))
    server = MonitorServer(store, host, port).start()
    console.print(f"monitor: {server.url} following {record}", highlight=False)
    follower = follow(record, store)
    try:
        until_stopped(follower.is_alive)
        if not follower.is_alive():  # sealed, not stopped by a signal
            console.print(f"{record}: sealed, verdict {store.verdict}", highlight=False)
            keep_page(server, linger, lambda s: console.print(s, highlight=False))
    finally:
        follower.stop()
        server.stop()
