//! Python dicts to TOML text and back, through the `toml` crate: one writer and one reader
//! for the scene files Python saves and loads.

use crate::errors::bad_argument;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::{Table, Value};

/// The TOML value of a Python bool, int, float, str, list, tuple or dict; `key` names it in
/// errors (`volume[0].clip[1]`).
fn to_value(key: &str, obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    let py = obj.py();
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        let v: i64 = obj
            .extract()
            .map_err(|_| bad_argument(py, key, "integer out of range"))?;
        return Ok(Value::Integer(v));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract()?));
    }
    if obj.is_instance_of::<PyDict>() {
        return Ok(Value::Table(to_table(key, obj.cast::<PyDict>()?)?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items = obj
            .try_iter()?
            .enumerate()
            .map(|(i, item)| to_value(&format!("{key}[{i}]"), &item?))
            .collect::<PyResult<_>>()?;
        return Ok(Value::Array(items));
    }
    // numpy scalars and arrays: plain Python numbers and lists by their own methods.
    if let Ok(list) = obj.call_method0("tolist") {
        return to_value(key, &list);
    }
    Err(bad_argument(
        py,
        key,
        format!(
            "a {} cannot be written to a scene file",
            obj.get_type().name()?
        ),
    ))
}

fn to_table(key: &str, dict: &Bound<'_, PyDict>) -> PyResult<Table> {
    let mut table = Table::new();
    for (k, v) in dict.iter() {
        let k: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        let path = if key.is_empty() {
            k.clone()
        } else {
            format!("{key}.{k}")
        };
        table.insert(k, to_value(&path, &v)?);
    }
    Ok(table)
}

/// A dict as TOML text; `None` values are left out.
#[pyfunction]
pub fn dumps_toml(dict: &Bound<'_, PyDict>) -> PyResult<String> {
    let table = to_table("", dict)?;
    toml::to_string(&table).map_err(|e| bad_argument(dict.py(), "scene", e))
}

fn to_python<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => PyFloat::new(py, *f).into_any(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_python(py, item)?)?;
            }
            list.into_any()
        }
        Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, v) in t {
                dict.set_item(k, to_python(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// TOML text as a dict; `path` names the text in errors.
#[pyfunction]
pub fn loads_toml<'py>(py: Python<'py>, text: &str, path: &str) -> PyResult<Bound<'py, PyAny>> {
    let table: Table = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| {
            text[..s.start.min(text.len())].matches('\n').count() + 1
        });
        crate::errors::to_py(
            py,
            volray::Error::Parse {
                path: path.into(),
                line,
                message: e.message().trim().to_string(),
            },
        )
    })?;
    to_python(py, &Value::Table(table))
}
