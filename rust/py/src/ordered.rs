//! `vlfs_core::ordered` for numpy arrays.

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::arrays::{contiguous, view};
use crate::errors::Result;

/// ``weights @ values`` for a ``(m, k)`` and a ``(k, n)`` float64 array,
/// each entry summed over ``k`` in order, a correctly rounded product and sum
/// a term: bitwise the same on every processor (``vlfs.ordered``).
///
/// Raises
/// ------
/// InputError
///     Not 2-D float64 arrays, shapes that do not meet, or a non-finite entry.
#[pyfunction]
pub fn weighted_sum<'py>(
    py: Python<'py>,
    weights: &Bound<'py, PyAny>,
    values: &Bound<'py, PyAny>,
) -> Result<Bound<'py, PyAny>> {
    let weights = contiguous::<f64>("weights", "float64", weights)?;
    let values = contiguous::<f64>("values", "float64", values)?;
    let (weights_view, values_view) = (view(&weights), view(&values));
    let total = py.detach(|| vlfs_core::ordered::weighted_sum(weights_view, values_view))?;
    let shape = [weights.shape()[0], values.shape()[1]];
    Ok(PyArray1::from_vec(py, total).reshape(shape)?.into_any())
}
