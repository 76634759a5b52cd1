//! Conversions from Python values to core types that name the argument and the problem.
//!
//! Every numeric argument goes through [`real_array`]: `numpy.asarray` of the value, which
//! must hold real numbers (Python or numpy ints and floats). Booleans, complex numbers,
//! strings, bytes and other objects are refused (numpy would otherwise cast complex to
//! real with a warning and read bytes as their codes). Errors are
//! `uamgpr.ParameterError(field, problem)`.

use nalgebra::Vector3;
use numpy::{
    PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyInt, PyString};

pyo3::import_exception!(uamgpr.errors, ParameterError);

/// `uamgpr.ParameterError(field, problem)`.
pub(crate) fn invalid(field: &str, problem: &str) -> PyErr {
    ParameterError::new_err((field.to_owned(), problem.to_owned()))
}

/// A conversion's failure read as the input's fault. Only an `Exception` is: a
/// KeyboardInterrupt (Ctrl-C met while Python code ran for the conversion: an
/// `__iter__`, `__len__` or `__array__`, numpy's own) or a SystemExit passes through
/// unchanged, never turned into a ParameterError nor dropped.
pub(crate) trait InputResult<T> {
    /// The error replaced by `input()` when it is the input's fault.
    fn or_invalid(self, input: impl FnOnce() -> PyErr) -> PyResult<T>;
    /// `None` when the conversion failed by the input's fault.
    fn input_ok(self) -> PyResult<Option<T>>;
}

impl<T> InputResult<T> for PyResult<T> {
    fn or_invalid(self, input: impl FnOnce() -> PyErr) -> PyResult<T> {
        self.input_ok()?.ok_or_else(input)
    }

    fn input_ok(self) -> PyResult<Option<T>> {
        match self {
            Ok(v) => Ok(Some(v)),
            Err(e)
                if Python::attach(|py| e.is_instance_of::<pyo3::exceptions::PyException>(py)) =>
            {
                Ok(None)
            }
            Err(e) => Err(e),
        }
    }
}

/// A list or tuple of names `field` (feature names), each once: one string, anything that
/// is not a sequence of strings, or a name given twice is refused naming the field.
pub(crate) fn names(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<String>> {
    if obj.is_instance_of::<PyString>() {
        return Err(invalid(
            field,
            "must be a list of names, not one string (e.g. [\"u\", \"v\", \"w\"], not \"u v w\")",
        ));
    }
    let kind = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    let items = obj
        .try_iter()
        .or_invalid(|| invalid(field, &format!("must be a list of names, got {kind}")))?;
    let mut out = Vec::new();
    for item in items {
        let item = item?;
        let Ok(name) = item.extract::<String>() else {
            let kind = item
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default();
            return Err(invalid(
                field,
                &format!("must hold names (strings), got a {kind}"),
            ));
        };
        if out.contains(&name) {
            return Err(invalid(
                field,
                &format!("holds {name:?} twice: each name once"),
            ));
        }
        out.push(name);
    }
    Ok(out)
}

/// `numpy.asarray(obj)` as float64, checked to hold real numbers.
pub(crate) fn real_array<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let refuse = |what: &str| invalid(field, &format!("must be real numbers, not {what}"));
    if obj.is_instance_of::<PyString>() {
        return Err(refuse("a string"));
    }
    if obj.is_instance_of::<PyBytes>() || obj.is_instance_of::<PyByteArray>() {
        return Err(refuse("bytes"));
    }
    if obj.is_instance_of::<PyBool>() {
        return Err(refuse("a boolean"));
    }
    if obj.is_instance_of::<PyInt>() && obj.extract::<f64>().is_err() {
        return Err(invalid(
            field,
            "is an integer too large for a float (beyond ±1.8e308)",
        ));
    }
    let py = obj.py();
    let numpy = py.import("numpy")?;
    let array = numpy.call_method1("asarray", (obj,)).or_invalid(|| {
        invalid(
            field,
            &format!(
                "must be a number or a regular array of numbers, got {}",
                type_name(obj)
            ),
        )
    })?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    match kind.as_str() {
        "i" | "u" | "f" => {}
        "b" => return Err(refuse("booleans")),
        "c" => return Err(refuse("complex numbers")),
        "U" | "S" => return Err(refuse("strings")),
        _ => return Err(refuse(&type_name(obj))),
    }
    let converted = array.call_method1("astype", ("float64",))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".to_owned())
}

/// One real number.
pub(crate) fn real(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<f64> {
    // A Python int beyond numpy's 64-bit integers (2**64) is still a real number: numpy
    // would make it an object array.
    if obj.is_instance_of::<PyInt>() && !obj.is_instance_of::<PyBool>() {
        if let Ok(v) = obj.extract::<f64>() {
            return Ok(v);
        }
    }
    let a = real_array(obj, field)?;
    if a.ndim() != 0 {
        return Err(invalid(
            field,
            &format!(
                "must be a single number, got an array of shape {:?}",
                a.shape()
            ),
        ));
    }
    let v = a
        .readonly()
        .as_array()
        .iter()
        .copied()
        .next()
        .unwrap_or(f64::NAN);
    Ok(v)
}

/// One finite real number.
pub(crate) fn finite_real(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<f64> {
    let v = real(obj, field)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, "is NaN or infinite"))
    }
}

/// A 1-D array of finite numbers.
pub(crate) fn finite_vector(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<f64>> {
    let a = real_array(obj, field)?;
    if a.ndim() != 1 {
        return Err(invalid(
            field,
            &format!("must be 1-D, got shape {:?}", a.shape()),
        ));
    }
    let data: Vec<f64> = a.readonly().as_array().iter().copied().collect();
    if let Some(idx) = data.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            field,
            &format!("is NaN or infinite at index {idx}"),
        ));
    }
    Ok(data)
}

