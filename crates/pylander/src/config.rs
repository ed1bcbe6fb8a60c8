//! `pylander.Config`: the simulator configuration (lander_sim::Config) with one attribute per
//! section (`cfg.vehicle`, `cfg.phase_a.flat`), each field readable and settable; every change is
//! validated at once and an invalid value raises `ValueError` naming the field.
//!
//! Nothing here names a section or a field: everything goes through the serde representation of
//! lander_sim::Config (its JSON form), so a field added to a Rust parameter struct is a field of
//! the Python class with no change to this crate.
//!
//! - Reading `cfg.<section>.<field>` serialises the configuration and takes the value at that
//!   path; setting it edits the JSON value (type-checked against the current one: a float field
//!   takes an int or float, an int field an int, a bool field a bool), deserialises it back and
//!   validates the result, keeping it only when valid.
//! - The section classes (`MoonSection`, `PhaseAFlatSection`, ...) are made when the module is
//!   imported, from the sections of `lander_sim::Config::default()`: one subclass of [`Section`]
//!   per JSON object, named by [`class_name`], with a property per field. Their docstrings are
//!   those that scripts/gen_stubs.py wrote into the type stubs from the Rust doc comments
//!   ([`StubDocs`]); the stubs' classes are written by the same rule, and tests/test_stubs.py
//!   checks that both agree.

use std::collections::HashMap;
use std::path::PathBuf;

use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyCFunction, PyDict, PyFloat, PyInt, PyString, PyTuple, PyType};
use serde::Deserialize;
use serde_json::Value;

use crate::convert::{extract_field, to_py};
use crate::errors::{Error, PyLResult};

/// The whole configuration of a simulation or campaign (every parameter of docs/model.md).
///
/// ``Config()`` and ``Config.default()`` give this project's configuration, ``Config.paper_rules()``
/// the paper's literal rules (this project's four departures switched off). Sections are
/// attributes (``cfg.vehicle``, ``cfg.phase_a``, ``cfg.phase_a.flat``, ...) whose fields can be
/// read and set; every change is validated immediately and an invalid value raises
/// ``ValueError`` naming the field (e.g. ``vehicle.mass``), leaving the configuration unchanged.
/// Use :meth:`update` to change several interdependent fields at once. Angles are in degrees
/// here (fields ending in ``_deg`` or ``_deg_s``), everything else in SI units.
#[pyclass(module = "pylander._pylander", name = "Config", eq)]
#[derive(Clone, PartialEq)]
pub struct Config {
    pub(crate) inner: lander_sim::Config,
}

fn json_of(cfg: &lander_sim::Config) -> Value {
    serde_json::to_value(cfg).expect("a Config always serialises to JSON")
}

fn lookup<'a>(root: &'a Value, path: &[String]) -> Option<&'a Value> {
    path.iter().try_fold(root, |v, key| v.get(key))
}

