//! Conversions between numpy arrays and `Vec2` slices, with errors that name the
//! argument and the shape that was expected.

use crowdsim::SimError;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use orca::Vec2;
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyString};

/// Reads `obj` (any array-like) as float64 points of shape `(rows, 2)`.
///
/// # Arguments
/// * `name` - the Python argument's name, for the error message.
/// * `rows` - the required number of rows, if fixed.
pub(crate) fn points(obj: &Bound<'_, PyAny>, name: &str, rows: Option<usize>) -> PyResult<Vec<Vec2>> {
    let want = match rows {
        Some(n) => format!("({n}, 2)"),
        None => "(N, 2)".to_string(),
    };
    let flat = float_pairs(obj, name, rows, &want)?;
    finite(&flat, name)?;
    Ok(flat.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect())
}

/// The float64 values of `obj`, which must have shape `(rows, 2)` (`want` as the error
/// states it), row-major and unchecked for NaN.
fn float_pairs(obj: &Bound<'_, PyAny>, name: &str, rows: Option<usize>, want: &str) -> PyResult<Vec<f64>> {
    let array = float_array(obj, name)?;
    let shape = array.shape().to_vec();
    if shape.len() != 2 || shape[1] != 2 || rows.is_some_and(|n| n != shape[0]) {
        return Err(PyValueError::new_err(format!("{name} must have shape {want}, got {}", shape_tuple(&shape))));
    }
    let array = array.cast_into::<PyArray2<f64>>().map_err(|_| shape_error(name, want))?;
    let view = array.readonly();
    Ok(view.as_slice().map_err(|_| shape_error(name, want))?.to_vec())
}

/// Reads `obj` (a sequence of array-likes of shape `(K, 2)`) as polygon rings, leaving
/// their values (NaN included) for the simulator to check and name.
pub(crate) fn rings(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<crowdsim::Ring>> {
    let mut out = Vec::new();
    let items = obj.try_iter().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a list of polygons, each a list of [x, y] vertices"))
    })?;
    for (i, item) in items.enumerate() {
        let flat = float_pairs(&item?, &format!("{name}[{i}]"), None, "(K, 2)")?;
        out.push(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect());
    }
    Ok(out)
}

/// Reads `obj` as one 2-vector.
pub(crate) fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec2> {
    let array = float_array(obj, name)?;
    let shape = array.shape().to_vec();
    if shape != [2] {
        return Err(PyValueError::new_err(format!("{name} must have shape (2,), got {}", shape_tuple(&shape))));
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
        return Err(PyValueError::new_err(format!("{name} must have shape ({rows},), got {}", shape_tuple(&shape))));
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
        Some(i) => Err(PyValueError::new_err(format!("{name} must be finite, got {} at flat index {i}", values[i]))),
    }
}

/// A simulator error as a Python exception: an env index out of range is an
/// `IndexError`, everything else (bad values, unknown names, impossible density) a
/// `ValueError`; the message names the field.
pub(crate) fn sim_error(e: SimError) -> PyErr {
    match e {
        SimError::EnvIndex { .. } => PyIndexError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// The array's dtype kind character (`'f'` float, `'i'` int, `'b'` bool, ...) and name.
fn dtype_of(array: &Bound<'_, PyAny>) -> PyResult<(char, String)> {
    let dtype = array.getattr("dtype")?;
    Ok((dtype.getattr("kind")?.extract()?, dtype.getattr("name")?.extract()?))
}

/// `numpy.asarray(obj)`, keeping the dtype, for checks before conversion.
fn as_array<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    obj.py().import("numpy")?.call_method1("asarray", (obj,))
}

/// Reads float pairs of shape `(rows, 2)` into `out` as float32. Float arrays of any
/// precision are accepted; anything else (ints, bools, objects) is a `TypeError`, since
/// a velocity given as integers is more likely a bug than a wish.
pub(crate) fn f32_pairs(obj: &Bound<'_, PyAny>, name: &str, rows: usize, out: &mut Vec<f32>) -> PyResult<()> {
    let array = match obj.cast::<PyArray2<f32>>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let array = as_array(obj)?;
            let (kind, dtype) = dtype_of(&array)?;
            if kind != 'f' {
                return Err(PyTypeError::new_err(format!(
                    "{name} must be a float32 array of shape ({rows}, 2), got dtype {dtype}"
                )));
            }
            array.call_method1("astype", ("float32",))?.cast_into::<PyArray2<f32>>().map_err(|_| {
                PyValueError::new_err(format!("{name} must have shape ({rows}, 2), got {}", shape_text(&array)))
            })?
        }
    };
    let shape = array.shape().to_vec();
    if shape != [rows, 2] {
        return Err(PyValueError::new_err(format!("{name} must have shape ({rows}, 2), got {}", shape_tuple(&shape))));
    }
    out.clear();
    let view = array.readonly();
    // `as_slice` also accepts Fortran order, whose memory order is not the logical one:
    // only a C-ordered buffer is read flat, anything else element by element.
    if view.is_c_contiguous() {
        out.extend_from_slice(view.as_slice()?);
    } else {
        out.extend(view.as_array().iter().copied());
    }
    Ok(())
}

