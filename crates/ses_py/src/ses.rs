//! `egosphere.Ses`: post events, scan for the focus of attention and the bound group, query
//! the memory, define tasks, read salience maps.

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use ses_core::{Cone, EventId, EventInput, Query, Rejection, Ses, Snapshot};

use crate::convert::{binding_options, event_dict, event_input, from_python, ses_options, to_python};
use crate::dome::PyDome;
use crate::errors::{EventRejected, SesError, UsageError, post_error, usage, with_kind};

/// The focus of attention at one scan.
#[pyclass(frozen, get_all, module = "egosphere", name = "Focus")]
pub struct PyFocus {
    /// Time of the scan, seconds.
    t: f64,
    /// The winning node.
    node: u32,
    /// Its azimuth, degrees.
    az: f64,
    /// Its elevation, degrees.
    el: f64,
    /// Its salience.
    salience: f64,
    /// `(event id, share)` of every event that contributed, largest share first.
    contributors: Vec<(u64, f64)>,
}

#[pymethods]
impl PyFocus {
    fn __repr__(&self) -> String {
        format!(
            "Focus(t={}, node={}, az={:.2}, el={:.2}, salience={:.4}, contributors={})",
            self.t,
            self.node,
            self.az,
            self.el,
            self.salience,
            self.contributors.len()
        )
    }
}

impl PyFocus {
    pub(crate) fn new(mut focus: ses_core::Focus) -> Self {
        focus.sort_by_share();
        Self {
            t: focus.t,
            node: focus.node.get(),
            az: focus.az_deg,
            el: focus.el_deg,
            salience: focus.salience,
            contributors: focus.contributors.iter().map(|c| (c.event.get(), c.share)).collect(),
        }
    }
}

/// A group of events bound as coming from one source.
#[pyclass(frozen, get_all, module = "egosphere", name = "Binding")]
pub struct PyBinding {
    /// The focus node it was found at.
    node: u32,
    /// The bound events' ids, in order of detection time.
    events: Vec<u64>,
    /// Earliest detection time in the group, seconds.
    t_first: f64,
    /// Latest detection time in the group, seconds.
    t_last: f64,
}

#[pymethods]
impl PyBinding {
    fn __repr__(&self) -> String {
        format!(
            "Binding(node={}, events={:?}, t_first={}, t_last={})",
            self.node, self.events, self.t_first, self.t_last
        )
    }
}

/// What one attention scan found.
#[pyclass(frozen, get_all, module = "egosphere", name = "Scan")]
pub struct PyScan {
    /// The focus of attention, None when nothing is salient.
    focus: Option<Py<PyFocus>>,
    /// The bound group at the focus, None when nothing is bound.
    binding: Option<Py<PyBinding>>,
}

#[pymethods]
impl PyScan {
    fn __repr__(&self, py: Python<'_>) -> String {
        let focus = self.focus.as_ref().map_or("None".into(), |f| f.get().__repr__());
        let binding = self.binding.as_ref().map_or("None".into(), |b| b.get().__repr__());
        let _ = py;
        format!("Scan(focus={focus}, binding={binding})")
    }
}

pub(crate) fn scan_object(py: Python<'_>, scan: ses_core::Scan) -> PyResult<PyScan> {
    let focus = scan.focus.map(|f| Py::new(py, PyFocus::new(f))).transpose()?;
    let binding = scan
        .binding
        .map(|b| {
            Py::new(
                py,
                PyBinding {
                    node: b.node.get(),
                    events: b.events.iter().map(|e| e.get()).collect(),
                    t_first: b.t_first,
                    t_last: b.t_last,
                },
            )
        })
        .transpose()?;
    Ok(PyScan { focus, binding })
}

/// The Sensory Ego-Sphere: short-term memory on a geodesic dome, attention and binding.
/// Time is always an argument (seconds, never read from a clock): the same calls give the
/// same results, bit for bit.
#[pyclass(module = "egosphere", name = "Ses")]
pub struct PySes {
    pub(crate) ses: Ses,
}

/// A column of `post_many`: one value for every event, or an array of them.
enum Column<T> {
    One(T),
    Many(Vec<T>),
}