/// A serde error on the field `name`: `TypeError` for a value of the wrong type, `ValueError`
/// otherwise (out of range, unknown variant, ...).
fn serde_error(name: &str, e: serde_json::Error) -> Error {
    let msg = e.to_string();
    if msg.starts_with("invalid type") {
        Error::Type(format!("`{name}`: {msg}"))
    } else {
        Error::argument(name, msg)
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()
}

/// The JSON value of a Python value for a field whose current value is `current`, with the type
/// checks of [`extract_field`]: floats take ints too (never bools) and must be finite (a JSON
/// number is: every float parameter is bound to be finite), ints take ints only, bools bools only.
/// A float field's value: finite (a NaN or an infinity is the configuration error naming it).
fn finite_number(value: &Bound<'_, PyAny>, name: &str) -> PyLResult<Value> {
    let v: f64 = extract_field(value, name)?;
    if !v.is_finite() {
        return Err(lander_sim::ConfigError::Invalid(vec![format!("{name} = {v}: must be finite")]).into());
    }
    Ok(Value::from(v))
}

fn json_value(current: &Value, value: &Bound<'_, PyAny>, name: &str) -> PyLResult<Value> {
    // None: JSON null, which serde accepts for an optional field only (`target.site_downrange_km`).
    if value.is_none() {
        return match current {
            Value::Object(_) => Err(Error::Type(format!(
                "`{name}` is a section: set its fields, or give a dict to from_dict/update"
            ))),
            _ => Ok(Value::Null),
        };
    }
    Ok(match current {
        Value::Bool(_) => Value::Bool(extract_field::<bool>(value, name)?),
        Value::Number(n) if n.is_f64() => finite_number(value, name)?,
        Value::Number(_) => {
            // An int, or what `operator.index` makes one of (a numpy integer scalar; not an
            // array, whose `__index__` raises).
            let index = value.py().import("operator")?.call_method1("index", (value,));
            let index = match index {
                Ok(i) if !value.is_instance_of::<PyBool>() => i,
                _ => return Err(Error::Type(format!("`{name}` must be an int, not {}", type_name(value)))),
            };
            if let Ok(u) = index.extract::<u64>() {
                Value::from(u)
            } else if let Ok(i) = index.extract::<i64>() {
                Value::from(i)
            } else {
                return Err(Error::argument(name, "an integer beyond 64 bits is out of range"));
            }
        }
        Value::String(_) => {
            let s = value
                .cast::<PyString>()
                .map_err(|_| Error::Type(format!("`{name}` must be a str, not {}", type_name(value))))?;
            Value::String(s.to_str()?.to_owned())
        }
        Value::Object(_) => {
            return Err(Error::Type(format!(
                "`{name}` is a section: set its fields, or give a dict to from_dict/update"
            )));
        }
        // An optional number that is unset (`target.site_downrange_km`): a number is checked as
        // the field's own value.
        Value::Null
            if value.is_instance_of::<PyFloat>()
                || value.is_instance_of::<PyInt>() && !value.is_instance_of::<PyBool>() =>
        {
            finite_number(value, name)?
        }
        // Anything else (no field has such a type): whatever JSON the value has, checked by serde.
        Value::Null | Value::Array(_) => {
            let text: String = value.py().import("json")?.call_method1("dumps", (value,))?.extract()?;
            serde_json::from_str(&text).map_err(|e| Error::Type(format!("`{name}`: {e}")))?
        }
    })
}

/// The keys of the section at `path` (`[]`: the sections) in declaration order, for messages
/// (a `serde_json::Value` sorts them).
fn keys_in_order(py: Python<'_>, path: &[String]) -> String {
    let keys = || -> PyResult<Vec<String>> {
        let mut d = to_py(py, &lander_sim::Config::default())?;
        for key in path {
            d = d.get_item(key)?;
        }
        d.cast::<PyDict>()?.keys().extract()
    };
    keys().map(|k| k.join(", ")).unwrap_or_default()
}

/// Sets the field at `path` of `root`, the JSON form of a Config, from a Python value, and
/// checks that the result still deserialises (type and range, not validated). An unknown
/// section or field is a `ValueError` naming it.
fn set_json(root: &mut Value, path: &[String], value: &Bound<'_, PyAny>) -> PyLResult<()> {
    let name = path.join(".");
    let (key, sections) = path.split_last().expect("a field path is not empty");
    let Some(table) = lookup(root, sections).and_then(Value::as_object) else {
        return Err(Error::argument(sections.join("."), "unknown configuration section"));
    };
    let Some(current) = table.get(key) else {
        let known = keys_in_order(value.py(), sections);
        return Err(Error::argument(
            name,
            format!("unknown configuration key; section `{}` has {known}", sections.join(".")),
        ));
    };
    let new = json_value(current, value, &name)?;
    let table = sections
        .iter()
        .try_fold(&mut *root, |v, k| v.get_mut(k))
        .and_then(Value::as_object_mut)
        .expect("looked up above");
    table.insert(key.clone(), new);
    lander_sim::Config::deserialize(&*root).map_err(|e| serde_error(&name, e))?;
    Ok(())
}

/// Merges a nested dict `{section: {field: value, subsection: {...}}}` into `root` (the JSON
/// form of a Config); keys of earlier versions name their new key
/// (lander_sim::config::check_renamed_keys).
fn merge_dict(root: &mut Value, d: &Bound<'_, PyAny>) -> PyLResult<()> {
    let d = d
        .cast::<PyDict>()
        .map_err(|_| Error::Type("a configuration dict must map section names to dicts".into()))?;
    lander_sim::config::check_renamed_keys(|section, key| {
        d.get_item(section)
            .ok()
            .flatten()
            .and_then(|s| s.cast_into::<PyDict>().ok())
            .is_some_and(|s| s.contains(key).unwrap_or(false))
    })?;
    merge_into(root, &mut Vec::new(), d)
}

fn merge_into(root: &mut Value, path: &mut Vec<String>, d: &Bound<'_, PyDict>) -> PyLResult<()> {
    for (key, value) in d.iter() {
        let key: String = key.extract().map_err(|_| {
            let within =
                if path.is_empty() { String::new() } else { format!(" of section `{}`", path.join(".")) };
            Error::Type(format!("configuration keys{within} must be str, not {key}"))
        })?;
        path.push(key);
        let current = lookup(root, path);
        let is_section = matches!(current, Some(Value::Object(_)));
        if path.len() == 1 && current.is_none() {
            let sections = keys_in_order(d.py(), &[]);
            return Err(Error::argument(
                &path[0],
                format!("unknown configuration section; expected one of {sections}"),
            ));
        }
        if is_section {
            let sub = value.cast::<PyDict>().map_err(|_| {
                Error::Type(format!("configuration section `{}` must be a dict", path.join(".")))
            })?;
            merge_into(root, path, sub)?;
        } else {
            set_json(root, path, &value)?;
        }
        path.pop();
    }
    Ok(())
}

/// `section.field=value` for every leaf of `ours` that differs from `base`.
fn diffs(base: &Value, ours: &Value, path: &mut Vec<String>, out: &mut Vec<String>) {
    match ours {
        Value::Object(fields) => {
            for (k, v) in fields {
                path.push(k.clone());
                diffs(base.get(k).unwrap_or(&Value::Null), v, path, out);
                path.pop();
            }
        }
        _ if base != ours => out.push(format!("{}={ours}", path.join("."))),
        _ => {}
    }
}

impl Config {
    /// A configuration from a dict (partial: the rest from the defaults), validated.
    pub fn from_py_dict(d: &Bound<'_, PyAny>) -> PyLResult<Self> {
        let mut root = json_of(&lander_sim::Config::default());
        merge_dict(&mut root, d)?;
        Self::from_value(root)
    }

    fn from_value(root: Value) -> PyLResult<Self> {
        let inner = lander_sim::Config::deserialize(&root)
            .map_err(|e| lander_sim::ConfigError::Parse(e.to_string()))?;
        inner.validate()?;
        Ok(Config { inner })
    }

    /// The one reading of a `config` argument: a `Config`, a (partial) dict, the JSON text of
    /// `Config.to_json` (a str starting with `{`: how distributed campaigns ship it to their
    /// workers), a path to a TOML file, or `None` (the defaults); validated.
    pub fn resolve(obj: Option<&Bound<'_, PyAny>>) -> PyLResult<lander_sim::Config> {
        let Some(obj) = obj.filter(|o| !o.is_none()) else {
            return Ok(lander_sim::Config::default());
        };
        if let Ok(c) = obj.cast::<Config>() {
            return Ok(c.borrow().inner.clone());
        }
        if obj.is_instance_of::<PyDict>() {
            return Ok(Self::from_py_dict(obj)?.inner);
        }
        if let Ok(text) = obj.cast::<PyString>()
            && text.to_str()?.trim_start().starts_with('{')
        {
            let cfg: lander_sim::Config = serde_json::from_str(text.to_str()?)
                .map_err(|e| lander_sim::ConfigError::Parse(e.to_string()))?;
            cfg.validate()?;
            return Ok(cfg);
        }
        if let Ok(path) = obj.extract::<PathBuf>() {
            return Ok(lander_sim::Config::from_toml_file(&path)?);
        }
        Err(Error::Type(format!(
            "config must be a pylander.Config, a dict, its JSON text, a path to a TOML file or None, not {}",
            obj.get_type().name()?
        )))
    }

    fn json(&self) -> String {
        serde_json::to_string(&self.inner).expect("a Config always serialises to JSON")
    }
}

#[pymethods]
impl Config {
    /// This project's configuration (same as :meth:`default`).
    #[new]
    fn new() -> Self {
        Config { inner: lander_sim::Config::default() }
    }

    /// This project's configuration: the paper's scenario (Peregrine-like lander from a
    /// 15 x 100 km orbit, paper Sect. 6) with this project's departures from the paper's rules.
    #[staticmethod]
    #[pyo3(name = "default")]
    fn default_config() -> Self {
        Self::new()
    }

    /// The paper's literal rules on its scenario: this project's four departures (pad lever,
    /// guard band, terminal jet horizon, anti-windup) switched off.
    #[staticmethod]
    fn paper_rules() -> Self {
        Config { inner: lander_sim::Config::paper_rules() }
    }

    /// Loads and validates a TOML file; absent fields take the default values, unknown keys
    /// raise ``ValueError``.
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyLResult<Self> {
        Ok(Config { inner: lander_sim::Config::from_toml_file(&path)? })
    }

    /// Parses and validates a TOML document (partial documents take the rest from the defaults).
    #[staticmethod]
    fn from_toml_string(text: &str) -> PyLResult<Self> {
        Ok(Config { inner: lander_sim::Config::from_toml_str(text)? })
    }

    /// A validated configuration from a nested dict ``{section: {field: value}}`` (a nested
    /// section as a nested dict: ``{"phase_a": {"flat": {"tolerance": 1e-9}}}``), as
    /// :meth:`to_dict` gives; absent sections and fields take the default values, unknown or
    /// renamed keys raise ``ValueError``, values of the wrong type ``TypeError``.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyLResult<Self> {
        Self::from_py_dict(d)
    }

    /// Parses the JSON of :meth:`to_json` (validated; absent fields take the default values).
    #[staticmethod]
    fn from_json(text: &str) -> PyLResult<Self> {
        let inner: lander_sim::Config =
            serde_json::from_str(text).map_err(|e| lander_sim::ConfigError::Parse(e.to_string()))?;
        inner.validate()?;
        Ok(Config { inner })
    }

    /// The whole configuration as a nested dict ``{section: {field: value}}``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner)
    }

    /// The whole configuration as a TOML document (readable by :meth:`from_toml` and the CLI's
    /// ``--config``).
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The whole configuration as compact JSON (exact round trip through :meth:`from_json`).
    fn to_json(&self) -> String {
        self.json()
    }

    /// Sets several fields at once from a nested dict (as :meth:`from_dict`), validating the
    /// result as a whole: on error nothing changes.
    fn update(&mut self, d: &Bound<'_, PyAny>) -> PyLResult<()> {
        let mut root = json_of(&self.inner);
        merge_dict(&mut root, d)?;
        *self = Self::from_value(root)?;
        Ok(())
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let ctor = py.get_type::<Config>().getattr("from_json")?;
        Ok((ctor, PyTuple::new(py, [self.json()])?))
    }

    /// Nominal periselenium speed from vis-viva, m/s.
    fn periselenium_speed(&self) -> f64 {
        self.inner.periselenium_speed()
    }

    /// ``Config()``, ``Config.paper_rules()``, or the fields that differ from the defaults as
    /// ``"section.field=value"``.
    fn __repr__(&self) -> String {
        let default = lander_sim::Config::default();
        if self.inner == default {
            return "Config()".into();
        }
        if self.inner == lander_sim::Config::paper_rules() {
            return "Config.paper_rules()".into();
        }
        let mut out = Vec::new();
        diffs(&json_of(&default), &json_of(&self.inner), &mut Vec::new(), &mut out);
        format!("Config(default with {})", out.join(", "))
    }
}

