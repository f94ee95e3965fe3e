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
mod ordered;
mod scheme;

/// The vector path the engine steps on (``VLFS_SIMD``, or the widest available).
///
/// Raises
/// ------
/// InputError
///     ``VLFS_SIMD`` names no path, or one this processor lacks.
#[pyfunction]
fn simd_path() -> errors::Result<&'static str> {
    Ok(vlfs_core::simd::active()?.name())
}

/// The vector paths this processor can run, widest first.
#[pyfunction]
fn simd_paths() -> Vec<&'static str> {
    vlfs_core::simd::available()
        .into_iter()
        .map(|path| path.name())
        .collect()
}

/// The compiled core of vlfs (use `vlfs.engine`).
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scheme::Newmark>()?;
    m.add_class::<scheme::GeneralizedAlpha>()?;
    m.add_class::<scheme::Rk4>()?;
    m.add_class::<model::Convolution>()?;
    m.add_class::<model::StateSpaceMemory>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<model::Spring>()?;
    m.add_class::<campaign::Schedule>()?;
    m.add_class::<campaign::SeedWaves>()?;
    m.add_function(wrap_pyfunction!(campaign::_panicking_campaign, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::reversals, m)?)?;
    m.add_function(wrap_pyfunction!(ordered::weighted_sum, m)?)?;
    m.add_function(wrap_pyfunction!(simd_path, m)?)?;
    m.add_function(wrap_pyfunction!(simd_paths, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
