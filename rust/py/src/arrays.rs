//! numpy arguments as borrowed, checked core views, or as owned copies.

use numpy::{Element, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use vlfs_core::ArrayView;

use crate::errors::{Result, input_error};

/// A numpy array argument of element type `T`, borrowed read-only; `kind`
/// names the type in the error.
fn typed<'py, T: Element>(
    name: &str,
    kind: &str,
    value: &Bound<'py, PyAny>,
) -> Result<PyReadonlyArrayDyn<'py, T>> {
    let typed = value.cast::<PyArrayDyn<T>>().map_err(|_| {
        let dtype = value
            .getattr("dtype")
            .map(|d| d.to_string())
            .unwrap_or_else(|_| value.get_type().to_string());
        input_error(format!(
            "`{name}` must be a {kind} numpy array, got {dtype}"
        ))
    })?;
    typed
        .try_readonly()
        .map_err(|e| input_error(format!("`{name}`: {e}")))
}

/// A float64 numpy array argument, borrowed read-only: C-contiguous and aligned.
pub fn array<'py>(name: &str, value: &Bound<'py, PyAny>) -> Result<PyReadonlyArrayDyn<'py, f64>> {
    let readonly = typed(name, "float64", value)?;
    if !readonly.is_c_contiguous() {
        return Err(input_error(format!(
            "`{name}` must be C-contiguous; pass numpy.ascontiguousarray({name})"
        )));
    }
    if readonly.as_slice().is_err() {
        return Err(input_error(format!(
            "`{name}` must be aligned in memory; pass numpy.require({name}, requirements='CA')"
        )));
    }
    Ok(readonly)
}

/// [`array`] of an argument that may be `None`.
pub fn optional<'py>(
    name: &str,
    value: Option<&Bound<'py, PyAny>>,
) -> Result<Option<PyReadonlyArrayDyn<'py, f64>>> {
    value
        .filter(|v| !v.is_none())
        .map(|v| array(name, v))
        .transpose()
}

/// The core's view of an array [`array`] checked.
pub fn view<'a>(array: &'a PyReadonlyArrayDyn<'_, f64>) -> ArrayView<'a> {
    // `array` checked that `as_slice` succeeds.
    ArrayView::new(array.as_slice().unwrap_or(&[]), array.shape())
}

/// A numpy array of element type `T` in any layout, copied in C order, with its shape.
pub fn copied<T: Element + Copy>(
    name: &str,
    kind: &str,
    value: &Bound<'_, PyAny>,
) -> Result<(Vec<T>, Vec<usize>)> {
    let readonly = typed::<T>(name, kind, value)?;
    let data = match readonly.as_slice() {
        Ok(slice) => slice.to_vec(),
        Err(_) => readonly.as_array().iter().copied().collect(),
    };
    Ok((data, readonly.shape().to_vec()))
}