/// A view of one section of a :class:`Config`, the base of the ``...Section`` classes.
///
/// Setting a field changes the configuration it came from, validated at once (``ValueError``
/// naming the field, the configuration unchanged); a value of the wrong type is a ``TypeError``.
/// ``XSection(cfg)`` is the same view as the attribute of ``cfg``.
#[pyclass(frozen, subclass, module = "pylander._pylander", name = "Section")]
pub struct Section {
    parent: Py<Config>,
    /// The section's path in the configuration (`["phase_a", "flat"]`).
    path: Vec<String>,
}

/// The class attribute of a section class holding its path (a tuple of str).
const PATH_ATTR: &str = "_path";

impl Section {
    fn dotted(&self, key: &str) -> String {
        format!("{}.{key}", self.path.join("."))
    }

    fn read<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let root = json_of(&self.parent.borrow(py).inner);
        let value = lookup(&root, &self.path)
            .and_then(|s| s.get(key))
            .ok_or_else(|| PyAttributeError::new_err(format!("no field `{}`", self.dotted(key))))?;
        Ok(match value {
            Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
            Value::Number(n) => match (n.as_u64(), n.as_i64()) {
                (Some(u), _) => u.into_pyobject(py)?.into_any(),
                (None, Some(i)) => i.into_pyobject(py)?.into_any(),
                _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
            },
            Value::String(s) => PyString::new(py, s).into_any(),
            other => to_py(py, other)?,
        })
    }

    fn write(&self, py: Python<'_>, key: &str, value: &Bound<'_, PyAny>) -> PyLResult<()> {
        let mut root = json_of(&self.parent.borrow(py).inner);
        let path: Vec<String> = self.path.iter().cloned().chain([key.to_owned()]).collect();
        set_json(&mut root, &path, value)?;
        let new = Config::from_value(root)?;
        *self.parent.borrow_mut(py) = new;
        Ok(())
    }

    fn repr_of(path: &mut Vec<String>, d: &Bound<'_, PyAny>) -> PyResult<String> {
        let mut fields = Vec::new();
        for (k, v) in d.cast::<PyDict>()?.iter() {
            let k: String = k.extract()?;
            let text = if v.is_instance_of::<PyDict>() {
                path.push(k.clone());
                let nested = Self::repr_of(path, &v)?;
                path.pop();
                nested
            } else {
                v.repr()?.to_string()
            };
            fields.push(format!("{k}={text}"));
        }
        Ok(format!("{}({})", class_name(path), fields.join(", ")))
    }
}

