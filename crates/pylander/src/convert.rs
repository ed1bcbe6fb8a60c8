//! Conversions between Rust values and Python objects: JSON values, checked integer arguments,
//! vectorised float functions and the tables of `lander_sim::table` as dicts of numpy columns.

use numpy::ndarray::ArrayD;
use numpy::{IntoPyArray, PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArray};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList};

use lander_sim::table::{Cell, Column, Kind};

use crate::errors::{Error, PyLResult};

/// Any serialisable value as the Python objects ``json.loads`` gives for its JSON text: dicts
/// keep the fields in declaration order (as ``to_json``, ``to_toml`` and the CLI's files), which
/// a `serde_json::Value` (sorted maps) would lose. Non-finite floats become ``None``, as in JSON.
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("serialisation failed: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// The allowed values of an integer argument: `min..=max`, and what the bound is (for the
/// error message; empty when it is just the integer type's range).
#[derive(Debug, Clone, Copy)]
pub struct IntRange {
    /// Smallest allowed value.
    pub min: u64,
    /// Largest allowed value.
    pub max: u64,
    /// What the upper bound is, e.g. ``"lander_sim::MAX_RUNS"``; empty for none.
    pub note: &'static str,
}

impl IntRange {
    /// Any non-negative integer that fits a `u64` (seeds, run indices).
    pub const U64: IntRange = IntRange { min: 0, max: u64::MAX, note: "" };

    /// `min..=max`, without a note.
    pub const fn new(min: u64, max: u64) -> Self {
        IntRange { min, max, note: "" }
    }
}

/// An integer as text for an error message, without converting a huge int to a decimal string
/// (which Python refuses beyond 4300 digits).
fn int_text(obj: &Bound<'_, PyAny>) -> String {
    if let Ok(v) = obj.extract::<i128>() {
        return v.to_string();
    }
    let bits = obj.call_method0("bit_length").and_then(|b| b.extract::<u64>()).unwrap_or(0);
    let negative = obj.lt(0).unwrap_or(false);
    format!("{} integer of {bits} bits", if negative { "a negative" } else { "an" })
}

/// An integer argument in `range`: a non-int (or a bool) is a `TypeError`, any int out of the
/// range (negative, >= 2^64, or above the bound) a `ValueError` naming the argument and the
/// bound (never an `OverflowError`).
pub fn arg_u64(obj: &Bound<'_, PyAny>, name: &str, range: IntRange) -> PyLResult<u64> {
    if obj.is_instance_of::<PyBool>() || !(obj.is_instance_of::<PyInt>() || obj.hasattr("__index__")?) {
        return Err(Error::Type(format!("argument `{name}` must be an int, not {}", type_name(obj))));
    }
    match obj.extract::<u64>() {
        Ok(v) if (range.min..=range.max).contains(&v) => Ok(v),
        _ => {
            let note = if range.note.is_empty() { String::new() } else { format!(" ({})", range.note) };
            Err(Error::argument(
                name,
                format!(
                    "{} is out of range: must be an integer in [{}, {}]{note}",
                    int_text(obj),
                    range.min,
                    range.max
                ),
            ))
        }
    }
}

/// An optional integer argument ([`arg_u64`]); absent or `None` gives `default`.
pub fn opt_u64(obj: Option<&Bound<'_, PyAny>>, name: &str, default: u64, range: IntRange) -> PyLResult<u64> {
    obj.filter(|o| !o.is_none()).map_or(Ok(default), |o| arg_u64(o, name, range))
}

/// Values a configuration field can hold.
pub trait FieldValue: Sized {
    /// Python type name for error messages.
    const TYPE: &'static str;
    /// Extracts a value, or `None` if the object has the wrong type.
    fn extract_value(obj: &Bound<'_, PyAny>) -> Option<Self>;
}

impl FieldValue for f64 {
    const TYPE: &'static str = "float";
    fn extract_value(obj: &Bound<'_, PyAny>) -> Option<Self> {
        if obj.is_instance_of::<PyBool>() {
            return None;
        }
        if obj.is_instance_of::<PyFloat>()
            || obj.is_instance_of::<PyInt>()
            || obj.hasattr("__float__").unwrap_or(false)
        {
            obj.extract::<f64>().ok()
        } else {
            None
        }
    }
}

impl FieldValue for u32 {
    const TYPE: &'static str = "int";
    fn extract_value(obj: &Bound<'_, PyAny>) -> Option<Self> {
        if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyFloat>() {
            return None;
        }
        obj.extract::<u32>().ok()
    }
}

impl FieldValue for bool {
    const TYPE: &'static str = "bool";
    fn extract_value(obj: &Bound<'_, PyAny>) -> Option<Self> {
        if obj.is_instance_of::<PyBool>() { obj.extract::<bool>().ok() } else { None }
    }
}

/// A configuration field's value; a wrong type is a `TypeError` naming the field (an int out
/// of range, of the field's int type or of a float, is a `ValueError`).
pub fn extract_field<T: FieldValue>(obj: &Bound<'_, PyAny>, field: &str) -> PyLResult<T> {
    if let Some(v) = T::extract_value(obj) {
        return Ok(v);
    }
    if obj.is_instance_of::<PyInt>() && !obj.is_instance_of::<PyBool>() {
        match T::TYPE {
            "int" => {
                return Err(Error::argument(
                    field,
                    format!("{obj} is out of range for an unsigned 32-bit int"),
                ));
            }
            "float" => {
                return Err(Error::argument(field, "an integer beyond the range of a float (|x| < 1.8e308)"));
            }
            _ => {}
        }
    }
    Err(Error::Type(format!("`{field}` must be a {}, not {}", T::TYPE, type_name(obj))))
}

/// Applies `f` elementwise: a Python scalar gives a float, anything array-like (numpy array,
/// list, tuple) gives a float64 numpy array of the same shape.
pub fn map_float<'py, const N: usize>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    f: impl Fn(f64) -> [f64; N],
) -> PyLResult<[Bound<'py, PyAny>; N]> {
    let is_array = t.is_instance_of::<PyUntypedArray>();
    if !is_array && let Ok(x) = t.extract::<f64>() {
        let out = f(x);
        let mut res = Vec::with_capacity(N);
        for v in out {
            res.push(v.into_bound_py_any(py)?);
        }
        return Ok(res.try_into().map_err(|_| ()).expect("N values"));
    }
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (t, "float64"))
        .map_err(|e| Error::Type(format!("t must be a float or an array of floats: {e}")))?;
    let arr = arr.cast::<PyArrayDyn<f64>>().map_err(PyErr::from)?;
    let view = arr.readonly();
    let input = view.as_array();
    let mut outs: Vec<ArrayD<f64>> = (0..N).map(|_| ArrayD::zeros(input.raw_dim())).collect();
    for (idx, &x) in input.indexed_iter() {
        let vals = f(x);
        for (o, v) in outs.iter_mut().zip(vals) {
            o[&idx] = v;
        }
    }
    let res: Vec<Bound<'py, PyAny>> = outs.into_iter().map(|o| o.into_pyarray(py).into_any()).collect();
    Ok(res.try_into().map_err(|_| ()).expect("N arrays"))
}