impl<T: Clone> Column<T> {
    fn get(&self, i: usize) -> T {
        match self {
            Self::One(x) => x.clone(),
            Self::Many(v) => v[i].clone(),
        }
    }

    fn len(&self) -> Option<usize> {
        match self {
            Self::One(_) => None,
            Self::Many(v) => Some(v.len()),
        }
    }
}

fn numbers(name: &str, obj: Option<&Bound<'_, PyAny>>, default: f64) -> PyResult<Column<f64>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Column::One(default)) };
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(Column::One(x));
    }
    let array: PyArrayLike1<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| UsageError::new_err(format!("{name}: expected a number or a 1-D array of numbers ({e})")))?;
    Ok(Column::Many(array.as_array().to_vec()))
}

fn texts(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Column<String>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Some(Column::One(s.to_str()?.to_owned())));
    }
    let list: Vec<String> = obj
        .extract()
        .map_err(|e| UsageError::new_err(format!("{name}: expected a string or a sequence of strings ({e})")))?;
    Ok(Some(Column::Many(list)))
}

/// The events of a `post_many` call, from columns.
#[allow(clippy::too_many_arguments)]
fn events_from_columns(
    t: Option<&Bound<'_, PyAny>>,
    az: Option<&Bound<'_, PyAny>>,
    el: Option<&Bound<'_, PyAny>>,
    spm: Option<&Bound<'_, PyAny>>,
    sensor: Option<&Bound<'_, PyAny>>,
    confidence: Option<&Bound<'_, PyAny>>,
    latency: Option<&Bound<'_, PyAny>>,
    age_limit: Option<&Bound<'_, PyAny>>,
    identifier: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<(f64, EventInput)>> {
    let missing = |name: &str| UsageError::new_err(format!("post_many: `{name}` is required with columns"));
    let t = numbers("t", Some(t.ok_or_else(|| missing("t"))?), 0.0)?;
    let az = numbers("az", Some(az.ok_or_else(|| missing("az"))?), 0.0)?;
    // NaN elevations are one-dimensional events, as None is for a single post.
    let el = numbers("el", el, f64::NAN)?;
    let spm = texts("spm", spm)?.ok_or_else(|| missing("spm"))?;
    let sensor = texts("sensor", sensor)?.ok_or_else(|| missing("sensor"))?;
    let confidence = numbers("confidence", confidence, 1.0)?;
    let latency = numbers("latency", latency, 0.0)?;
    let age_limit = numbers("age_limit", age_limit, 30.0)?;
    let identifier = texts("identifier", identifier)?;
    let lengths = [
        ("t", t.len()),
        ("az", az.len()),
        ("el", el.len()),
        ("spm", spm.len()),
        ("sensor", sensor.len()),
        ("confidence", confidence.len()),
        ("latency", latency.len()),
        ("age_limit", age_limit.len()),
        ("identifier", identifier.as_ref().and_then(Column::len)),
    ];
    let mut n = None;
    for (name, len) in lengths {
        match (n, len) {
            (None, Some(len)) => n = Some((name, len)),
            (Some((first, m)), Some(len)) if m != len => {
                return Err(UsageError::new_err(format!(
                    "post_many: `{first}` has {m} values and `{name}` {len}: expected as many"
                )));
            }
            _ => {}
        }
    }
    let n = n.map_or(1, |(_, len)| len);
    Ok((0..n)
        .map(|i| {
            let el = el.get(i);
            let input = EventInput {
                spm: spm.get(i),
                sensor: sensor.get(i),
                identifier: identifier.as_ref().map(|c| c.get(i)),
                tags: Vec::new(),
                az_deg: az.get(i),
                el_deg: (!el.is_nan()).then_some(el),
                range_m: None,
                verge_deg: None,
                confidence: confidence.get(i),
                latency_secs: latency.get(i),
                age_limit_secs: age_limit.get(i),
                attributes: std::collections::BTreeMap::new(),
                source: None,
            };
            (t.get(i), input)
        })
        .collect())
}

/// Why event `i` of a batch cannot be posted by an SES at `now`, the batch's earlier
/// events posted first, `None` when it can.
fn refusal(i: usize, t: f64, input: &EventInput, now: &mut f64) -> Option<PyErr> {
    let usage = if !t.is_finite() || t.abs() > ses_core::MAX_TIME_SECS {
        Some(ses_core::UsageError::BadTime { t })
    } else if t < *now {
        Some(ses_core::UsageError::ClockBackwards { t, now: *now })
    } else {
        None
    };
    if let Some(u) = usage {
        return Some(with_kind(UsageError::new_err(format!("event {i}: {u}")), u.kind()));
    }
    *now = t;
    input.check(t).err().map(|r: Rejection| with_kind(EventRejected::new_err(format!("event {i}: {r}")), r.kind()))
}

impl PySes {
    /// Posts a checked batch with the GIL released; refused events get id -1.
    fn post_batch(&mut self, py: Python<'_>, events: Vec<(f64, EventInput)>) -> Vec<i64> {
        let ses = &mut self.ses;
        py.detach(move || {
            events
                .into_iter()
                .map(|(t, input)| ses.post(input, t).map_or(-1, |id| i64::try_from(id.get()).unwrap_or(i64::MAX)))
                .collect()
        })
    }
}

/// Reads a `(az, el, x)` triple argument.
fn triple(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64)> {
    obj.extract::<(f64, f64, f64)>().map_err(|_| {
        UsageError::new_err(format!(
            "{name}: expected a tuple (az, el, {})",
            if name == "near" { "rings" } else { "half_angle" }
        ))
    })
}

#[pymethods]
impl PySes {
    /// A new, empty SES. `options` holds `[ses]` fields of a scenario file (`frequency`,
    /// `max_edges`, `a_i`, `decay`, `habituation`, ...), `binding` the `[binding]` ones; left
    /// out, the spec's defaults. `[ses]` fields can also be given as keywords
    /// (`Ses(frequency=8, max_edges=1)`), over those in `options`.
    #[new]
    #[pyo3(signature = (options = None, binding = None, **fields))]
    fn new(
        py: Python<'_>,
        options: Option<&Bound<'_, PyAny>>,
        binding: Option<&Bound<'_, PyAny>>,
        fields: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let merged;
        let options = match fields.filter(|f| !f.is_empty()) {
            Some(fields) => {
                let all = PyDict::new(py);
                if let Some(o) = options.filter(|o| !o.is_none()) {
                    all.update(o.cast::<pyo3::types::PyMapping>().map_err(|_| {
                        crate::errors::OptionsError::new_err("ses options: expected a dict of [ses] fields")
                    })?)?;
                }
                all.update(fields.as_mapping())?;
                merged = all.into_any();
                Some(&merged)
            }
            None => options,
        };
        let ses = Ses::new(ses_options(options)?, binding_options(binding)?)
            .map_err(|e| crate::errors::OptionsError::new_err(e.to_string()))?;
        Ok(Self { ses })
    }

    /// An empty SES with a scenario's `[ses]` and `[binding]` options and its tasks defined
    /// (their values are the scenario's to set over time: none is current yet).
    #[staticmethod]
    fn from_scenario(scenario: &crate::run::PyScenario) -> PyResult<Self> {
        let s = &scenario.scenario;
        let mut ses = Ses::new(s.ses.clone(), s.binding.clone())
            .map_err(|e| crate::errors::OptionsError::new_err(e.to_string()))?;
        for task in &s.tasks {
            let words: Vec<&str> = task.words.iter().map(String::as_str).collect();
            ses.define_task(&task.name, &words);
        }
        Ok(Self { ses })
    }

    /// The SES's clock: the latest time it was posted to, advanced or scanned at, seconds.
    #[getter]
    fn now(&self) -> f64 {
        self.ses.now()
    }

    /// How many events are live.
    #[getter]
    fn live_count(&self) -> usize {
        self.ses.live_count()
    }

    fn __len__(&self) -> usize {
        self.ses.live_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "Ses(frequency={}, now={}, live_count={})",
            self.ses.dome().frequency().get(),
            self.ses.now(),
            self.ses.live_count()
        )
    }

    /// The dome the SES lives on.
    #[getter]
    fn dome(&self) -> PyDome {
        PyDome { dome: self.ses.dome_arc() }
    }

    /// The `[ses]` options, as a dict.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, self.ses.options())
    }

    /// The `[binding]` options, as a dict.
    #[getter]
    fn binding_options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, self.ses.binding_options())
    }

    /// Refused inputs so far, by kind (`not_finite`, `out_of_range`, `future`, ...).
    #[getter]
    fn rejected<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (kind, n) in self.ses.rejected().iter() {
            d.set_item(kind, n)?;
        }
        Ok(d)
    }

    /// Posts one event, a dict with the `[[event]]` fields of a scenario file: `spm`, `sensor`,
    /// `az`, and optionally `el` (left out or None: one-dimensional), `t` (posting time; else
    /// the argument `t`), `identifier`, `tags`, `confidence`, `latency`, `age_limit`, `range`,
    /// `verge`, `source`, `attributes`. Returns the event's id.
    ///
    /// Raises EventRejected (nothing stored; counted in `rejected`) for a field the SES
    /// refuses, UsageError for a time before the clock.
    #[pyo3(signature = (event, t = None))]
    fn post(&mut self, event: &Bound<'_, PyAny>, t: Option<f64>) -> PyResult<u64> {
        let (t, input) = event_input(event, t)?;
        self.ses.post(input, t).map(EventId::get).map_err(|e| post_error(&e))
    }

    /// Posts many events at once, with the GIL released: either `events`, a list of event
    /// dicts, or columns: `t`, `az`, `spm`, `sensor` required, `el` (NaN: one-dimensional),
    /// `confidence`, `latency`, `age_limit`, `identifier` optional; each a NumPy array (or a
    /// sequence) of one value per event, or one value for all. Times must not decrease.
    ///
    /// `errors="raise"` (default): the whole batch is checked first, and if any event would
    /// be refused nothing is posted and EventRejected (or UsageError) names the first.
    /// `errors="skip"`: events the SES refuses are counted in `rejected` and get id -1, as do
    /// events at a time before the clock (not counted: that is the caller's clock, not an
    /// SPM's report). A dict that is not an event raises in both modes.
    /// Returns the ids as an int64 array.
    #[pyo3(signature = (events = None, *, t = None, az = None, el = None, spm = None, sensor = None,
        confidence = None, latency = None, age_limit = None, identifier = None, errors = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn post_many<'py>(
        &mut self,
        py: Python<'py>,
        events: Option<&Bound<'py, PyAny>>,
        t: Option<&Bound<'py, PyAny>>,
        az: Option<&Bound<'py, PyAny>>,
        el: Option<&Bound<'py, PyAny>>,
        spm: Option<&Bound<'py, PyAny>>,
        sensor: Option<&Bound<'py, PyAny>>,
        confidence: Option<&Bound<'py, PyAny>>,
        latency: Option<&Bound<'py, PyAny>>,
        age_limit: Option<&Bound<'py, PyAny>>,
        identifier: Option<&Bound<'py, PyAny>>,
        errors: &str,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let skip = match errors {
            "raise" => false,
            "skip" => true,
            other => return Err(UsageError::new_err(format!("errors=`{other}`: expected \"raise\" or \"skip\""))),
        };
        let batch = match events.filter(|e| !e.is_none()) {
            Some(list) => {
                if [t, az, el, spm, sensor, confidence, latency, age_limit, identifier].iter().any(Option::is_some) {
                    return Err(UsageError::new_err("post_many: give either `events` or columns, not both"));
                }
                let mut batch = Vec::new();
                for (i, item) in list.try_iter()?.enumerate() {
                    let item = item?;
                    let (t, input) = event_input(&item, None).map_err(|e| {
                        let message = e.value(py).to_string();
                        with_kind(EventRejected::new_err(format!("event {i}: {message}")), "bad_field")
                    })?;
                    batch.push((t, input));
                }
                batch
            }
            None => events_from_columns(t, az, el, spm, sensor, confidence, latency, age_limit, identifier)?,
        };
        if !skip {
            let mut now = self.ses.now();
            for (i, (t, input)) in batch.iter().enumerate() {
                if let Some(err) = refusal(i, *t, input, &mut now) {
                    return Err(err);
                }
            }
        }
        Ok(PyArray1::from_vec(py, self.post_batch(py, batch)))
    }

    /// Moves the clock to `t`, purging every event whose age has reached 1.
    fn advance(&mut self, t: f64) -> PyResult<()> {
        self.ses.advance(t).map_err(|e| usage(&e))
    }

    /// Moves the clock to `t` and runs an attention scan: the focus of attention and the group
    /// bound there.
    fn scan(&mut self, py: Python<'_>, t: f64) -> PyResult<PyScan> {
        let scan = self.ses.scan(t).map_err(|e| usage(&e))?;
        scan_object(py, scan)
    }

    /// The most salient node with every contributor's share (None when nothing is salient),
    /// at `t` (the clock moves there, as `advance`) or now.
    #[pyo3(signature = (t = None))]
    fn focus(&mut self, t: Option<f64>) -> PyResult<Option<PyFocus>> {
        if let Some(t) = t {
            self.ses.advance(t).map_err(|e| usage(&e))?;
        }
        Ok(self.ses.focus().map(PyFocus::new))
    }

    /// Live events matching every filter given, as dicts (the SES Manager's retrieval):
    /// `spm`, `sensors` (a name or a list: any of them), `identifier`, `tag`, `node`,
    /// `near=(az, el, rings)`, `cone=(az, el, half_angle)`, `t_from`/`t_to` (detection time),
    /// `max_age` (age as a fraction of the age limit), `within_last` (seconds).
    #[pyo3(signature = (*, spm = None, sensors = None, identifier = None, tag = None, node = None, near = None,
        cone = None, t_from = None, t_to = None, max_age = None, within_last = None))]
    #[allow(clippy::too_many_arguments)]
    fn query<'py>(
        &self,
        py: Python<'py>,
        spm: Option<String>,
        sensors: Option<&Bound<'py, PyAny>>,
        identifier: Option<String>,
        tag: Option<String>,
        node: Option<u32>,
        near: Option<&Bound<'py, PyAny>>,
        cone: Option<&Bound<'py, PyAny>>,
        t_from: Option<f64>,
        t_to: Option<f64>,
        max_age: Option<f64>,
        within_last: Option<f64>,
    ) -> PyResult<Bound<'py, PyList>> {
        let sensors = match texts("sensors", sensors)? {
            None => Vec::new(),
            Some(Column::One(s)) => vec![s],
            Some(Column::Many(v)) => v,
        };
        let mut q = Query {
            spm: spm.as_deref(),
            sensors: sensors.iter().map(String::as_str).collect(),
            identifier: identifier.as_deref(),
            tag: tag.as_deref(),
            t_from,
            t_to,
            max_age,
            last_secs: within_last,
            ..Query::default()
        };
        if let Some(node) = node {
            q = q.node(self.ses.dome().node_id(node).map_err(|e| UsageError::new_err(e.to_string()))?);
        }
        if let Some(near) = near {
            let (az, el, rings) = triple("near", near)?;
            if !(rings >= 0.0 && rings.fract() == 0.0 && rings <= f64::from(u32::MAX)) {
                return Err(UsageError::new_err(format!("near: rings is {rings}: expected a whole number >= 0")));
            }
            q = q.near(az, el, rings as u32);
        }
        if let Some(cone) = cone {
            let (az, el, half_angle_deg) = triple("cone", cone)?;
            q = q.cone(Cone { az_deg: az, el_deg: el, half_angle_deg });
        }
        let list = PyList::empty(py);
        for e in self.ses.query(&q) {
            list.append(event_dict(py, e)?)?;
        }
        Ok(list)
    }

    /// Every live event, as dicts, in id order.
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let mut events: Vec<_> = self.ses.events().collect();
        events.sort_by_key(|e| e.id);
        let list = PyList::empty(py);
        for e in events {
            list.append(event_dict(py, e)?)?;
        }
        Ok(list)
    }

    /// One live event as a dict, None when it expired or never was.
    fn event<'py>(&self, py: Python<'py>, id: u64) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Ok(id) = EventId::try_from(id) else { return Ok(None) };
        self.ses.event(id).map(|e| event_dict(py, e)).transpose()
    }

    /// Ids of the events purged since the last call.
    fn take_purged(&mut self) -> Vec<u64> {
        self.ses.take_purged().iter().map(|id| id.get()).collect()
    }

    /// Adds a task (or replaces its words): events carrying any of `words` as their spm,
    /// sensor, identifier or a tag are relevant to it. It is not current until its value is
    /// set above 0.
    fn define_task(&mut self, name: &str, words: Vec<String>) {
        let words: Vec<&str> = words.iter().map(String::as_str).collect();
        self.ses.define_task(name, &words);
    }

    /// Sets a task's value (its weight `a_TR`; 0: not current) at time `t` (default: now, or
    /// 0 before anything happened).
    #[pyo3(signature = (name, value, t = None))]
    fn set_task(&mut self, name: &str, value: f64, t: Option<f64>) -> PyResult<()> {
        let now = self.ses.now();
        let t = t.unwrap_or(if now.is_finite() { now } else { 0.0 });
        self.ses.set_task_value(name, value, t).map_err(|e| usage(&e))
    }

    /// The tasks, as dicts: `name`, `words`, `value`, `changed_at` (None before any change).
    #[getter]
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.ses.tasks())
    }

    /// Salience per node, a float64 array indexed by node id.
    fn salience<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.ses.salience())
    }

    /// The attention network's layers per node: a dict of float64 arrays `incidence`,
    /// `task_relevance`, `habituation` and `salience`, indexed by node id.
    fn layers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let layers = self.ses.layers();
        let d = PyDict::new(py);
        d.set_item("incidence", PyArray1::from_vec(py, layers.incidence))?;
        d.set_item("task_relevance", PyArray1::from_vec(py, layers.task_relevance))?;
        d.set_item("habituation", PyArray1::from_vec(py, layers.habituation))?;
        d.set_item("salience", PyArray1::from_vec(py, layers.salience))?;
        Ok(d)
    }

    /// Everything the SES holds (live events, history, tasks, inhibition, decay state), as
    /// plain data (JSON-able): `Ses.restore(snapshot, options, binding)` continues exactly.
    fn snapshot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.ses.snapshot())
    }

    /// An SES restored from `snapshot()`, with the options it was made with.
    #[staticmethod]
    #[pyo3(signature = (snapshot, options = None, binding = None))]
    fn restore(
        snapshot: &Bound<'_, PyAny>,
        options: Option<&Bound<'_, PyAny>>,
        binding: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let snapshot: Snapshot = from_python(snapshot).map_err(|e| UsageError::new_err(format!("snapshot: {e}")))?;
        let ses = Ses::restore(ses_options(options)?, binding_options(binding)?, snapshot)
            .map_err(|e| UsageError::new_err(format!("snapshot: {e}")))?;
        Ok(Self { ses })
    }

    /// Pickling (Dask, multiprocessing): the options and an exact JSON snapshot.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let this = slf.borrow();
        let text = |e: serde_json::Error| SesError::new_err(e.to_string());
        let state = (
            serde_json::to_string(this.ses.options()).map_err(text)?,
            serde_json::to_string(this.ses.binding_options()).map_err(text)?,
            serde_json::to_string(&this.ses.snapshot()).map_err(text)?,
        );
        let restore = slf.get_type().getattr("_from_json")?;
        Ok((restore, PyTuple::new(py, [state.0, state.1, state.2])?))
    }

    /// The inverse of `__reduce__`.
    #[staticmethod]
    fn _from_json(options: &str, binding: &str, snapshot: &str) -> PyResult<Self> {
        let bad = |e: serde_json::Error| UsageError::new_err(format!("pickled SES: {e}"));
        let ses = Ses::restore(
            serde_json::from_str(options).map_err(bad)?,
            serde_json::from_str(binding).map_err(bad)?,
            serde_json::from_str(snapshot).map_err(bad)?,
        )
        .map_err(|e| UsageError::new_err(format!("pickled SES: {e}")))?;
        Ok(Self { ses })
    }

    /// A copy (the SES is plain data).
    fn __copy__(&self) -> Self {
        Self { ses: self.ses.clone() }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        Self { ses: self.ses.clone() }
    }
}

/// Shared by `Run.ses`: the SES of a run, copied.
pub(crate) fn copy_of(ses: &Ses) -> PySes {
    PySes { ses: ses.clone() }
}