#[pymethods]
impl Section {
    /// The view of section ``cls._path`` of ``config``.
    #[new]
    #[classmethod]
    fn new(cls: &Bound<'_, PyType>, config: Py<Config>) -> PyLResult<Self> {
        let path = match cls.getattr(PATH_ATTR) {
            Ok(p) => p.extract()?,
            Err(_) => {
                return Err(Error::Type(
                    "Section is the base of the section classes: use a configuration's attributes \
                     (cfg.vehicle) or a section class (VehicleSection(cfg))"
                        .into(),
                ));
            }
        };
        Ok(Section { parent: config, path })
    }

    /// This section as a dict ``{field: value}`` (a nested section as a nested dict).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut d = to_py(py, &self.parent.borrow(py).inner)?;
        for key in &self.path {
            d = d.get_item(key)?;
        }
        Ok(d)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Self::repr_of(&mut self.path.clone(), &self.to_dict(py)?)
    }

    /// Only reached for a name that is not a field: `AttributeError`, naming the new key of a
    /// renamed one (lander_sim::config::RENAMED_KEYS).
    fn __getattr__(slf: &Bound<'_, Self>, name: &str) -> PyResult<Py<PyAny>> {
        let cls = slf.get_type().name()?;
        let dotted = slf.get().dotted(name);
        let hint = lander_sim::config::RENAMED_KEYS
            .iter()
            .find(|(old, _)| *old == dotted)
            .map(|(_, new)| format!(" ({dotted} was renamed: use {new})"))
            .unwrap_or_default();
        Err(PyAttributeError::new_err(format!("'{cls}' object has no attribute '{name}'{hint}")))
    }
}

