//! Conversions between numpy arrays and `Vec2` slices, with errors that name the
//! argument and the shape that was expected.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use orca::Vec2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Reads `obj` (any array-like) as float64 points of shape `(rows, 2)`.
///
/// # Arguments
/// * `name` - the Python argument's name, for the error message.
/// * `rows` - the required number of rows, if fixed.
pub(crate) fn points(obj: &Bound<'_, PyAny>, name: &str, rows: Option<usize>) -> PyResult<Vec<Vec2>> {
    let array = float_array(obj, name)?;
    let shape = array.shape().to_vec();
    let want = match rows {
        Some(n) => format!("({n}, 2)"),
        None => "(N, 2)".to_string(),
    };
    if shape.len() != 2 || shape[1] != 2 || rows.is_some_and(|n| n != shape[0]) {
        return Err(PyValueError::new_err(format!("{name} must have shape {want}, got {shape:?}")));
    }
    let array = array.cast_into::<PyArray2<f64>>().map_err(|_| shape_error(name, &want))?;
    let view = array.readonly();
    let flat = view.as_slice().map_err(|_| shape_error(name, &want))?;
    finite(flat, name)?;
    Ok(flat.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect())
}

/// Reads `obj` as one 2-vector.
pub(crate) fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec2> {
    let array = float_array(obj, name)?;
    let shape = array.shape().to_vec();
    if shape != [2] {
        return Err(PyValueError::new_err(format!("{name} must have shape (2,), got {shape:?}")));
    }
    let array = array.cast_into::<PyArray1<f64>>().map_err(|_| shape_error(name, "(2,)"))?;
    let view = array.readonly();
    let flat = view.as_slice().map_err(|_| shape_error(name, "(2,)"))?;
    finite(flat, name)?;
    Ok(Vec2::new(flat[0], flat[1]))
}

/// Reads `obj` as a float64 vector of length `rows`.
pub(crate) fn scalars(obj: &Bound<'_, PyAny>, name: &str, rows: usize) -> PyResult<Vec<f64>> {
    let array = float_array(obj, name)?;
    let shape = array.shape().to_vec();
    if shape != [rows] {
        return Err(PyValueError::new_err(format!("{name} must have shape ({rows},), got {shape:?}")));
    }
    let array = array.cast_into::<PyArray1<f64>>().map_err(|_| shape_error(name, "(N,)"))?;
    let view = array.readonly();
    let flat = view.as_slice().map_err(|_| shape_error(name, "(N,)"))?;
    finite(flat, name)?;
    Ok(flat.to_vec())
}

/// A fresh `(N, 2)` float64 array holding `points`.
pub(crate) fn to_array<'py>(py: Python<'py>, points: impl ExactSizeIterator<Item = Vec2>) -> Bound<'py, PyArray2<f64>> {
    let n = points.len();
    let mut flat = Vec::with_capacity(2 * n);
    for p in points {
        flat.push(p.x);
        flat.push(p.y);
    }
    PyArray1::from_vec(py, flat).reshape([n, 2]).expect("2n elements reshape to (n, 2)")
}

/// `numpy.ascontiguousarray(obj, dtype=float64)`: one Python call per argument, not per
/// element, so lists and other dtypes are accepted the numpy way.
fn float_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, numpy::PyUntypedArray>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let array = np
        .call_method1("ascontiguousarray", (obj, "float64"))
        .map_err(|e| PyValueError::new_err(format!("{name} must be an array of numbers: {e}")))?;
    Ok(array.cast_into::<numpy::PyUntypedArray>()?)
}

fn shape_error(name: &str, want: &str) -> PyErr {
    PyValueError::new_err(format!("{name} must be a float64 array of shape {want}"))
}

fn finite(values: &[f64], name: &str) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PyValueError::new_err(format!(
            "{name} must be finite, got {} at flat index {i}",
            values[i]
        ))),
    }
}
