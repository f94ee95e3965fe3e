//! The schemes as frozen Python values, each checked where it is made
//! (`vlfs.engine` re-exports them).

use std::hash::{Hash, Hasher};

use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::{Result, input_error};

/// The bits of `value`, the same for 0 and -0 (which compare equal).
fn bits(value: f64) -> u64 {
    (value + 0.0).to_bits()
}

/// Newmark's method.
///
/// ``beta = 1/4, gamma = 1/2`` (the default) is the average-acceleration
/// rule: second order, unconditionally stable, no numerical dissipation.
/// The method is unconditionally stable whenever ``gamma >= 1/2`` and
/// ``beta >= (gamma + 1/2)^2 / 4``.
///
/// Parameters
/// ----------
/// beta : float
///     Displacement parameter, finite and > 0 (the stepper is implicit).
/// gamma : float
///     Velocity parameter, finite and >= 1/2 (smaller values amplify every mode).
///
/// Raises
/// ------
/// InputError
///     A parameter outside its range, named in the message.
#[pyclass(frozen, eq, hash, skip_from_py_object, module = "vlfs.engine")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newmark(pub vlfs_core::Newmark);

impl Hash for Newmark {
    fn hash<H: Hasher>(&self, state: &mut H) {
        (bits(self.0.beta()), bits(self.0.gamma())).hash(state);
    }
}

#[pymethods]
impl Newmark {
    #[new]
    #[pyo3(signature = (beta=0.25, gamma=0.5))]
    fn new(beta: f64, gamma: f64) -> Result<Self> {
        Ok(Self(vlfs_core::Newmark::new(beta, gamma)?))
    }

    /// Displacement parameter.
    #[getter]
    fn beta(&self) -> f64 {
        self.0.beta()
    }

    /// Velocity parameter.
    #[getter]
    fn gamma(&self) -> f64 {
        self.0.gamma()
    }

    fn __repr__(&self) -> String {
        format!("Newmark(beta={}, gamma={})", self.0.beta(), self.0.gamma())
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let this = slf.get().0;
        (slf.get_type(), (this.beta(), this.gamma())).into_pyobject(slf.py())
    }
}

/// Chung and Hulbert's generalized-alpha method (J. Appl. Mech. 60, 1993).
///
/// Second order and unconditionally stable, with spectral radius ``rho_inf``
/// in the high-frequency limit: modes far above ``1/dt`` (stiff connectors)
/// are damped while low frequencies keep their accuracy. ``rho_inf = 1``
/// dissipates nothing, like average-acceleration Newmark.
///
/// Parameters
/// ----------
/// rho_inf : float
///     High-frequency spectral radius, in [0, 1] (default 0.8).
///
/// Raises
/// ------
/// InputError
///     ``rho_inf`` outside [0, 1].
#[pyclass(frozen, eq, hash, skip_from_py_object, module = "vlfs.engine")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralizedAlpha(pub vlfs_core::GeneralizedAlpha);

impl Hash for GeneralizedAlpha {
    fn hash<H: Hasher>(&self, state: &mut H) {
        bits(self.0.rho_inf()).hash(state);
    }
}

#[pymethods]
impl GeneralizedAlpha {
    #[new]
    #[pyo3(signature = (rho_inf=0.8))]
    fn new(rho_inf: f64) -> Result<Self> {
        Ok(Self(vlfs_core::GeneralizedAlpha::new(rho_inf)?))
    }

    /// High-frequency spectral radius.
    #[getter]
    fn rho_inf(&self) -> f64 {
        self.0.rho_inf()
    }

    fn __repr__(&self) -> String {
        format!("GeneralizedAlpha(rho_inf={})", self.0.rho_inf())
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        (slf.get_type(), (slf.get().0.rho_inf(),)).into_pyobject(slf.py())
    }
}

/// WEC-Sim's explicit scheme, for cross-checks with WEC-Sim.
///
/// Classical fourth-order Runge-Kutta with the memory force held over each
/// step (first order in ``dt`` with a kernel). A run needs the force at the
/// step midpoints and refuses a ``dt`` above the scheme's stability limit;
/// seed campaigns do not take it.
#[pyclass(frozen, eq, hash, skip_from_py_object, module = "vlfs.engine")]
#[derive(Debug, Clone, Copy, PartialEq, Hash)]
pub struct Rk4;

#[pymethods]
impl Rk4 {
    #[new]
    fn new() -> Self {
        Self
    }

    fn __repr__(&self) -> &'static str {
        "Rk4()"
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        (slf.get_type(), ()).into_pyobject(slf.py())
    }
}

/// The core scheme of a scheme value.
pub fn scheme_of(value: &Bound<'_, PyAny>) -> Result<vlfs_core::Scheme> {
    if let Ok(newmark) = value.cast::<Newmark>() {
        return Ok(vlfs_core::Scheme::Newmark(newmark.get().0));
    }
    if let Ok(alpha) = value.cast::<GeneralizedAlpha>() {
        return Ok(vlfs_core::Scheme::GeneralizedAlpha(alpha.get().0));
    }
    if value.cast::<Rk4>().is_ok() {
        return Ok(vlfs_core::Scheme::Rk4);
    }
    Err(input_error(format!(
        "`scheme` must be vlfs.engine.Newmark, GeneralizedAlpha or Rk4, got {}",
        value.get_type()
    )))
}

/// The scheme value of a core scheme.
pub fn scheme_value(py: Python<'_>, scheme: vlfs_core::Scheme) -> PyResult<Py<PyAny>> {
    Ok(match scheme {
        vlfs_core::Scheme::Newmark(s) => Py::new(py, Newmark(s))?.into_any(),
        vlfs_core::Scheme::GeneralizedAlpha(s) => Py::new(py, GeneralizedAlpha(s))?.into_any(),
        vlfs_core::Scheme::Rk4 => Py::new(py, Rk4)?.into_any(),
    })
}
