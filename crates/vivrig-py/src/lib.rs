//! Python bindings: `vivrig._core`, a thin layer over `vivrig-core`.
//!
//! A run crosses as one JSON document (`vivrig.runtime.core_config.RunConfig`, parsed and
//! checked by `vivrig_core::config`); results come back as arrays and one JSON summary. The
//! run's rules, lifecycle and threads all live in the core crate, where cargo tests them.
//! The stub `python/vivrig/_core.pyi` states this module's interface.

mod bus;

use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vivrig_bus::cyclic::EthercatBackend;
use vivrig_bus::master::{scan, BusConfig};
use vivrig_core::channels::CHANNELS;
use vivrig_core::config::{parse_json, RunConfig, RunLaw, StructureConfig, TwinBackend};
use vivrig_core::faults::{FaultyBackend, FaultyClock};
use vivrig_core::io::Backend;
use vivrig_core::io::SimClock;
use vivrig_core::nonlinear::{Damper, Spring};
use vivrig_core::ring::{LogRecord, Ring};
use vivrig_core::rt::{RtClock, RtGrant};
use vivrig_core::run::{spawn_realtime, spawn_simulated, Outcome, Phase, Run, Shared};
use vivrig_core::structure::Linear;
use vivrig_core::SosCascade;

fn value_error(e: impl ToString) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn cascade_from(sos: &PyReadonlyArray2<'_, f64>) -> PyResult<SosCascade> {
    let view = sos.as_array();
    if view.ncols() != 6 {
        return Err(PyValueError::new_err(format!(
            "sos must have shape (n_sections, 6), got {:?}",
            view.shape()
        )));
    }
    let rows: Vec<[f64; 6]> = view
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect();
    SosCascade::new(&rows).map_err(value_error)
}

/// A discrete filter realised as a cascade of second-order sections.
#[pyclass(name = "SosCascade", module = "vivrig._core")]
struct PySosCascade {
    inner: SosCascade,
}

#[pymethods]
impl PySosCascade {
    #[new]
    fn new(sos: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        Ok(PySosCascade {
            inner: cascade_from(&sos)?,
        })
    }

    fn step(&mut self, x: f64) -> f64 {
        self.inner.step(x)
    }

    fn process<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
    ) -> Bound<'py, PyArray1<f64>> {
        let mut out = x.as_array().to_vec();
        self.inner.process_in_place(&mut out);
        out.into_pyarray(py)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn settle(&mut self, x: f64) -> f64 {
        self.inner.settle(x)
    }

    fn require_stable(&self) -> PyResult<()> {
        self.inner.require_stable().map_err(value_error)
    }

    #[getter]
    fn n_sections(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn feedthrough(&self) -> f64 {
        self.inner.feedthrough()
    }
}

#[pyfunction]
fn sosfilt<'py>(
    py: Python<'py>,
    sos: PyReadonlyArray2<'py, f64>,
    x: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mut cascade = cascade_from(&sos)?;
    let mut out = x.as_array().to_vec();
    py.allow_threads(|| cascade.process_in_place(&mut out));
    Ok(out.into_pyarray(py))
}

/// Every SubDevice on `iface` (identity, AL state, PDOs), as JSON.
#[pyfunction]
fn bus_scan(py: Python<'_>, iface: &str) -> PyResult<String> {
    py.allow_threads(|| scan(iface))
        .map(|v| v.to_string())
        .map_err(PyRuntimeError::new_err)
}

/// Wake-up latency at `period` for `duration` at SCHED_FIFO `priority`, as JSON: quantiles,
/// maximum, the histogram's bins and what real-time scheduling was granted.
#[pyfunction]
fn latency_test(py: Python<'_>, period: f64, duration: f64, priority: i32) -> PyResult<String> {
    if !(period > 0.0 && duration >= period) {
        return Err(PyValueError::new_err(format!(
            "latency test: period {period} s, duration {duration} s: allowed 0 < period <= duration"
        )));
    }
    let l = py
        .allow_threads(|| vivrig_core::rt::latency_test(period, duration, priority))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let h = &l.lateness;
    let bins: Vec<_> = h
        .bins()
        .map(|(lo, hi, c)| serde_json::json!([lo, hi, c]))
        .collect();
    Ok(serde_json::json!({
        "period_s": period, "count": h.count(), "p50_s": h.quantile(0.5), "p99_s": h.quantile(0.99),
        "p999_s": h.quantile(0.999), "max_s": h.max(), "mean_s": h.mean(), "bins": bins,
        "sched_fifo": l.grant.sched_fifo, "priority": l.grant.priority, "mlockall": l.grant.mlockall,
    })
    .to_string())
}