/// A 2-D array of finite numbers as a row-major `Vec` with `(rows, cols)`; `cols`, when
/// given, is the required number of columns.
pub(crate) fn finite_matrix(
    obj: &Bound<'_, PyAny>,
    field: &str,
    cols: Option<usize>,
) -> PyResult<(Vec<f64>, usize, usize)> {
    let a = real_array(obj, field)?;
    let shape = a.shape().to_vec();
    let [r, c] = shape[..] else {
        let want = cols.map_or_else(|| "(n, d)".to_owned(), |c| format!("(n, {c})"));
        return Err(invalid(
            field,
            &format!("must have shape {want}, got {shape:?}"),
        ));
    };
    if let Some(want) = cols {
        if c != want {
            return Err(invalid(
                field,
                &format!("must have shape (n, {want}), got ({r}, {c})"),
            ));
        }
    }
    let data: Vec<f64> = a.readonly().as_array().iter().copied().collect();
    if let Some(idx) = data.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            field,
            &format!(
                "is NaN or infinite at row {}, column {}",
                idx / c.max(1),
                idx % c.max(1)
            ),
        ));
    }
    Ok((data, r, c))
}

/// A length-`N` vector of finite numbers.
pub(crate) fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<[f64; N]> {
    let a = real_array(obj, field)?;
    if a.ndim() != 1 || a.len() != N {
        return Err(invalid(
            field,
            &format!("must be {N} numbers, got shape {:?}", a.shape()),
        ));
    }
    let values: Vec<f64> = a.readonly().as_array().iter().copied().collect();
    if let Some(idx) = values.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            field,
            &format!("is NaN or infinite at index {idx}"),
        ));
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&values);
    Ok(out)
}

/// A whole number in `lo..=hi` (Python or numpy int; no bool, no float).
pub(crate) fn integer(obj: &Bound<'_, PyAny>, field: &str, lo: i64, hi: i64) -> PyResult<i64> {
    let range = || invalid(field, &format!("must be a whole number within {lo}..{hi}"));
    if obj.is_instance_of::<PyBool>() {
        return Err(invalid(field, "must be a whole number, not a boolean"));
    }
    let whole = if obj.is_instance_of::<PyInt>() {
        true
    } else {
        let array = obj.py().import("numpy")?.call_method1("asarray", (obj,));
        match array.input_ok()? {
            Some(a) => {
                let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
                let ndim: usize = a.getattr("ndim")?.extract()?;
                ndim == 0 && (kind == "i" || kind == "u")
            }
            None => false,
        }
    };
    if !whole {
        return Err(invalid(
            field,
            &format!("must be a whole number, got {}", type_name(obj)),
        ));
    }
    let v: i64 = obj.extract().map_err(|_| range())?;
    if v < lo || v > hi {
        return Err(range());
    }
    Ok(v)
}

/// A 2-D array of real numbers (not yet checked finite), read-only.
pub(crate) fn real_array2<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let a = real_array(obj, field)?;
    if a.ndim() != 2 {
        return Err(invalid(
            field,
            &format!("must be 2-D, got shape {:?}", a.shape()),
        ));
    }
    Ok(a.into_any().cast_into::<PyArray2<f64>>()?.readonly())
}

/// A 1-D array of real numbers (not yet checked finite), read-only.
pub(crate) fn real_array1<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
) -> PyResult<PyReadonlyArray1<'py, f64>> {
    let a = real_array(obj, field)?;
    if a.ndim() != 1 {
        return Err(invalid(
            field,
            &format!("must be 1-D, got shape {:?}", a.shape()),
        ));
    }
    Ok(a.into_any().cast_into::<PyArray1<f64>>()?.readonly())
}

/// Stack of the threads that build, clone and fly the bindings' large models: a core GP of
/// 256 points is about 0.6 MB and an estimator of three about 1.8 MB, and Rust moves them
/// by value while building them, more than a Python thread's stack holds. Only the pages
/// touched are committed.
const BIG_STACK: usize = 256 << 20;

/// Run `f` on a scoped thread with a [`BIG_STACK`] stack and return its result.
pub(crate) fn big_stack<R: Send>(f: impl FnOnce() -> R + Send) -> PyResult<R> {
    std::thread::scope(|scope| {
        let handle = std::thread::Builder::new()
            .name("uamgpr-core".to_owned())
            .stack_size(BIG_STACK)
            .spawn_scoped(scope, f)
            .map_err(|e| {
                pyo3::exceptions::PyRuntimeError::new_err(format!(
                    "could not start the core's worker thread: {e}"
                ))
            })?;
        handle.join().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "internal error: the core's worker thread panicked",
            )
        })
    })
}

/// Two numpy arrays returned together.
pub(crate) type ArrayPair<'py, A> = (Bound<'py, A>, Bound<'py, A>);

/// Three real numbers, not checked finite (the core's validation checks them and names
/// the component).
pub(crate) fn real3(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vector3<f64>> {
    let a = real_array(obj, field)?;
    if a.ndim() != 1 || a.len() != 3 {
        return Err(invalid(
            field,
            &format!("must be 3 numbers, got shape {:?}", a.shape()),
        ));
    }
    let v: Vec<f64> = a.readonly().as_array().iter().copied().collect();
    Ok(Vector3::new(v[0], v[1], v[2]))
}

pub(crate) fn vec3(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vector3<f64>> {
    Ok(Vector3::from(fixed::<3>(obj, field)?))
}

pub(crate) fn opt_real(obj: Option<&Bound<'_, PyAny>>, field: &str, default: f64) -> PyResult<f64> {
    obj.map_or(Ok(default), |o| real(o, field))
}
