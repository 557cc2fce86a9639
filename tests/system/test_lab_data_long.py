"""Damaged and killed records and concurrent campaigns: malformed inputs are named errors,
bit flips and truncation never hang or pass as complete, a killed writer's record reads to its
last flush, and campaigns killed or run side by side keep every finished run once."""

import contextlib
import json
import multiprocessing as mp
import os
import signal
import sqlite3
import subprocess
import sys
import time
import traceback
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import run_cli, wait_for_samples
from vivrig.analysis import load_record
from vivrig.analysis.record import record_complete
from vivrig.errors import ConfigError, VivrigError
from vivrig.runtime.recorder import guard_output

ROOT = Path(__file__).resolve().parents[2]


EX = ROOT / "examples" / "vcta"


RIG = EX / "rig.toml"


def damaged(record, tmp_path):
    """A family of damaged copies of one good record, each with the problem it has."""
    data = record.read_bytes()
    out = {}
    (tmp_path / "trunc.h5").write_bytes(data[:1000])
    out["trunc"] = tmp_path / "trunc.h5"
    (tmp_path / "half.h5").write_bytes(data[: len(data) // 2])
    out["half"] = tmp_path / "half.h5"
    for name, edit in (
        ("no_t", lambda f: f["channels"].__delitem__("t")),
        ("bad_timing", lambda f: f.attrs.__setitem__("timing", "{not json")),
        ("bad_constants", lambda f: f.attrs.__setitem__("constants", "[1, 2")),
        (
            "wrong_type",
            lambda f: (
                f["channels"].__delitem__("y"),
                f["channels"].create_dataset("y", data=np.array([b"x"] * 10)),
            ),
        ),
    ):
        p = tmp_path / f"{name}.h5"
        p.write_bytes(data)
        with h5py.File(p, "r+") as f:
            edit(f)
        out[name] = p
    return out


def test_malformed_inputs_are_named_errors_with_exit_code_2(tmp_path, record):
    """The probe's findings, each a named error (exit code 2, no traceback) or a documented
    acceptance."""
    bad = damaged(record, tmp_path)
    note = tmp_path / "notes.txt"
    note.write_text("a lab notebook, not a record\n")
    sidecar_csv = tmp_path / "DATA.csv"
    sidecar_csv.write_text(
        "t,y,lift\n" + "".join(f"{i / 400},{np.sin(i / 80)},{np.cos(i / 80)}\n" for i in range(400))
    )
    (tmp_path / "DATA.toml").write_bytes(b"U = 0.25\n# \xff\xfe not utf-8\n")
    (tmp_path / "adir").mkdir()
    pluck = EX / "pluck.toml"
    rows = [
        (["run", pluck, "--set", "[/x]=1"], "[/x]: unknown key"),
        (["run", pluck, "--out", tmp_path / "adir"], "is a directory"),
        (["run", pluck, "--out", note], "not a file vivrig wrote"),
        (["run", pluck, "--out", RIG], "own input"),
        (["run", pluck, "--out", pluck], "own input"),
        (["run", pluck, "--out", note / "x.h5"], "is a file, not a directory"),
        (["run", pluck, "--out", "/proc/vivrig-test.h5"], "its disk has 0 MB free"),
        (["run", pluck, "--out", tmp_path / ("x" * 300 + ".h5")], "longer than 255 bytes"),
        (["run", pluck, "--set", "seed=true"], "seed: Input should be a valid integer"),
        (
            ["run", pluck, "--set", 'structure.zeta_c="0.02"'],
            "structure.zeta_c: Input should be a valid number",
        ),
        (
            ["run", pluck, "--set", "structure.zeta_c=1e308"],
            "structure.zeta_c: Input should be less than or equal to 10",
        ),
        (["run", pluck, "--set", 'twin.truth={"loop.control_rate_hz"=1e7}'], "loop.control_rate_hz"),
        (["info", bad["trunc"]], "truncated"),
        (["analyze", bad["half"]], "truncated"),
        (["info", bad["no_t"]], "damaged HDF5 record"),
        (["analyze", bad["no_t"]], "channels/t' is missing"),
        (["info", bad["bad_timing"]], "'timing' is not JSON"),
        (["analyze", bad["bad_constants"]], "'constants' is not JSON"),
        (["analyze", bad["wrong_type"]], "channel 'y' cannot be read"),
        (["analyze", sidecar_csv], "not UTF-8"),
    ]
    # each refused before it writes anything
    done = [run_cli(*argv) for argv, _ in rows]
    for (argv, says), p in zip(rows, done, strict=True):
        assert p.returncode == 2, (argv, p.returncode, p.stdout[-300:], p.stderr[-500:])
        assert "Traceback" not in p.stderr, (argv, p.stderr[-800:])
        assert says in " ".join(p.stderr.split()), (argv, says, p.stderr[-500:])
    # the files a refused --out named are untouched
    assert note.read_text() == "a lab notebook, not a record\n"
    assert "rig" in RIG.read_text()
    # an earlier record may be replaced; anything else only with --force
    earlier = tmp_path / "earlier.h5"
    earlier.write_bytes(record.read_bytes())
    ok = run_cli("run", pluck, "--out", earlier, "--set", "duration_s=3")
    assert ok.returncode == 0, ok.stderr
    forced = run_cli("run", pluck, "--out", note, "--set", "duration_s=3", "--force")
    assert forced.returncode == 0 and record_complete(note), forced.stderr
    with pytest.raises(ConfigError, match="NUL"):
        guard_output(tmp_path / "a\0b.h5", [])
    # square brackets in an output path and in a campaign name are text, never markup
    odd = tmp_path / "d" / "[/x].h5"
    p = run_cli("run", pluck, "--out", odd, "--set", "duration_s=3")
    assert p.returncode == 0 and "[/x].h5" in p.stdout and odd.is_file()
    camp = tmp_path / "odd.toml"
    camp.write_text(
        f'name = "[/x]"\nexperiment = "{pluck}"\nset = ["duration_s=3"]\n[matrix]\n"structure.zeta_c" = [0.02]\n'
    )
    p = run_cli("campaign", "run", camp)
    assert p.returncode == 0 and "[/x]" in p.stdout, p.stderr[-500:]


def _read_in_child(path, q):
    try:
        load_record(path)
        q.put("ok")
    except VivrigError:
        q.put("named")
    except Exception:
        q.put(traceback.format_exc())


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_hdf5_reader_bit_flips_and_truncation(tmp_path, record, data):
    """Bit flips anywhere (metadata included) and truncation at any length: vivrig's own error
    or a correct result, within 20 s, never a traceback or a hang."""
    raw = bytearray(record.read_bytes())
    if data.draw(st.booleans(), label="truncate"):
        raw = raw[: data.draw(st.integers(0, len(raw) - 1), label="length")]
    else:
        for _ in range(data.draw(st.integers(1, 4), label="flips")):
            i = data.draw(st.integers(0, len(raw) - 1), label="byte")
            raw[i] ^= 1 << data.draw(st.integers(0, 7), label="bit")
    p = tmp_path / "fuzz.h5"
    p.write_bytes(bytes(raw))
    q = mp.get_context("fork").Queue()
    child = mp.get_context("fork").Process(target=_read_in_child, args=(p, q))
    child.start()
    child.join(20)
    if child.is_alive():
        child.kill()
        pytest.fail("reading a damaged record hung for 20 s")
    result = q.get(timeout=5)
    assert result in ("ok", "named"), result


@pytest.fixture(scope="module")
def killed_record(tmp_path_factory):
    """A record whose writer was killed mid-run: still flagged as open for writing, so it is
    read in SWMR mode."""
    out = tmp_path_factory.mktemp("killed") / "killed.h5"
    p = subprocess.Popen(
        [sys.executable, "-m", "vivrig.cli", "run", str(EX / "forced.toml"), "--out", str(out), "--realtime",
         "--set", "duration_s=30", "--set", "supervisor.max_missed_deadlines=1000000000"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    assert wait_for_samples(out, 800, p) >= 800  # 2 s of data flushed
    p.kill()
    p.wait()
    return out


@pytest.mark.realtime  # its record comes from a real-time run, killed
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_a_killed_writers_record_is_read_within_the_time_bound(
    tmp_path, killed_record, data, monkeypatch
):
    """A record left by a killed writer is read in SWMR mode, where HDF5 retries damaged
    metadata without end: the read runs in a child with a time limit, so a damaged one is a
    named error after the bound (3 s here), never a hang."""
    from vivrig.analysis import record as rec_mod

    monkeypatch.setattr(rec_mod, "READ_TIMEOUT_S", 3.0)
    raw = bytearray(killed_record.read_bytes())
    for _ in range(data.draw(st.integers(1, 4), label="flips")):
        i = data.draw(st.integers(0, min(len(raw), 20_000) - 1), label="byte")  # the metadata
        raw[i] ^= 1 << data.draw(st.integers(0, 7), label="bit")
    p = tmp_path / "fuzz.h5"
    p.write_bytes(bytes(raw))
    t0 = time.perf_counter()
    with contextlib.suppress(VivrigError):
        load_record(p)
    assert time.perf_counter() - t0 < 3.0 + 10.0
    assert not record_complete(p)


CAMPAIGN = """
name = "keep"
experiment = "{exp}"
set = ["duration_s=200", "twin.ideal=true"]
repeats = 2
[matrix]
"structure.omega_n" = [3.0, 3.5, 4.0, 4.5, 5.0, 5.5]
"""


def _catalog_rows(folder):
    with sqlite3.connect(folder / "catalog.sqlite") as db:
        return db.execute("SELECT hash, status, path FROM runs").fetchall()


def test_concurrent_campaigns_on_one_folder(tmp_path):
    """Three `campaign run` on one folder at once: one runs, the others are refused by name;
    every run is catalogued once and every record is complete."""
    camp = tmp_path / "c.toml"
    camp.write_text(CAMPAIGN.format(exp=EX / "freqresp.toml"))
    procs = [
        subprocess.Popen([sys.executable, "-m", "vivrig.cli", "campaign", "run", str(camp)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(3)
    ]  # fmt: skip
    results = [(*p.communicate(timeout=300), p.returncode) for p in procs]
    codes = sorted(r[2] for r in results)
    assert codes == [0, 2, 2], [(r[2], r[1][-300:]) for r in results]
    assert all("another `vivrig campaign run`" in " ".join(r[1].split()) for r in results if r[2] == 2)
    rows = _catalog_rows(tmp_path / "c")
    assert len(rows) == 12 and len({r[0] for r in rows}) == 12
    assert all(s == "done" and record_complete(tmp_path / "c" / path) for _, s, path in rows)


def test_a_campaign_killed_mid_batch_resumes_with_every_finished_run_catalogued_once(tmp_path):
    """SIGKILL while a batch is still running: the runs it had finished are not lost (their
    rows were left as they finished) and not redone; the rerun catalogues every run once."""
    camp = tmp_path / "c.toml"
    camp.write_text(CAMPAIGN.format(exp=EX / "freqresp.toml"))
    runs = tmp_path / "c" / "runs"
    p = subprocess.Popen(
        [sys.executable, "-m", "vivrig.cli", "campaign", "run", str(camp), "--workers", "2", "--batch", "6"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None and len(list(runs.glob("*.row.json"))) < 3:
        time.sleep(0.05)
    assert p.poll() is None, "the campaign ended before it could be killed"
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    time.sleep(0.5)
    left = {f.name.split(".")[0]: json.loads(f.read_text()) for f in runs.glob("*.row.json")}
    assert len(left) >= 3
    catalogued_before = {r[0] for r in _catalog_rows(tmp_path / "c")}
    assert len(catalogued_before) < len(left)  # the kill came before their batch returned
    mtimes = {k: (runs / f"{k}.h5").stat().st_mtime_ns for k, row in left.items() if row["status"] == "done"}
    again = run_cli("campaign", "run", camp, "--workers", "2")
    assert again.returncode == 0, again.stderr[-500:]
    rows = _catalog_rows(tmp_path / "c")
    assert len(rows) == 12 and len({r[0] for r in rows}) == 12
    assert all(s == "done" and record_complete(tmp_path / "c" / path) for _, s, path in rows)
    for k, m in mtimes.items():  # finished before the kill: kept, not run again
        assert (runs / f"{k}.h5").stat().st_mtime_ns == m
    assert f"{len(mtimes)} already complete" in " ".join(again.stdout.split())


@pytest.mark.realtime  # its record comes from a real-time run, killed
def test_a_killed_writers_record_reads_up_to_its_last_flush(killed_record):
    from vivrig.analysis.record import being_written

    assert being_written(killed_record) and not record_complete(killed_record)
    rec = load_record(killed_record)  # through the bounded child, whole
    assert len(rec.t) > 400 and rec.extra["verdict"] == "running"