/// Reads float pairs of shape `(rows, 2)` as float64 (positions are kept exact).
pub(crate) fn f64_pairs(obj: &Bound<'_, PyAny>, name: &str, rows: usize) -> PyResult<Vec<f64>> {
    let array = as_array(obj)?;
    let (kind, dtype) = dtype_of(&array)?;
    if kind != 'f' && kind != 'i' && kind != 'u' {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a float array of shape ({rows}, 2), got dtype {dtype}"
        )));
    }
    Ok(points(&array, name, Some(rows))?.into_iter().flat_map(|p| [p.x, p.y]).collect())
}

/// Reads a boolean mask of shape `(rows,)`.
pub(crate) fn bool_mask(obj: &Bound<'_, PyAny>, name: &str, rows: usize) -> PyResult<Vec<bool>> {
    let array = as_array(obj)?;
    let (kind, dtype) = dtype_of(&array)?;
    if kind != 'b' {
        return Err(PyTypeError::new_err(format!("{name} must be a bool array of shape ({rows},), got dtype {dtype}")));
    }
    let array = array
        .cast_into::<PyArray1<bool>>()
        .map_err(|_| PyValueError::new_err(format!("{name} must have shape ({rows},)")))?;
    if array.len() != rows {
        return Err(PyValueError::new_err(format!("{name} must have shape ({rows},), got ({},)", array.len())));
    }
    Ok(array.readonly().as_array().iter().copied().collect())
}

fn shape_tuple(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

fn shape_text(array: &Bound<'_, PyAny>) -> String {
    array.getattr("shape").and_then(|s| s.str().map(|s| s.to_string())).unwrap_or_else(|_| "?".into())
}

/// A Python number (int, float or numpy scalar, not a bool) as f64, with errors that
/// name the argument: a flag or a string where a number belongs is a bug, not a wish.
pub(crate) fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyString>() {
        return Err(type_error(obj, name, "a number"));
    }
    if obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>() {
        return obj.extract::<f64>().map_err(|_| {
            PyValueError::new_err(format!("{name} must be a number within float64's range, got {}", repr(obj)))
        });
    }
    obj.extract::<f64>().map_err(|_| type_error(obj, name, "a number"))
}

/// A Python whole number (int or numpy integer, not a bool) in `0..=max`.
pub(crate) fn whole(obj: &Bound<'_, PyAny>, name: &str, max: u64) -> PyResult<u64> {
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyString>() {
        return Err(type_error(obj, name, "an int"));
    }
    let Ok(index) = obj.call_method0("__index__") else {
        return Err(type_error(obj, name, "an int"));
    };
    match index.extract::<u64>() {
        Ok(n) if n <= max => Ok(n),
        _ => Err(PyValueError::new_err(format!("{name} must be an int in [0, {max}], got {}", repr(obj)))),
    }
}

/// A Python bool (or numpy bool).
pub(crate) fn boolean(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    if obj.is_instance_of::<PyBool>() {
        return obj.extract();
    }
    if obj.get_type().name().is_ok_and(|n| n == "bool" || n == "bool_") {
        if let Ok(b) = obj.call_method0("__bool__").and_then(|b| b.extract::<bool>()) {
            return Ok(b);
        }
    }
    Err(type_error(obj, name, "a bool"))
}

/// A Python str.
pub(crate) fn text(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    obj.cast::<PyString>().map(|s| s.to_string()).map_err(|_| type_error(obj, name, "a str"))
}

fn type_error(obj: &Bound<'_, PyAny>, name: &str, want: &str) -> PyErr {
    let kind = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    PyTypeError::new_err(format!("{name} must be {want}, got {kind} {}", repr(obj)))
}

fn repr(obj: &Bound<'_, PyAny>) -> String {
    let text = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    if text.chars().count() > 60 {
        format!("{}...", text.chars().take(57).collect::<String>())
    } else {
        text
    }
}
