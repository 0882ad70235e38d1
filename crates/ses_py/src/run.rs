//! Scenarios and runs: `egosphere.Scenario`, the whole-run function behind `egosphere.run`,
//! and `egosphere.Run`, a run a Python agent steps through and acts in.

use std::path::{Path, PathBuf};
use std::time::Instant;

use numpy::{AllowTypeChange, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use ses_core::{EventInput, Ses, SesOptions};
use ses_sim::runner::{self, NoObserver, Run};
use ses_sim::scenario::Scenario;

use crate::convert::{event_input, to_python};
use crate::errors::{RunError, ScenarioError, UsageError};
use crate::ses::{PyFocus, PySes, copy_of};

/// A parsed and validated scenario file.
#[pyclass(frozen, module = "egosphere", name = "Scenario")]
pub struct PyScenario {
    pub(crate) scenario: Scenario,
}

fn scenario_error(e: &ses_sim::scenario::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

fn run_error(e: &runner::RunError) -> PyErr {
    RunError::new_err(e.to_string())
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file (TOML); errors name the file, line, column and
    /// field, as `ses check` does.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Scenario::load(&path).map(|scenario| Self { scenario }).map_err(|e| scenario_error(&e))
    }

    /// Parses scenario text; `path` names it in errors, and relative paths in it (a robot's
    /// URDF) resolve against its folder.
    #[staticmethod]
    #[pyo3(signature = (text, path = "<string>.toml"))]
    fn from_toml(text: &str, path: &str) -> PyResult<Self> {
        Scenario::parse(text, Path::new(path)).map(|scenario| Self { scenario }).map_err(|e| scenario_error(&e))
    }

    /// The scenario as TOML, every default written out (`Scenario.from_toml` reads it back
    /// to an equal scenario).
    fn to_toml(&self) -> String {
        self.scenario.to_toml()
    }

    /// A copy with fields set: `{"binding.t_b": 1.0, "ses.max_edges": 1, "source[0].face":
    /// "lee"}` (dotted paths, as errors name fields). Raises ScenarioError naming the field
    /// for a path that leads nowhere or a value the scenario refuses.
    fn with_values(&self, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut pairs = Vec::with_capacity(values.len());
        for (key, value) in values.iter() {
            let key: String = key.extract()?;
            let value: toml::Value =
                crate::convert::from_python(&value).map_err(|e| ScenarioError::new_err(format!("{key}: {e}")))?;
            pairs.push((key, value));
        }
        self.scenario
            .with_values(pairs.iter().map(|(k, v)| (k.as_str(), v)))
            .map(|scenario| Self { scenario })
            .map_err(|e| scenario_error(&e))
    }

    /// `[scenario] name`.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.scenario.name
    }

    /// Simulated seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.scenario.duration
    }

    /// The scenario's own seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.scenario.scenario.seed
    }

    /// The file it came from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.scenario.path.clone()
    }

    /// The `[ses]` options, as a dict (for `Ses(options)`).
    #[getter]
    fn ses_options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.scenario.ses)
    }

    /// The `[binding]` options, as a dict.
    #[getter]
    fn binding_options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.scenario.binding)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, duration={}, path={:?})",
            self.scenario.scenario.name,
            self.scenario.scenario.duration,
            self.scenario.path.display().to_string()
        )
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.scenario == other.scenario
    }

    /// Pickling (Dask, multiprocessing): as TOML text and its path.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let this = slf.get();
        // Absolute, so that a worker in another folder resolves the robot's files the same.
        let path = std::path::absolute(&this.scenario.path).unwrap_or_else(|_| this.scenario.path.clone());
        let args = (this.scenario.to_toml(), path.display().to_string());
        Ok((slf.get_type().getattr("from_toml")?, args.into_pyobject(slf.py())?))
    }
}

/// Runs `scenario` with `seed` (default: the scenario's) to the end with the GIL released;
/// returns the results stream, JSON Lines, exactly as `ses run --out` writes it.
#[pyfunction]
#[pyo3(signature = (scenario, seed = None))]
pub fn run_jsonl(py: Python<'_>, scenario: &Bound<'_, PyAny>, seed: Option<u64>) -> PyResult<String> {
    let scenario = &scenario_arg(scenario)?;
    let seed = seed.unwrap_or(scenario.scenario.seed);
    let stream = py.detach(|| {
        let mut out = Vec::new();
        runner::run(scenario, seed, None, &mut out, &mut NoObserver).map(|_| out)
    });
    let stream = stream.map_err(|e| run_error(&e))?;
    String::from_utf8(stream).map_err(|e| RunError::new_err(format!("the stream is not UTF-8: {e}")))
}