/// The class of the section at `path`: its segments in CamelCase and `Section`
/// (`["phase_a", "flat"]` -> `PhaseAFlatSection`); scripts/gen_stubs.py names the stubs' classes
/// by the same rule.
pub fn class_name(path: &[String]) -> String {
    let mut name: String = path
        .iter()
        .flat_map(|seg| seg.split('_'))
        .map(|p| {
            let mut c = p.chars();
            c.next().map(|f| f.to_uppercase().chain(c).collect::<String>()).unwrap_or_default()
        })
        .collect();
    name.push_str("Section");
    name
}

/// The type stubs, whose generated regions hold the docstrings of the section classes.
const STUB: &str = include_str!("../../../python/pylander/_pylander.pyi");

/// The docstrings of the generated regions of the type stubs, by (class, attribute); attribute
/// `""` is the class's own. The regions are written by scripts/gen_stubs.py in its layout:
/// `class Name(...)`, `name: type` or `def name(...)`, each followed by its docstring (escaped
/// with backslashes); the properties region is in the body of `class Config`.
struct StubDocs(HashMap<(String, String), String>);

impl StubDocs {
    fn parse(text: &str) -> Self {
        let mut docs = HashMap::new();
        let mut lines = text.lines();
        let mut in_region = false;
        let mut class = String::new();
        let mut target: Option<(String, String)> = None;
        while let Some(line) = lines.next() {
            let t = line.trim_start();
            let indent = line.len() - t.len();
            if t.starts_with("# BEGIN GENERATED SECTION") {
                in_region = true;
                class = if indent > 0 { "Config".into() } else { String::new() };
                continue;
            }
            if t.starts_with("# END GENERATED SECTION") {
                in_region = false;
                continue;
            }
            if !in_region {
                continue;
            }
            if let Some(rest) = t.strip_prefix("class ") {
                class = rest.split(['(', ':']).next().unwrap_or_default().to_owned();
                target = Some((class.clone(), String::new()));
            } else if let Some(rest) = t.strip_prefix("def ") {
                target = Some((class.clone(), rest.split('(').next().unwrap_or_default().to_owned()));
            } else if let Some(body) = t.strip_prefix("\"\"\"") {
                let mut raw = body.to_owned();
                while !closes(&raw) {
                    let Some(next) = lines.next() else { break };
                    raw.push('\n');
                    raw.push_str(next.get(indent..).unwrap_or(next.trim_start()));
                }
                if let Some(key) = target.take() {
                    docs.insert(key, unescape(raw.strip_suffix("\"\"\"").unwrap_or(&raw)));
                }
            } else if let Some((name, _)) = t.split_once(": ")
                && !name.is_empty()
                && name.chars().all(|c| c.is_alphanumeric() || c == '_')
            {
                target = Some((class.clone(), name.to_owned()));
            }
        }
        StubDocs(docs)
    }

