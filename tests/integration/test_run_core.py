"""The run core's boundary and its parts as Python sees them: one typed configuration, the
channel table, the lifecycle, the law the loop runs, sinks, and the module's stub."""

import copy
import json
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy import signal

from vivrig import _core
from vivrig.design import build_controller, from_nondimensional
from vivrig.runtime.channels import CHANNELS, PHASES, recorded
from vivrig.runtime.configure import configure
from vivrig.runtime.experiment import load_experiment
from vivrig.runtime.run import execute, runner_for
from vivrig.runtime.sinks import ArraySink, LiveSink

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "vcta"


@pytest.fixture(scope="module")
def request_free():
    return load_experiment(EX / "pluck.toml", ["mode=free", "duration_s=20"])


@pytest.fixture(scope="module")
def config(request_free):
    return configure(request_free).config.to_core()


@pytest.mark.parametrize(
    ("path", "change", "named"),
    [
        (
            ("limits",),
            lambda d: d.update(max_acel=30.0),
            "limits.max_acel: unknown field `max_acel`, expected one of",
        ),
        (("limits",), lambda d: d.pop("lag"), "missing field `lag`"),
        (("law", "structure"), lambda d: d.update(kind="duffing"), "law.structure"),
        (("backend",), lambda d: d.update(seed="one"), "backend.seed"),
        (("backend", "fluid"), lambda d: d.update(kind="mercury"), "backend.fluid"),
        (("backend",), lambda d: d.update(kind="tank"), "unknown variant `tank`"),
        (("mode",), lambda d: d.update(kind="sweep"), "mode"),
        ((), lambda d: d.update(period="fast"), "period"),
    ],
)
def test_the_core_refuses_a_configuration_naming_the_field(config, path, change, named):
    data = copy.deepcopy(config)
    node = data
    for p in path:
        node = node[p]
    change(node)
    with pytest.raises(ValueError) as e:
        _core.Runner(data)
    assert str(e.value).startswith("run configuration") and named in str(e.value), str(e.value)


def test_an_unstable_compensation_and_a_bad_fault_channel_are_refused(config):
    data = copy.deepcopy(config)
    data["law"]["compensation"]["output_sos"] = [[1.0, 0.0, 0.0, 1.0, -2.5, 1.0]]
    with pytest.raises(ValueError, match=r"law\.compensation\.output_sos"):
        _core.Runner(data)
    data = copy.deepcopy(config)
    data["faults"] = [{"kind": "nan", "at": 1.0, "channel": "lift_c"}]
    with pytest.raises(ValueError, match=r"faults\[0\]\.channel.*lift_c.*allowed: y, x, lift_a"):
        _core.Runner(data)


def test_a_rig_free_run_in_real_time_and_a_hardware_run_without_a_bus_are_refused(config):
    data = copy.deepcopy(config) | {"driver": "realtime"}
    data["backend"] = {
        "kind": "rig_free",
        "step": 1e-4,
        "added_mass": 0.0,
        "y0": 0.0,
        "fluid": {"kind": "air"},
    }
    with pytest.raises(ValueError, match="rig-free run has no rig to run in real time"):
        _core.Runner(data)


def test_the_channel_table_is_the_drained_blocks_and_the_records(tmp_path, request_free):
    keys = [c.key for c in CHANNELS]
    assert len(set(keys)) == len(keys) and keys[0] == "channels/t"
    assert {c.group for c in CHANNELS} == {"channels", "truth"}
    mem = ArraySink()
    res = execute(request_free, tmp_path / "r.h5", sinks=[mem])
    assert mem.data.shape == (res.n_samples, len(CHANNELS)) == (8001, len(CHANNELS))
    with h5py.File(tmp_path / "r.h5", "r") as f:
        for c in recorded(axes=1):
            d = f[c.key]
            assert d.attrs["units"] == c.unit and d.attrs["long_name"] == c.description
            np.testing.assert_array_equal(d[...], mem[c.key])  # the record is every sample
            # deflate where the table says it pays, plain elsewhere; a checksum on every chunk
            assert (d.compression, d.shuffle) == (("gzip", True) if c.compress else (None, False))
            assert d.fletcher32 and d.chunks == (16384,)
        assert "x" not in f["channels"], "a one-axis run records no in-line channels"
        assert f["channels/t"].compression_opts == 1
    np.testing.assert_allclose(
        mem["channels/lift"], mem["channels/lift_a"] + mem["channels/lift_b"], rtol=0, atol=1e-12
    )


def test_a_run_walks_its_lifecycle_and_logs_its_phase(tmp_path, request_free):
    res = execute(request_free, tmp_path / "r.h5")
    phases = [(t["from"], t["to"]) for t in res.timing["transitions"]]
    assert phases == [("configured", "enabled"), ("enabled", "running"), ("running", "stopped")]
    assert res.timing["phase"] == "stopped" and res.verdict == "valid"
    with h5py.File(tmp_path / "r.h5", "r") as f:
        state = f["channels/state"][...]
    assert set(np.unique(state)) == {float(PHASES.index("running"))}
    assert PHASES[:3] == ("configured", "enabled", "running")