/// A scenario argument: a `Scenario`, or a path to a scenario file.
fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().scenario.clone());
    }
    match obj.extract::<PathBuf>() {
        Ok(path) => Scenario::load(&path).map_err(|e| scenario_error(&e)),
        Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "expected a Scenario or a path to a scenario file, got {}",
            obj.get_type().name()?
        ))),
    }
}

/// A run of a scenario that Python steps through: between steps it can read the SES, post
/// its own events and change tasks, through the same paths the scenario's inputs take.
/// Stepping to the end in any steps, only reading, gives the stream `run` gives.
#[pyclass(subclass, module = "egosphere", name = "Run")]
pub struct PyRun {
    run: Option<Run<Vec<u8>>>,
    /// Bytes of the stream already handed out by `lines()`.
    read: usize,
}

impl PyRun {
    fn get(&self) -> PyResult<&Run<Vec<u8>>> {
        self.run.as_ref().ok_or_else(|| UsageError::new_err("the run is finished"))
    }

    fn get_mut(&mut self) -> PyResult<&mut Run<Vec<u8>>> {
        self.run.as_mut().ok_or_else(|| UsageError::new_err("the run is finished"))
    }
}

/// JSON Lines text to a list of dicts.
fn parse_lines<'py>(py: Python<'py>, text: &[u8]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for line in text.split(|&b| b == b'\n').filter(|l| !l.is_empty()) {
        let value: serde_json::Value =
            serde_json::from_slice(line).map_err(|e| RunError::new_err(format!("a results line: {e}")))?;
        list.append(to_python(py, &value)?)?;
    }
    Ok(list)
}

#[pymethods]
impl PyRun {
    /// Sets the run up at t = 0 (the world built, the tasks defined, nothing stepped).
    #[new]
    #[pyo3(signature = (scenario, seed = None))]
    fn new(scenario: &Bound<'_, PyAny>, seed: Option<u64>) -> PyResult<Self> {
        let scenario = &scenario_arg(scenario)?;
        let seed = seed.unwrap_or(scenario.scenario.seed);
        let run = Run::new(scenario, seed, None, Vec::new(), &mut NoObserver).map_err(|e| run_error(&e))?;
        Ok(Self { run: Some(run), read: 0 })
    }

    /// The time stepped to, seconds.
    #[getter]
    fn now(&self) -> PyResult<f64> {
        Ok(self.get()?.now())
    }

    /// The scenario's duration, seconds.
    #[getter]
    fn duration(&self) -> PyResult<f64> {
        Ok(self.get()?.duration())
    }

    /// Whether the run has reached its duration (or been finished).
    #[getter]
    fn done(&self) -> bool {
        self.run.as_ref().is_none_or(|r| r.now() >= r.duration())
    }

    /// Runs everything up to `t` (no further than the duration), in time order: physics,
    /// SPM inputs, task changes, replayed events, scans. The GIL is released meanwhile.
    fn step_until(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        if !t.is_finite() {
            return Err(UsageError::new_err(format!("step_until({t}): expected a finite time")));
        }
        let run = self.get_mut()?;
        py.detach(|| run.step_until(t, &mut NoObserver)).map_err(|e| run_error(&e))
    }

    /// Posts an event dict (the `[[event]]` fields) into the run: at its `t` if given (the run
    /// steps there first; an earlier `t` keeps its detection time), else now. A value the
    /// SES refuses becomes a `rejected` line of the stream, as an SPM's would.
    fn post(&mut self, event: &Bound<'_, PyAny>) -> PyResult<()> {
        let (now, end) = {
            let run = self.get()?;
            (run.now(), run.duration())
        };
        let (t, input) = event_input(event, Some(now))?;
        if !t.is_finite() || t > end {
            return Err(UsageError::new_err(format!(
                "event t = {t}: expected a time within the run (it ends at {end} s)"
            )));
        }
        let run = self.get_mut()?;
        run.post_at(t, input, &mut NoObserver).map_err(|e| run_error(&e))
    }

