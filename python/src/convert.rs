//! Python values to JSON and TOML documents (read then by the crates' own
//! checked readers, whose messages name the field), and JSON values back to
//! Python objects.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};

/// A Python value as a tree the readers take: `None`, bools, ints,
/// floats, strings, mappings with string keys, and sequences (lists,
/// tuples, numpy arrays and scalars through their `tolist()`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Tree {
    /// `None`.
    Null,
    /// A bool.
    Bool(bool),
    /// An int.
    Int(i64),
    /// A float.
    Float(f64),
    /// A string.
    Text(String),
    /// A list.
    List(Vec<Tree>),
    /// A mapping, in its order.
    Table(Vec<(String, Tree)>),
}

/// Most nesting levels a value may have (the readers need four).
const MAX_DEPTH: usize = 64;

impl Tree {
    /// Reads a Python value; `path` names it in a `TypeError`.
    pub(crate) fn from_py(value: &Bound<'_, PyAny>, path: &str) -> PyResult<Tree> {
        Tree::read(value, path, 0)
    }

    fn read(value: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<Tree> {
        if depth > MAX_DEPTH {
            return Err(PyTypeError::new_err(format!(
                "{path}: nested more than {MAX_DEPTH} levels deep"
            )));
        }
        if value.is_none() {
            return Ok(Tree::Null);
        }
        if value.is_instance_of::<PyBool>() {
            return Ok(Tree::Bool(value.extract()?));
        }
        if value.is_instance_of::<PyInt>() {
            return match value.extract::<i64>() {
                Ok(number) => Ok(Tree::Int(number)),
                Err(_) => Ok(Tree::Float(value.extract()?)),
            };
        }
        if value.is_instance_of::<PyFloat>() {
            return Ok(Tree::Float(value.extract()?));
        }
        if value.is_instance_of::<PyString>() {
            return Ok(Tree::Text(value.extract()?));
        }
        if let Ok(mapping) = value.cast::<PyDict>() {
            let mut entries = Vec::with_capacity(mapping.len());
            for (key, item) in mapping.iter() {
                let Ok(key) = key.extract::<String>() else {
                    return Err(PyTypeError::new_err(format!(
                        "{path}: the key {} is not a string",
                        key.repr()?
                    )));
                };
                let inner = format!("{path}.{key}");
                entries.push((key, Tree::read(&item, &inner, depth + 1)?));
            }
            return Ok(Tree::Table(entries));
        }
        // numpy arrays and scalars become lists and Python numbers.
        if value.hasattr("tolist")? && !value.is_instance_of::<PyList>() {
            let plain = value.call_method0("tolist")?;
            return Tree::read(&plain, path, depth + 1);
        }
        if let Ok(items) = value.try_iter() {
            let mut list = Vec::new();
            for (index, item) in items.enumerate() {
                list.push(Tree::read(&item?, &format!("{path}[{index}]"), depth + 1)?);
            }
            return Ok(Tree::List(list));
        }
        Err(PyTypeError::new_err(format!(
            "{path}: expected a number, a string, a bool, a list or a dict, not {}",
            value.get_type().name()?
        )))
    }

    /// As JSON. A float that JSON cannot hold (NaN, infinite) is a
    /// `TypeError` naming it.
    pub(crate) fn to_json(&self, path: &str) -> PyResult<serde_json::Value> {
        use serde_json::Value;
        Ok(match self {
            Tree::Null => Value::Null,
            Tree::Bool(value) => Value::Bool(*value),
            Tree::Int(value) => Value::from(*value),
            Tree::Float(value) => match serde_json::Number::from_f64(*value) {
                Some(number) => Value::Number(number),
                None => {
                    return Err(PyTypeError::new_err(format!(
                        "{path} = {value}: expected a finite number"
                    )))
                }
            },
            Tree::Text(value) => Value::String(value.clone()),
            Tree::List(items) => Value::Array(
                items
                    .iter()
                    .enumerate()
                    .map(|(index, item)| item.to_json(&format!("{path}[{index}]")))
                    .collect::<PyResult<_>>()?,
            ),
            Tree::Table(entries) => Value::Object(
                entries
                    .iter()
                    .map(|(key, item)| Ok((key.clone(), item.to_json(&format!("{path}.{key}"))?)))
                    .collect::<PyResult<_>>()?,
            ),
        })
    }

    /// As TOML. `None` has no TOML form: a `TypeError` naming it.
    pub(crate) fn to_toml(&self, path: &str) -> PyResult<toml::Value> {
        use toml::Value;
        Ok(match self {
            Tree::Null => {
                return Err(PyTypeError::new_err(format!(
                    "{path} = None: TOML has no null (leave the key out)"
                )))
            }
            Tree::Bool(value) => Value::Boolean(*value),
            Tree::Int(value) => Value::Integer(*value),
            Tree::Float(value) => Value::Float(*value),
            Tree::Text(value) => Value::String(value.clone()),
            Tree::List(items) => Value::Array(
                items
                    .iter()
                    .enumerate()
                    .map(|(index, item)| item.to_toml(&format!("{path}[{index}]")))
                    .collect::<PyResult<_>>()?,
            ),
            Tree::Table(entries) => Value::Table(
                entries
                    .iter()
                    .map(|(key, item)| Ok((key.clone(), item.to_toml(&format!("{path}.{key}"))?)))
                    .collect::<PyResult<_>>()?,
            ),
        })
    }
}

/// A JSON value as Python objects (`null` as `None`, objects as dicts).
pub(crate) fn json_to_py<'py>(
    py: Python<'py>,
    value: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(flag) => PyBool::new(py, *flag).to_owned().into_any(),
        Value::Number(number) => match number.as_i64() {
            Some(integer) => integer.into_pyobject(py)?.into_any(),
            None => number
                .as_f64()
                .unwrap_or(f64::NAN)
                .into_pyobject(py)?
                .into_any(),
        },
        Value::String(text) => PyString::new(py, text).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(entries) => {
            let dict = PyDict::new(py);
            for (key, item) in entries {
                dict.set_item(key, json_to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A serializable value as Python objects, through its JSON form (floats
/// that JSON cannot hold, NaN and infinities, become `None`).
pub(crate) fn to_py<'py>(
    py: Python<'py>,
    value: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value)
        .map_err(|error| pyo3::exceptions::PyRuntimeError::new_err(error.to_string()))?;
    json_to_py(py, &json)
}
