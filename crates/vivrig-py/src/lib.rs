//! Python bindings: `vivrig._core`.
//!
//! Only plain numbers cross this boundary (ARCHITECTURE.md): Python hands over
//! second-order sections and sample blocks, Rust hands back arrays.

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use vivrig_core::SosCascade;

fn rows_from(sos: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 6]>> {
    let view = sos.as_array();
    if view.ncols() != 6 || view.nrows() == 0 {
        return Err(PyValueError::new_err(format!(
            "sos must have shape (n_sections, 6) with n_sections >= 1, got {:?}",
            view.shape()
        )));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect())
}

fn cascade_from(sos: &PyReadonlyArray2<'_, f64>) -> PyResult<SosCascade> {
    SosCascade::new(&rows_from(sos)?).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A discrete controller realised as a cascade of second-order sections.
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

    /// Advance one sample.
    fn step(&mut self, x: f64) -> f64 {
        self.inner.step(x)
    }

    /// Filter a block, carrying state across calls.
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

    /// Raise ValueError unless every pole is strictly inside the unit circle.
    fn require_stable(&self) -> PyResult<()> {
        self.inner
            .require_stable()
            .map_err(|e| PyValueError::new_err(e.to_string()))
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

/// Filter `x` through the cascade `sos` from rest; the counterpart of `scipy.signal.sosfilt`.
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

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PySosCascade>()?;
    m.add_function(wrap_pyfunction!(sosfilt, m)?)?;
    Ok(())
}
