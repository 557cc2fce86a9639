//! The bus half of `vivrig._core`: the EtherCAT SubDevice emulator as a background thread.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use vivrig_bus::emulator::{print_event, Emulator, EmulatorConfig, EmulatorStats};

#[pyclass(name = "BusEmulator", module = "vivrig._core")]
pub struct PyBusEmulator {
    iface: String,
    emulator: Option<Emulator>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<Result<EmulatorStats, String>>>,
}

#[pymethods]
impl PyBusEmulator {
    #[new]
    fn new(iface: &str, config_json: &str) -> PyResult<Self> {
        let cfg = EmulatorConfig::from_json(config_json).map_err(PyValueError::new_err)?;
        let emulator = Emulator::new(&cfg).map_err(PyValueError::new_err)?;
        Ok(PyBusEmulator {
            iface: iface.to_string(),
            emulator: Some(emulator),
            stop: Arc::new(AtomicBool::new(false)),
            handle: None,
        })
    }

    /// Start serving frames; events print to stdout as JSON lines.
    fn start(&mut self) -> PyResult<()> {
        let Some(mut emu) = self.emulator.take() else {
            return Err(PyRuntimeError::new_err("this emulator has already started"));
        };
        let (iface, stop) = (self.iface.clone(), self.stop.clone());
        self.handle = Some(
            std::thread::Builder::new()
                .name("vivrig-bus-emulator".into())
                .spawn(move || {
                    emu.serve(&iface, &stop, &mut print_event)?;
                    Ok(emu.stats.clone())
                })
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
        );
        Ok(())
    }

    fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    fn is_done(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// Wait for the thread; its statistics as JSON, or its error as a RuntimeError.
    fn join(&mut self, py: Python<'_>) -> PyResult<String> {
        let Some(h) = self.handle.take() else {
            return Err(PyRuntimeError::new_err("this emulator was not started"));
        };
        let r = py.allow_threads(|| h.join());
        match r {
            Ok(Ok(stats)) => Ok(serde_json::to_string(&stats).unwrap_or_default()),
            Ok(Err(e)) => Err(PyRuntimeError::new_err(e)),
            Err(_) => Err(PyRuntimeError::new_err("the emulator thread panicked")),
        }
    }
}
