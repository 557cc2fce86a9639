"""The monitor's store keeps a run of hours in the memory of its last minutes, and its
whole-run view still draws every peak (a 30-minute soak grew the server's RSS by 45 % when it
kept every sample; benchmarks/run.py soak)."""

import numpy as np

from vivrig.monitor.store import HISTORY_BIN_S, RECENT_S, RunStore

RATE = 400.0


def _feed(store, seconds, spike_at=None, fe_at=None):
    names = ["t", "y", "y_cmd"]
    store.start(names, dict.fromkeys(names, "m"), "soak")
    block = 200
    for k in range(int(seconds * RATE) // block):
        t = (k * block + np.arange(block)) / RATE
        y = 0.05 * np.sin(5.0 * t)
        y_cmd = y + 0.001
        if spike_at is not None:
            y = np.where(np.abs(t - spike_at) < 0.5 / RATE, 0.2, y)
        if fe_at is not None:
            y_cmd = np.where(np.abs(t - fe_at) < 0.5 / RATE, y + 0.01, y_cmd)
        store.append(np.column_stack([t, y, y_cmd]))
        if k % 20 == 0:  # the server's frames, as they read it
            store.data()
    return store


def test_an_hour_costs_the_memory_of_its_recent_minutes_and_every_sample_is_counted():
    store = _feed(RunStore(), 3600.0)
    d = store.data()
    t = d[:, 0]
    assert t[-1] - t[0] <= 1.2 * RECENT_S and t[-1] - t[0] >= RECENT_S  # the recent samples, all of them
    assert np.all(np.diff(t) > 0)
    assert store._data.nbytes <= 2 * RECENT_S * RATE * 3 * 8 * 1.2  # a bounded buffer, not the hour's 35 MB
    assert store.samples == 3600 * 400
    header, _ = store.frame(10.0, 600)
    assert header["samples"] == 3600 * 400 and header["window"][1] - header["window"][0] == 10.0


def test_the_whole_run_view_keeps_an_old_peak_and_an_old_following_error():
    store = _feed(RunStore(), 1800.0, spike_at=100.0, fe_at=200.0)
    header, payload = store.frame(0.0, 600)
    bins = header["bins"]
    centres, mins, maxs = payload[:bins], payload[bins : 4 * bins], payload[4 * bins :]
    y_max, y_min = maxs.reshape(3, bins)[1], mins.reshape(3, bins)[1]
    assert np.nanmin(y_min) == np.float32(-0.05) or np.nanmin(y_min) >= np.float32(
        -0.05
    )  # the sine's trough, no lower
    assert np.nanmax(y_max) == np.float32(0.2)  # the spike at t = 100 s, long since summarised
    assert abs(centres[int(np.nanargmax(y_max))] - 100.0) <= 1800.0 / bins + HISTORY_BIN_S
    assert header["following_error"]["max_abs_window"] >= 0.01 - 1e-12  # the one at t = 200 s
    recent, _ = store.frame(60.0, 600)
    assert recent["following_error"]["max_abs_window"] < 0.002  # the last minute has none
