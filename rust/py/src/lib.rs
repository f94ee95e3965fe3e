//! pyo3 binding of `vlfs-core`: the engine's model, schemes, schedule and
//! seed waves as Python objects. Arguments are converted once (numpy arrays
//! checked, then copied by the core); runs step with the GIL released and
//! Ctrl-C checked while they run; every core error becomes the `vlfs.errors`
//! exception that fits it (`errors`).

use pyo3::prelude::*;

mod arrays;
mod campaign;
mod errors;
mod model;
mod scheme;

/// The compiled core of vlfs (use `vlfs.engine`).
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scheme::Newmark>()?;
    m.add_class::<scheme::GeneralizedAlpha>()?;
    m.add_class::<scheme::Rk4>()?;
    m.add_class::<model::Convolution>()?;
    m.add_class::<model::StateSpaceMemory>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<campaign::Schedule>()?;
    m.add_class::<campaign::SeedWaves>()?;
    m.add_function(wrap_pyfunction!(campaign::_panicking_campaign, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
