//! `egosphere`: the Sensory Ego-Sphere core and simulation from Python (PyO3).
//!
//! The native module is `egosphere._native`; `python/egosphere/__init__.py` re-exports it and
//! adds what is better written in Python (the results stream as a list of dicts with
//! `to_pandas`). Names and fields follow the scenario file and the results stream of
//! `shared/spec/INTERFACES.md`: an event posted from Python has the `[[event]]` fields, options
//! the `[ses]` and `[binding]` ones, and every error the message the `ses` command prints.
//!
//! Long calls (a whole run, a step of a run, a batch of posts) release the GIL, so Python
//! threads run scenarios side by side.

mod convert;
mod dome;
mod errors;
mod run;
mod ses;

use pyo3::prelude::*;

/// The Sensory Ego-Sphere (Hambuchen 2004) as a Python module: the dome, the SES's memory,
/// attention and binding, and the simulated humanoid in the loop.
#[pymodule]
mod _native {
    #[pymodule_export]
    use crate::dome::PyDome;
    #[pymodule_export]
    use crate::errors::{EventRejected, OptionsError, RunError, ScenarioError, SesError, UsageError};
    #[pymodule_export]
    use crate::run::{PyRun, PyScenario, reference_post_loop, run_jsonl};
    #[pymodule_export]
    use crate::ses::{PyBinding, PyFocus, PyScan, PySes};

    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
