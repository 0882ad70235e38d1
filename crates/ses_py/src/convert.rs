//! Python values to and from the core's types, with the field names of the scenario file and
//! the results stream, and errors that name the field.

use std::collections::BTreeMap;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Deserialize;
use ses_core::{BindingOptions, Event, EventInput, SesOptions};

use crate::errors::{EventRejected, OptionsError, with_kind};

/// Reads `obj` (dicts, lists, numbers, strings) into `T` through serde, the error naming the
/// field's path (`habituation.b_h: invalid type: string "x", expected f64`).
pub(crate) fn from_python<T: for<'de> Deserialize<'de>>(obj: &Bound<'_, PyAny>) -> Result<T, String> {
    let mut de = pythonize::Depythonizer::from_object(obj);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        if path == "." { e.inner().to_string() } else { format!("{path}: {}", e.inner()) }
    })
}

/// `[ses]` options from a dict (absent or `None`: the defaults), validated.
pub(crate) fn ses_options(obj: Option<&Bound<'_, PyAny>>) -> PyResult<SesOptions> {
    let options: SesOptions = match obj {
        Some(o) if !o.is_none() => from_python(o).map_err(|e| OptionsError::new_err(format!("ses options: {e}")))?,
        _ => SesOptions::default(),
    };
    options.validate().map_err(|e| OptionsError::new_err(e.to_string()))?;
    Ok(options)
}

/// `[binding]` options from a dict (absent or `None`: the defaults), validated.
pub(crate) fn binding_options(obj: Option<&Bound<'_, PyAny>>) -> PyResult<BindingOptions> {
    let options: BindingOptions = match obj {
        Some(o) if !o.is_none() => {
            from_python(o).map_err(|e| OptionsError::new_err(format!("binding options: {e}")))?
        }
        _ => BindingOptions::default(),
    };
    options.validate().map_err(|e| OptionsError::new_err(e.to_string()))?;
    Ok(options)
}

/// An event as Python posts it: the `[[event]]` fields of a scenario file, `t` optional
/// (the call's time instead).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EventArg {
    t: Option<f64>,
    spm: String,
    sensor: String,
    az: f64,
    el: Option<f64>,
    identifier: Option<String>,
    #[serde(default)]
    tags: Vec<String>,
    #[serde(default = "one")]
    confidence: f64,
    #[serde(default)]
    latency: f64,
    #[serde(default = "thirty")]
    age_limit: f64,
    range: Option<f64>,
    verge: Option<f64>,
    source: Option<String>,
    #[serde(default)]
    attributes: BTreeMap<String, String>,
}

fn one() -> f64 {
    1.0
}

fn thirty() -> f64 {
    30.0
}

/// An event dict to its posting time (the dict's `t`, else `t`) and input.
pub(crate) fn event_input(obj: &Bound<'_, PyAny>, t: Option<f64>) -> PyResult<(f64, EventInput)> {
    let arg: EventArg =
        from_python(obj).map_err(|e| with_kind(EventRejected::new_err(format!("event: {e}")), "bad_field"))?;
    let t = arg.t.or(t).ok_or_else(|| {
        with_kind(EventRejected::new_err("event: no posting time: give the field `t` or the argument t"), "bad_field")
    })?;
    let input = EventInput {
        spm: arg.spm,
        sensor: arg.sensor,
        identifier: arg.identifier,
        tags: arg.tags,
        az_deg: arg.az,
        el_deg: arg.el,
        range_m: arg.range,
        verge_deg: arg.verge,
        confidence: arg.confidence,
        latency_secs: arg.latency,
        age_limit_secs: arg.age_limit,
        attributes: arg.attributes,
        source: arg.source,
    };
    Ok((t, input))
}

/// A registered event as a dict with the results stream's field names (`id`, `spm`, `sensor`,
/// `az`, `el`, `node`, `t_detect`, `identifier`, `tags`) and the rest of the SES table's row.
pub(crate) fn event_dict<'py>(py: Python<'py>, e: &Event) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", e.id.get())?;
    d.set_item("spm", &e.spm)?;
    d.set_item("sensor", &e.sensor)?;
    d.set_item("az", e.az_deg)?;
    d.set_item("el", e.el_deg)?;
    d.set_item("node", e.node.index())?;
    d.set_item("t_detect", e.t_detect)?;
    d.set_item("t_posted", e.t_posted)?;
    d.set_item("identifier", e.identifier.as_deref())?;
    d.set_item("tags", PyList::new(py, &e.tags)?)?;
    d.set_item("confidence", e.confidence)?;
    d.set_item("age_limit", e.age_limit_secs)?;
    d.set_item("range", e.range_m)?;
    d.set_item("verge", e.verge_deg)?;
    d.set_item("source", e.source.as_deref())?;
    d.set_item("habituation", e.habituation)?;
    d.set_item("habituation_count", e.habituation_count)?;
    d.set_item("boosted", e.boosted)?;
    let attributes = PyDict::new(py);
    for (k, v) in &e.attributes {
        attributes.set_item(k, v)?;
    }
    d.set_item("attributes", attributes)?;
    Ok(d)
}

/// Any serde value as Python objects (dicts, lists, numbers, strings, None).
pub(crate) fn to_python<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| crate::errors::SesError::new_err(e.to_string()))
}