    /// Defines a task (or replaces its words), not current until its value is set.
    fn define_task(&mut self, name: &str, words: Vec<String>) -> PyResult<()> {
        let words: Vec<&str> = words.iter().map(String::as_str).collect();
        self.get_mut()?.define_task(name, &words);
        Ok(())
    }

    /// Sets a task's value now (a `task` line; an unknown task or a bad value gives a
    /// `rejected` line).
    fn set_task(&mut self, name: &str, value: f64) -> PyResult<()> {
        self.get_mut()?.set_task_value(name, value, &mut NoObserver).map_err(|e| run_error(&e))
    }

    /// The focus of attention now (None when nothing is salient).
    fn focus(&self) -> PyResult<Option<PyFocus>> {
        Ok(self.get()?.ses().focus().map(PyFocus::new))
    }

    /// A copy of the run's SES now, for any reading (`query`, `salience`, `layers`, ...).
    #[getter]
    fn ses(&self) -> PyResult<PySes> {
        Ok(copy_of(self.get()?.ses()))
    }

    /// Joint positions of the simulated robot by joint name (radians or metres); empty for a
    /// replay-only scenario.
    fn joint_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(sim) = self.get()?.simulation() {
            for (name, q) in sim.joint_positions() {
                d.set_item(name, q)?;
            }
        }
        Ok(d)
    }

    /// The results lines written since the last call, as dicts.
    fn lines<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let read = self.read;
        let run = self.get_mut()?;
        let out = run.output().map_err(|e| RunError::new_err(e.to_string()))?;
        let end = out.iter().rposition(|&b| b == b'\n').map_or(read, |i| i + 1).max(read);
        let list = parse_lines(py, &out[read..end])?;
        self.read = end;
        Ok(list)
    }

    /// Runs to the end (GIL released), writes the summary line and returns the whole results
    /// stream as JSON Lines text. The run cannot step after this.
    fn finish_jsonl(&mut self, py: Python<'_>) -> PyResult<String> {
        let run = self.run.take().ok_or_else(|| UsageError::new_err("the run is finished"))?;
        let (_, stream) = py.detach(|| run.finish(&mut NoObserver)).map_err(|e| run_error(&e))?;
        String::from_utf8(stream).map_err(|e| RunError::new_err(format!("the stream is not UTF-8: {e}")))
    }

    fn __repr__(&self) -> String {
        match &self.run {
            Some(r) => format!("Run(now={}, duration={})", r.now(), r.duration()),
            None => "Run(finished)".into(),
        }
    }
}

/// The baseline of `post_many`'s benchmark: a fresh SES with `options` posts the events in a
/// plain Rust loop of `Ses::post` (inputs made from the arrays as a Rust SPM would make
/// them); returns the loop's seconds. Not part of the API.
#[pyfunction]
#[pyo3(signature = (t, az, el, spm, sensor, options = None))]
pub fn reference_post_loop(
    py: Python<'_>,
    t: PyArrayLike1<'_, f64, AllowTypeChange>,
    az: PyArrayLike1<'_, f64, AllowTypeChange>,
    el: PyArrayLike1<'_, f64, AllowTypeChange>,
    spm: &str,
    sensor: &str,
    options: Option<&Bound<'_, PyAny>>,
) -> PyResult<f64> {
    let options: SesOptions = crate::convert::ses_options(options)?;
    let mut ses = Ses::new(options, ses_core::BindingOptions::default())
        .map_err(|e| crate::errors::OptionsError::new_err(e.to_string()))?;
    let (t, az, el) = (t.as_array().to_vec(), az.as_array().to_vec(), el.as_array().to_vec());
    let elapsed = py.detach(|| {
        let start = Instant::now();
        for ((&t, &az), &el) in t.iter().zip(&az).zip(&el) {
            let input = EventInput::new(spm, sensor, az, (!el.is_nan()).then_some(el));
            // Refusals count as posts here too.
            let _ = std::hint::black_box(ses.post(input, t));
        }
        start.elapsed().as_secs_f64()
    });
    Ok(elapsed)
}
