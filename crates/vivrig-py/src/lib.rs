//! `vivrig._core`: the registration of vivrig-core's types for Python, and nothing more. A
//! run is `Runner(config)`: the configuration crosses as a dict checked against the core's
//! serde types (errors name the field by its path), and the outcome comes back as a dict of
//! the core's typed outcome. Every rule lives in the core crates, where cargo tests them; the
//! stub `python/vivrig/_core.pyi` types every call.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pythonize::{depythonize, pythonize};
use serde::Serialize;
use vivrig_core::config::{parse_value, RunConfig};
use vivrig_core::runner::Runner;
use vivrig_core::structure::{Linear, StructureConfig};
use vivrig_core::{channels, Error, SosCascade};
use vivrig_emulator::emulator::{Background, EmulatorConfig};

fn err(e: Error) -> PyErr {
    if e.is_input() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

fn to_py<T: Serialize>(py: Python<'_>, v: &T) -> PyResult<PyObject> {
    Ok(pythonize(py, v)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
        .unbind())
}

fn value(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<serde_json::Value> {
    depythonize(obj).map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

fn cascade(sos: &PyReadonlyArray2<'_, f64>) -> PyResult<SosCascade> {
    let v = sos.as_array();
    if v.ncols() != 6 {
        let shape = v.shape();
        return Err(PyValueError::new_err(format!(
            "sos must have shape (n_sections, 6), got {shape:?}"
        )));
    }
    let rows: Vec<[f64; 6]> = v
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect();
    SosCascade::new(&rows).map_err(|e| err(e.into()))
}

/// One run, from its configuration to its outcome (`vivrig_core::runner::Runner`).
#[pyclass(name = "Runner", module = "vivrig._core", frozen)]
struct PyRunner(Runner);

#[pymethods]
impl PyRunner {
    #[new]
    fn new(config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let cfg = RunConfig::from_value(value(config, "run configuration")?).map_err(err)?;
        Ok(PyRunner(
            Runner::new(cfg, &vivrig_ethercat::Ethercat).map_err(err)?,
        ))
    }

    fn start(&self, py: Python<'_>) -> PyResult<()> {
        py.allow_threads(|| self.0.start()).map_err(err)
    }

    /// Up to `max_records` log records, as an array (k, len(CHANNELS)).
    fn drain<'py>(&self, py: Python<'py>, max_records: usize) -> Bound<'py, PyArray2<f64>> {
        let n = py.allow_threads(|| self.0.fill(max_records));
        // SAFETY: new, C-contiguous and unshared; all n rows are written before Python sees it
        let out = unsafe { PyArray2::<f64>::new(py, [n, Runner::FIELDS], false) };
        let popped = self
            .0
            .pop(unsafe { out.as_slice_mut() }.expect("contiguous"));
        assert_eq!(
            popped, n,
            "the ring's only consumer drained fewer records than waited"
        );
        out
    }

    fn request_stop(&self) {
        self.0.request_stop()
    }

    fn request_estop(&self) {
        self.0.request_estop()
    }

    fn phase(&self) -> &'static str {
        self.0.phase().name()
    }

    /// "simulated" or "realtime".
    #[getter]
    fn clock(&self) -> &'static str {
        self.0.clock().name()
    }

    /// "twin", "rig_free" or "ethercat".
    #[getter]
    fn backend(&self) -> &'static str {
        self.0.backend()
    }

    fn is_done(&self, py: Python<'_>) -> bool {
        py.allow_threads(|| self.0.is_done())
    }

    fn live(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.0.live())
    }

    fn outcome(&self, py: Python<'_>) -> PyResult<PyObject> {
        let out = py.allow_threads(|| self.0.outcome()).map_err(err)?;
        to_py(py, &out)
    }
}

/// The rig's emulated EtherCAT SubDevices on an interface (`vivrig_emulator`).
#[pyclass(name = "BusEmulator", module = "vivrig._core")]
struct PyBusEmulator(Background);

#[pymethods]
impl PyBusEmulator {
    #[new]
    fn new(iface: &str, config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let cfg = EmulatorConfig::from_value(value(config, "bus emulator configuration")?);
        Ok(PyBusEmulator(
            Background::start(iface, &cfg.map_err(err)?).map_err(err)?,
        ))
    }

    fn stop(&self) {
        self.0.stop()
    }

    fn is_done(&self) -> bool {
        self.0.is_done()
    }