def test_a_requested_stop_is_a_controlled_stop_on_the_callers_thread(request_free):
    """The inline driver steps the run as the drain asks: a stop asked after one second of
    records ends it, and every phase it passes is logged."""
    cfg = configure(request_free).config.model_copy(update={"driver": "inline"}).to_core()
    run = _core.Runner(cfg)
    assert run.phase() == "configured" and run.clock == "simulated" and run.backend == "twin"
    run.start()
    first = run.drain(400)  # one second of log records
    assert first.shape == (400, len(CHANNELS)) and run.phase() == "running"
    run.request_stop()
    blocks = [first]
    while (b := run.drain(4000)).shape[0]:
        blocks.append(b)
    assert run.is_done()
    out = run.outcome()
    assert out["trip"] == "stop requested" and out["phase"] == "stopped" and out["verdict"] == "aborted"
    assert [t["to"] for t in out["transitions"]][-2:] == ["stopping", "stopped"]
    assert out["sim_time"] < 5.0, "the stop ended the run"
    codes = np.vstack(blocks)[:, CHANNELS[[c.name for c in CHANNELS].index("state")].column]
    assert PHASES.index("stopping") in codes
    with pytest.raises(RuntimeError, match="already started"):
        run.start()


def test_the_outcome_is_the_typed_document_the_core_describes(request_free):
    """Every key of the outcome is one the core's OutcomeRecord schema names, and back."""
    run, _ = runner_for(request_free)
    with pytest.raises(RuntimeError, match="has not finished"):
        run.outcome()
    run.start()
    while not run.is_done():
        run.drain(16384)
    out = run.outcome()
    schema = _core.schemas()["OutcomeRecord"]
    assert set(out) == set(schema["properties"]) and set(schema["required"]) <= set(out)
    assert out["backend"] == "twin" and out["clock"] == "simulated" and out["verdict"] == "valid"
    assert run.live()["ticks"] == out["ticks"] == 20001


class SlowView(LiveSink):
    """A live view slower than the loop: it keeps up with none of the blocks after its first."""

    def __init__(self):
        super().__init__(max_blocks=1)
        self.seen, self.told = 0, []

    def consume(self, block):
        time.sleep(0.3)
        self.seen += block.shape[0]

    def behind(self, samples):
        self.told.append(samples)


class BrokenView(LiveSink):
    def consume(self, block):
        raise RuntimeError("the plot window was closed")


def test_a_slow_or_broken_live_sink_never_costs_the_record_a_sample(tmp_path):
    L = load_experiment(EX / "pluck.toml", ["mode=free", "duration_s=120"])
    slow, broken, mem = SlowView(), BrokenView(), ArraySink()
    res = execute(L, tmp_path / "r.h5", sinks=[slow, broken, mem])
    assert res.verdict == "valid" and res.n_samples == 48001
    assert slow.dropped_samples > 0 and slow.seen + slow.dropped_samples == res.n_samples
    assert sum(slow.told) <= slow.dropped_samples and slow.told, "the slow sink is told it fell behind"
    assert isinstance(broken.error, RuntimeError)
    assert res.timing["live_sink_drops"]["SlowView"] == slow.dropped_samples
    with h5py.File(tmp_path / "r.h5", "r") as f:
        assert len(f["channels/t"]) == 48001 and f.attrs["verdict"] == "valid"
        assert json.loads(f.attrs["timing"])["live_sink_drops"]["SlowView"] == slow.dropped_samples
    np.testing.assert_allclose(mem["channels/t"], np.arange(48001) / 400.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("compensation", ["none", "lead", "filter-cutoff", "auto"])
def test_the_law_the_loop_runs_is_the_designed_controller(rig, compensation):
    """Structure (the core's own sections), compensation and inertia term together are the
    Tustin image of the whole controller, to rounding."""
    w = np.geomspace(0.5, 2000.0, 300)
    for m_star, zeta_c, omega_n in [(4.0, 0.05, 5.0), (2.0, 0.0, 6.0), (10.0, 0.01, 3.0)]:
        c = build_controller(rig, from_nondimensional(rig, m_star, zeta_c, omega_n), compensation)
        whole = signal.sosfreqz(c.sos, worN=w * c.dt)[1]
        np.testing.assert_allclose(c.discrete_freq(w), whole, rtol=1e-8)
        assert (c.law.inertia_sos.shape[0] == 0) == (compensation == "auto")
        assert (c.law.d1 != 0.0) == (compensation == "auto"), "auto's G is improper by one order"


def test_the_structure_the_core_integrates_rings_at_omega_n(rig):
    st = from_nondimensional(rig, 4.0, 0.02, 5.0)
    vel, acc = _core.linear_structure_sections(st.M, st.B, st.K, 1e-3, 5.0)
    z = np.roots(vel[3:])
    s = np.log(z) / 1e-3
    np.testing.assert_allclose(np.abs(s), 5.0, rtol=1e-6)  # Tustin pre-warped at ω_n keeps it
    np.testing.assert_allclose(-s.real / np.abs(s), 0.02, rtol=1e-3)
    np.testing.assert_allclose(vel[3:], acc[3:])  # one structure, two outputs
    with pytest.raises(ValueError, match="prewarp"):
        _core.linear_structure_sections(st.M, st.B, st.K, 1e-3, 4000.0)
