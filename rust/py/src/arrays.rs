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

/// The core's view of an array [`array`] or [`contiguous`] checked.
pub fn view<'a>(array: &'a PyReadonlyArrayDyn<'_, f64>) -> ArrayView<'a> {
    // `array` and `contiguous` checked that `as_slice` succeeds.
    ArrayView::new(array.as_slice().unwrap_or(&[]), array.shape())
}

/// A numpy array of element type `T` in any layout (a model's, kept as a copy;
/// arrays that arrive unaligned from the network), as a C-contiguous, aligned
/// one: itself, or its copy by numpy.
pub fn contiguous<'py, T: Element>(
    name: &str,
    kind: &str,
    value: &Bound<'py, PyAny>,
) -> Result<PyReadonlyArrayDyn<'py, T>> {
    let readonly = typed::<T>(name, kind, value)?;
    // `as_slice` also takes a Fortran-ordered array, as it lies in memory.
    if readonly.is_c_contiguous() && readonly.as_slice().is_ok() {
        return Ok(readonly);
    }
    typed::<T>(name, kind, &value.call_method1("copy", ("C",))?)
}

/// [`contiguous`] of an argument that may be `None`.
pub fn optional_contiguous<'py>(
    name: &str,
    value: Option<&Bound<'py, PyAny>>,
) -> Result<Option<PyReadonlyArrayDyn<'py, f64>>> {
    value
        .filter(|v| !v.is_none())
        .map(|v| contiguous(name, "float64", v))
        .transpose()
}

/// [`contiguous`], copied into a vector, with its shape.
pub fn copied<T: Element + Copy>(
    name: &str,
    kind: &str,
    value: &Bound<'_, PyAny>,
) -> Result<(Vec<T>, Vec<usize>)> {
    let readonly = contiguous::<T>(name, kind, value)?;
    let data = readonly
        .as_slice()
        .map_err(|e| input_error(format!("`{name}`: {e}")))?;
    Ok((data.to_vec(), readonly.shape().to_vec()))
}