/// The table `rows` as a dict of 1-D numpy columns in `columns` order: Float -> float64 (NaN for
/// missing), Int -> int64, Bool -> bool, Text -> numpy str array.
pub fn columns_to_dict<'py, R>(
    py: Python<'py>,
    columns: &[Column<R>],
    rows: &[R],
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    let np = py.import("numpy")?;
    for c in columns {
        let value: Bound<'py, PyAny> = match c.kind {
            Kind::Float => {
                let v: Vec<f64> = rows
                    .iter()
                    .map(|r| match (c.get)(r) {
                        Cell::Float(x) => x.unwrap_or(f64::NAN),
                        _ => f64::NAN,
                    })
                    .collect();
                PyArray1::from_vec(py, v).into_any()
            }
            Kind::Int => {
                let v: Vec<i64> = rows
                    .iter()
                    .map(|r| match (c.get)(r) {
                        Cell::Int(i) => i,
                        _ => 0,
                    })
                    .collect();
                PyArray1::from_vec(py, v).into_any()
            }
            Kind::Bool => {
                let v: Vec<bool> = rows
                    .iter()
                    .map(|r| match (c.get)(r) {
                        Cell::Bool(b) => b,
                        _ => false,
                    })
                    .collect();
                PyArray1::from_vec(py, v).into_any()
            }
            Kind::Text => {
                let v: Vec<String> = rows
                    .iter()
                    .map(|r| match (c.get)(r) {
                        Cell::Text(s) => s,
                        _ => String::new(),
                    })
                    .collect();
                let list = PyList::new(py, v)?;
                let kwargs = PyDict::new(py);
                kwargs.set_item("dtype", "str")?;
                np.call_method("array", (list,), Some(&kwargs))?
            }
        };
        dict.set_item(c.name, value)?;
    }
    Ok(dict)
}

/// A table as a pandas DataFrame: the columns of [`columns_to_dict`], but for text columns,
/// which are null where the table has no text (a run with no failure), as runs.csv's empty
/// cell and runs.parquet's null.
pub fn columns_to_frame<'py, R>(
    py: Python<'py>,
    columns: &[Column<R>],
    rows: &[R],
) -> PyResult<Bound<'py, PyAny>> {
    let dict = columns_to_dict(py, columns, rows)?;
    for c in columns.iter().filter(|c| c.kind == Kind::Text) {
        let v: Vec<Option<String>> = rows
            .iter()
            .map(|r| match (c.get)(r) {
                Cell::Text(s) if !s.is_empty() => Some(s),
                _ => None,
            })
            .collect();
        // A list, for pandas to make its own text column of it (object with None in pandas 2,
        // `str` with NaN in pandas 3), as it does reading runs.parquet.
        dict.set_item(c.name, PyList::new(py, v)?)?;
    }
    py.import("pandas")?.getattr("DataFrame")?.call1((dict,))
}

/// The kind of each column of a table: name -> ``"float"``, ``"int"``, ``"bool"`` or ``"text"``
/// (what a reader of runs.csv must parse each column as: a float column of whole numbers is
/// still float, an empty text cell is null).
pub fn column_kinds<R>(columns: &[Column<R>]) -> std::collections::BTreeMap<&'static str, &'static str> {
    columns
        .iter()
        .map(|c| {
            let kind = match c.kind {
                Kind::Float => "float",
                Kind::Int => "int",
                Kind::Bool => "bool",
                Kind::Text => "text",
            };
            (c.name, kind)
        })
        .collect()
}

/// Column names of a table.
pub fn column_names<R>(columns: &[Column<R>]) -> Vec<&'static str> {
    columns.iter().map(|c| c.name).collect()
}