    fn join(&mut self, py: Python<'_>) -> PyResult<PyObject> {
        let stats = py.allow_threads(|| self.0.join()).map_err(err)?;
        to_py(py, &stats)
    }
}

#[pyfunction]
fn sosfilt<'py>(
    py: Python<'py>,
    sos: PyReadonlyArray2<'py, f64>,
    x: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mut c = cascade(&sos)?;
    let mut out = x.as_array().to_vec();
    py.allow_threads(|| c.process_in_place(&mut out));
    Ok(out.into_pyarray(py))
}

#[pyfunction]
fn require_stable(sos: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
    cascade(&sos)?.require_stable().map_err(|e| err(e.into()))
}

#[pyfunction]
fn bus_scan(py: Python<'_>, iface: &str) -> PyResult<PyObject> {
    let found = py
        .allow_threads(|| vivrig_ethercat::master::scan(iface))
        .map_err(err)?;
    to_py(py, &found)
}

#[pyfunction]
fn bus_commission(py: Python<'_>, config: &Bound<'_, PyAny>) -> PyResult<PyObject> {
    let cfg: vivrig_ethercat::commission::CommissionConfig =
        parse_value(value(config, "bus commission")?, "bus commission").map_err(err)?;
    let report = py
        .allow_threads(|| vivrig_ethercat::commission::commission(&cfg))
        .map_err(err)?;
    to_py(py, &report)
}

#[pyfunction]
fn latency_test(py: Python<'_>, period: f64, duration: f64, priority: i32) -> PyResult<PyObject> {
    let r = py.allow_threads(|| vivrig_core::rt::latency_report(period, duration, priority));
    to_py(py, &r.map_err(err)?)
}

#[pyfunction]
fn stop_distance(v: f64, decel: f64, lag: f64, period: f64) -> f64 {
    vivrig_core::supervisor::stop_distance(v, decel, lag, period)
}

#[pyfunction]
fn linear_structure_sections<'py>(
    py: Python<'py>,
    mass: f64,
    damping: f64,
    stiffness: f64,
    period: f64,
    prewarp: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = Linear::new(mass, damping, stiffness, period, prewarp).map_err(err)?;
    let flat = Array2::from_shape_vec((2, 6), s.sections().concat()).expect("two rows of six");
    Ok(flat.into_pyarray(py))
}

#[pyfunction]
fn structure_forces<'py>(
    py: Python<'py>,
    structure: &Bound<'py, PyAny>,
    y: PyReadonlyArray1<'py, f64>,
    v: PyReadonlyArray1<'py, f64>,
) -> PyResult<vivrig_core::structure::Forces> {
    let cfg: StructureConfig =
        parse_value(value(structure, "structure")?, "structure").map_err(err)?;
    let (y, v) = (y.as_array().to_vec(), v.as_array().to_vec());
    py.allow_threads(|| cfg.forces(&y, &v)).map_err(err)
}

/// The JSON Schema of every document that crosses, by its type's name.
#[pyfunction]
fn schemas(py: Python<'_>) -> PyResult<PyObject> {
    let mut all = vivrig_core::schemas();
    all.extend(vivrig_emulator::emulator::schemas());
    all.insert(
        "BusScan",
        vivrig_core::given::<vivrig_ethercat::master::BusScan>(),
    );
    all.insert(
        "CommissionConfig",
        vivrig_core::taken::<vivrig_ethercat::commission::CommissionConfig>(),
    );
    all.insert(
        "CommissionReport",
        vivrig_core::given::<vivrig_ethercat::commission::CommissionReport>(),
    );
    to_py(py, &all)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CHANNELS", to_py(py, &channels::table())?)?;
    m.add(
        "PHASES",
        vivrig_core::run::Phase::ALL.map(|p| p.name()).to_vec(),
    )?;
    m.add_class::<PyRunner>()?;
    m.add_class::<PyBusEmulator>()?;
    let functions = [
        wrap_pyfunction!(sosfilt, m)?,
        wrap_pyfunction!(require_stable, m)?,
        wrap_pyfunction!(bus_scan, m)?,
        wrap_pyfunction!(bus_commission, m)?,
        wrap_pyfunction!(latency_test, m)?,
        wrap_pyfunction!(stop_distance, m)?,
        wrap_pyfunction!(linear_structure_sections, m)?,
        wrap_pyfunction!(structure_forces, m)?,
        wrap_pyfunction!(schemas, m)?,
    ];
    for f in functions {
        m.add_function(f)?;
    }
    Ok(())
}