    fn get(&self, class: &str, attr: &str, fallback: impl FnOnce() -> String) -> String {
        self.0.get(&(class.to_owned(), attr.to_owned())).cloned().unwrap_or_else(fallback)
    }
}

/// Whether a docstring's text so far ends with its closing, unescaped `"""`.
fn closes(raw: &str) -> bool {
    raw.strip_suffix("\"\"\"").is_some_and(|s| !s.ends_with('\\') || s.ends_with("\\\\"))
}

fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            out.extend(chars.next());
        } else {
            out.push(c);
        }
    }
    out
}

fn property<'py>(
    py: Python<'py>,
    fget: Bound<'py, PyCFunction>,
    fset: Option<Bound<'py, PyCFunction>>,
    doc: String,
) -> PyResult<Bound<'py, PyAny>> {
    let builtins = py.import("builtins")?;
    builtins.getattr("property")?.call1((fget, fset, py.None(), doc))
}

/// Sets the property `prop` as attribute `name` of the class `owner` made before (with the name
/// that `type()` would give it, for its error messages).
fn add_property(owner: &Bound<'_, PyType>, name: &str, prop: Bound<'_, PyAny>) -> PyResult<()> {
    owner.setattr(name, &prop)?;
    if prop.hasattr("__set_name__")? {
        prop.call_method1("__set_name__", (owner, name))?;
    }
    Ok(())
}