#[pyfunction]
fn stop_distance(v: f64, decel: f64, lag: f64, period: f64) -> f64 {
    vivrig_core::supervisor::stop_distance(v, decel, lag, period)
}

/// The linear structure's two sections as the loop runs them: velocity and acceleration
/// per force, Tustin pre-warped.
#[pyfunction]
fn linear_structure_sections<'py>(
    py: Python<'py>,
    mass: f64,
    damping: f64,
    stiffness: f64,
    period: f64,
    prewarp: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = Linear::new(mass, damping, stiffness, period, prewarp).map_err(value_error)?;
    let flat: Vec<f64> = s.sections().concat();
    Ok(Array2::from_shape_vec((2, 6), flat)
        .expect("two rows of six")
        .into_pyarray(py))
}

/// A structure's restoring force r(y), its slope, its damping force d(v) and that slope, at
/// each position and velocity, as the loop evaluates them: `structure_json` is the law's
/// `structure` (linear or nonlinear).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn structure_forces<'py>(
    py: Python<'py>,
    structure_json: &str,
    y: PyReadonlyArray1<'py, f64>,
    v: PyReadonlyArray1<'py, f64>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let cfg: StructureConfig = parse_json(structure_json, "structure").map_err(value_error)?;
    let (spring, damper) = match cfg {
        StructureConfig::Linear {
            damping, stiffness, ..
        } => (
            Spring::Linear { k: stiffness },
            Damper {
                linear: damping,
                ..Damper::default()
            },
        ),
        StructureConfig::Nonlinear { spring, damper, .. } => (
            spring.build().map_err(value_error)?,
            damper.build().map_err(value_error)?,
        ),
    };
    let (r, dr): (Vec<f64>, Vec<f64>) = y.as_array().iter().map(|&x| spring.eval(x)).unzip();
    let (d, dd): (Vec<f64>, Vec<f64>) = v.as_array().iter().map(|&u| damper.eval(u)).unzip();
    Ok((
        r.into_pyarray(py),
        dr.into_pyarray(py),
        d.into_pyarray(py),
        dd.into_pyarray(py),
    ))
}

/// A rig-free run (`vivrig_core::rigfree`): the fluid on an ideal structure, every log record
/// as an array (k, len(CHANNELS)); an error names what in the configuration is wrong.
#[pyfunction]
fn rig_free<'py>(py: Python<'py>, config_json: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat = py
        .allow_threads(|| vivrig_core::rigfree::simulate(config_json))
        .map_err(value_error)?;
    let rows = flat.len() / LogRecord::FIELDS;
    Ok(Array2::from_shape_vec((rows, LogRecord::FIELDS), flat)
        .expect("whole records")
        .into_pyarray(py))
}

type SimRun = Run<TwinBackend, FaultyClock<SimClock>, RunLaw>;

enum Driver {
    Sim(Box<SimRun>),
    SimThread(JoinHandle<Outcome>),
    Realtime(JoinHandle<(Outcome, RtGrant)>),
    Finished(Box<Outcome>, Option<RtGrant>),
    Taken,
}

/// One run of the digital twin, built from its JSON configuration, in simulated or
/// wall-clock time.
///
/// Frozen, so that the reads another thread makes while the run starts or goes (the live
/// view's `live_timing`, its stop button's `request_stop`) never meet a borrow: they go
/// through `shared`, one handle for the run's whole life, even where starting it builds the
/// run anew on another backend. The driver's lock is never held while the GIL is released,
/// so no thread waiting on it can hold the GIL another needs back.
#[pyclass(name = "TwinRun", module = "vivrig._core", frozen)]
struct PyTwinRun {
    config: RunConfig,
    ring: Arc<Ring>,
    shared: Arc<Shared>,
    driver: Mutex<Driver>,
}

impl PyTwinRun {
    fn driver(&self) -> MutexGuard<'_, Driver> {
        // a panic while it was held left a driver still whole (each change is one assignment)
        self.driver.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The configured simulated run, taken out to be started another way; an error where
    /// the run has already started.
    fn take_configured(&self, what: &str) -> PyResult<Box<SimRun>> {
        let mut d = self.driver();
        match std::mem::replace(&mut *d, Driver::Taken) {
            Driver::Sim(r) if r.phase() == Phase::Configured => Ok(r),
            other => {
                *d = other;
                Err(PyRuntimeError::new_err(format!(
                    "{what}: the run has already started"
                )))
            }
        }
    }