/// The section class of the section at `path`, whose default value is `fields` (a dict in
/// declaration order); nested sections get their classes too. Each class is added to `m`.
fn make_section_class<'py>(
    m: &Bound<'py, PyModule>,
    docs: &StubDocs,
    path: &[String],
    fields: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyType>> {
    let py = m.py();
    let name = class_name(path);
    let dotted = path.join(".");
    let ns = PyDict::new(py);
    ns.set_item("__doc__", docs.get(&name, "", || format!("The ``{dotted}`` section of a Config.")))?;
    ns.set_item("__module__", "pylander._pylander")?;
    ns.set_item("__slots__", PyTuple::empty(py))?;
    ns.set_item(PATH_ATTR, PyTuple::new(py, path)?)?;
    // The classes of nested sections, created after this one (parents come first in the module).
    let mut nested = Vec::new();
    for (key, value) in fields.iter() {
        let key: String = key.extract()?;
        let doc = docs.get(&name, &key, || format!("``{dotted}.{key}``."));
        if let Ok(sub) = value.cast::<PyDict>() {
            nested.push((key.clone(), sub.clone(), doc));
            continue;
        }
        let k = key.clone();
        let fget = PyCFunction::new_closure(py, None, None, move |args, _| -> PyResult<Py<PyAny>> {
            let slf = args.get_item(0)?;
            Ok(slf.cast::<Section>()?.get().read(args.py(), &k)?.unbind())
        })?;
        let k = key.clone();
        let fset = PyCFunction::new_closure(py, None, None, move |args, _| -> PyResult<()> {
            let slf = args.get_item(0)?;
            Ok(slf.cast::<Section>()?.get().write(args.py(), &k, &args.get_item(1)?)?)
        })?;
        ns.set_item(&key, property(py, fget, Some(fset), doc)?)?;
    }
    let base = py.get_type::<Section>();
    let builtins = py.import("builtins")?;
    let cls = builtins.getattr("type")?.call1((&name, (base,), &ns))?.cast_into::<PyType>()?;
    m.add(name.as_str(), &cls)?;
    for (key, sub, doc) in nested {
        let sub_path: Vec<String> = path.iter().cloned().chain([key.clone()]).collect();
        let sub_cls = make_section_class(m, docs, &sub_path, &sub)?.unbind();
        let fget = PyCFunction::new_closure(py, None, None, move |args, _| -> PyResult<Py<PyAny>> {
            let slf = args.get_item(0)?;
            let parent = slf.cast::<Section>()?.get().parent.clone_ref(args.py());
            Ok(sub_cls.bind(args.py()).call1((parent,))?.unbind())
        })?;
        add_property(&cls, &key, property(py, fget, None, doc)?)?;
    }
    Ok(cls)
}

/// The :class:`Config` of a ``config`` argument as every function reads it (a Config, a partial
/// dict, its JSON text, a TOML path or ``None``): for the Python modules of the package.
#[pyfunction]
fn resolve_config(config: Option<&Bound<'_, PyAny>>) -> PyLResult<Config> {
    Ok(Config { inner: Config::resolve(config)? })
}

/// Registers `Config`, `Section` and one section class per section of lander_sim::Config
/// (properties of `Config`), and `resolve_config`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_function(wrap_pyfunction!(resolve_config, m)?)?;
    m.add_class::<Config>()?;
    m.add_class::<Section>()?;
    let docs = StubDocs::parse(STUB);
    let config = py.get_type::<Config>();
    let tree = to_py(py, &lander_sim::Config::default())?;
    for (key, value) in tree.cast::<PyDict>()?.iter() {
        let key: String = key.extract()?;
        let Ok(fields) = value.cast::<PyDict>() else { continue };
        let cls = make_section_class(m, &docs, std::slice::from_ref(&key), fields)?.unbind();
        let fget = PyCFunction::new_closure(py, None, None, move |args, _| -> PyResult<Py<PyAny>> {
            Ok(cls.bind(args.py()).call1((args.get_item(0)?,))?.unbind())
        })?;
        let doc = docs.get("Config", &key, || format!("The ``{key}`` section."));
        add_property(&config, &key, property(py, fget, None, doc)?)?;
    }
    Ok(())
}