    /// Start a configured real-time run on its own thread, on any backend.
    fn launch<B: Backend + Send + 'static>(
        &self,
        run: Run<FaultyBackend<B>, FaultyClock<RtClock>, RunLaw>,
        priority: i32,
    ) -> PyResult<()> {
        let handle = spawn_realtime(
            run.sharing(self.shared.clone()),
            self.ring.clone(),
            priority,
        )
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        *self.driver() = Driver::Realtime(handle);
        Ok(())
    }
}

#[pymethods]
impl PyTwinRun {
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let config = RunConfig::from_json(config_json).map_err(value_error)?;
        let run = config.twin_run(SimClock).map_err(value_error)?;
        Ok(PyTwinRun {
            ring: Arc::new(Ring::new(config.ring_capacity)),
            shared: run.shared(),
            config,
            driver: Mutex::new(Driver::Sim(Box::new(run))),
        })
    }

    /// Simulated time: enable on the first call, then run until done or until `chunk` log
    /// records wait in the ring. Returns True while the run goes on.
    fn run_chunk(&self, py: Python<'_>, chunk: usize) -> PyResult<bool> {
        let taken = std::mem::replace(&mut *self.driver(), Driver::Taken);
        let mut r = match taken {
            Driver::Sim(r) => r,
            Driver::Finished(..) => {
                *self.driver() = taken;
                return Ok(false);
            }
            other => {
                *self.driver() = other;
                return Err(PyRuntimeError::new_err(
                    "run_chunk: this run is a real-time run",
                ));
            }
        };
        if r.phase() == Phase::Configured {
            // a refusal leaves the run faulted with its reason, reported in `outcome`
            let _ = r.enable();
        }
        let ring = self.ring.clone();
        let (r, more) = py.allow_threads(move || {
            let more = r.run_chunk(&ring, chunk);
            (r, more)
        });
        *self.driver() = if more {
            Driver::Sim(r)
        } else {
            Driver::Finished(Box::new(r.outcome(&self.ring)), None)
        };
        Ok(more)
    }

    /// Simulated time on its own thread, waiting for the drain when the ring fills: drain
    /// with `drain` while it runs, on this thread.
    fn start_simulated(&self) -> PyResult<()> {
        let r = self.take_configured("start_simulated")?;
        match spawn_simulated(*r, self.ring.clone()) {
            Ok(handle) => {
                *self.driver() = Driver::SimThread(handle);
                Ok(())
            }
            Err(e) => Err(PyRuntimeError::new_err(e.to_string())),
        }
    }

    /// Wall-clock time: the run on its own thread (SCHED_FIFO and mlockall where permitted).
    /// Drain the ring with `drain` while it runs.
    fn start_realtime(&self, priority: i32) -> PyResult<()> {
        let sim = self.take_configured("start_realtime")?;
        let period = self.config.period;
        match self.config.twin_run(RtClock::new(period)) {
            Ok(run) => self.launch(run, priority),
            Err(e) => {
                *self.driver() = Driver::Sim(sim);
                Err(value_error(e))
            }
        }
    }

    /// Run in real time over an EtherCAT bus instead of the twin: `bus_json` is the rig
    /// file's `[backend]` (`vivrig_bus::master::BusConfig`). The bus is brought to OP here,
    /// before the loop starts; an error says what on the bus did not match. A stop asked
    /// meanwhile stops the run on its first tick.
    fn start_bus(&self, py: Python<'_>, bus_json: &str, priority: i32) -> PyResult<()> {
        let bus = BusConfig::from_json(bus_json).map_err(value_error)?;
        let sim = self.take_configured("start_bus")?;
        let period = self.config.period;
        let run = py
            .allow_threads(|| EthercatBackend::open(bus))
            .map_err(PyRuntimeError::new_err)
            .and_then(|backend| {
                self.config
                    .run_on(backend, RtClock::new(period))
                    .map_err(value_error)
            });
        match run {
            Ok(run) => self.launch(run, priority),
            Err(e) => {
                *self.driver() = Driver::Sim(sim);
                Err(e)
            }
        }
    }

    fn is_done(&self) -> bool {
        match &*self.driver() {
            Driver::Finished(..) => true,
            Driver::Realtime(h) => h.is_finished(),
            Driver::SimThread(h) => h.is_finished(),
            _ => false,
        }
    }

    /// The run's phase now (docs/runtime.md, "Lifecycle").
    fn phase(&self) -> &'static str {
        self.shared.phase().name()
    }

    /// Ask for a controlled stop; the supervisor plans it on the next tick.
    fn request_stop(&self) {
        self.shared.request_stop();
    }

    /// The loop's timing so far, as the loop last published it (every 256 ticks); on a bus
    /// also its frames, lost frames and working-counter errors.
    fn live_timing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.shared.live_timing();
        let d = PyDict::new(py);
        d.set_item("ticks", t.ticks)?;
        d.set_item("overruns", t.overruns)?;
        d.set_item("missed_deadlines", t.missed_deadlines)?;
        d.set_item("compute_p50_s", t.compute_p50)?;
        d.set_item("compute_p99_s", t.compute_p99)?;
        d.set_item("lateness_p99_s", t.lateness_p99)?;
        d.set_item("lateness_max_s", t.lateness_max)?;
        if let Some(b) = t.bus {
            d.set_item("bus_frames", b.frames)?;
            d.set_item("bus_frames_lost", b.lost)?;
            d.set_item("bus_wkc_errors", b.wkc_errors)?;
        }
        Ok(d)
    }

    /// Move up to `max_records` log records out of the ring, as an array (k, len(CHANNELS)).
    fn drain<'py>(&self, py: Python<'py>, max_records: usize) -> Bound<'py, PyArray2<f64>> {
        // sized by what waits, not by the limit: a drain of an empty ring is free. This is the
        // ring's one consumer and its length only grows meanwhile, so every row is filled.
        let n = self.ring.len().min(max_records);
        // SAFETY: the array is C-contiguous, new and unshared; all n rows are written below
        // before Python can see it
        let out = unsafe { PyArray2::<f64>::new(py, [n, LogRecord::FIELDS], false) };
        let popped = self
            .ring
            .pop_values(unsafe { out.as_slice_mut() }.expect("a new array is contiguous"));
        assert_eq!(
            popped, n,
            "the ring's only consumer drained fewer records than waited"
        );
        out
    }

    /// The run's summary once it is done, as JSON.
    fn outcome_json(&self, py: Python<'_>) -> PyResult<String> {
        let panicked = || PyRuntimeError::new_err("the run's thread panicked");
        let taken = std::mem::replace(&mut *self.driver(), Driver::Taken);
        let finished = match taken {
            Driver::Realtime(h) => match py.allow_threads(|| h.join()) {
                Ok((out, grant)) => Driver::Finished(Box::new(out), Some(grant)),
                Err(_) => return Err(panicked()),
            },
            Driver::SimThread(h) => match py.allow_threads(|| h.join()) {
                Ok(out) => Driver::Finished(Box::new(out), None),
                Err(_) => return Err(panicked()),
            },
            other => other,
        };
        let mut d = self.driver();
        *d = finished;
        let Driver::Finished(out, grant) = &*d else {
            return Err(PyRuntimeError::new_err("outcome: the run has not finished"));
        };
        Ok(out.summary(grant.as_ref()).to_string())
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let mut table = Vec::new();
    for c in CHANNELS {
        let d = PyDict::new(py);
        d.set_item("name", c.name)?;
        d.set_item("group", c.group.name())?;
        d.set_item("unit", c.unit)?;
        d.set_item("axis", c.axis)?;
        d.set_item("compress", c.compress)?;
        d.set_item("description", c.description)?;
        table.push(d);
    }
    m.add("CHANNELS", table)?;
    m.add("PHASES", Phase::ALL.map(Phase::name).to_vec())?;
    m.add_class::<PySosCascade>()?;
    m.add_class::<PyTwinRun>()?;
    m.add_class::<bus::PyBusEmulator>()?;
    m.add_function(wrap_pyfunction!(sosfilt, m)?)?;
    m.add_function(wrap_pyfunction!(bus_scan, m)?)?;
    m.add_function(wrap_pyfunction!(latency_test, m)?)?;
    m.add_function(wrap_pyfunction!(stop_distance, m)?)?;
    m.add_function(wrap_pyfunction!(linear_structure_sections, m)?)?;
    m.add_function(wrap_pyfunction!(structure_forces, m)?)?;
    m.add_function(wrap_pyfunction!(rig_free, m)?)?;
    Ok(())
}
