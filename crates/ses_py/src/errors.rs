//! The module's exceptions. Each carries the message the `ses` command prints for the same
//! mistake; all are `SesError`, which is a `ValueError`.

use pyo3::PyErr;
use pyo3::prelude::*;

pyo3::create_exception!(
    egosphere,
    SesError,
    pyo3::exceptions::PyValueError,
    "Base of every egosphere error (a ValueError)."
);
pyo3::create_exception!(
    egosphere,
    EventRejected,
    SesError,
    "An event the SES refused (a non-finite or out-of-range field, an empty name, a detection in the future, an event expired on arrival): nothing was stored. `kind` is the refusal's short name, as in the results stream's `reason_kind`."
);
pyo3::create_exception!(
    egosphere,
    UsageError,
    SesError,
    "A call the SES cannot carry out: a time before its clock, an unknown task or event id, an argument out of range. Nothing changed."
);
pyo3::create_exception!(
    egosphere,
    OptionsError,
    SesError,
    "Options (`[ses]`, `[binding]` fields) the SES refuses: a misspelt field, a wrong type, a value out of range."
);
pyo3::create_exception!(
    egosphere,
    ScenarioError,
    SesError,
    "A scenario file (or text, or field value) that is not valid: the message names the file, line, column and field."
);
pyo3::create_exception!(
    egosphere,
    RunError,
    SesError,
    "A run that could not start or go on (a world that cannot be built, a robot that cannot load)."
);

/// An exception of type `E` with `message` and the attribute `kind`.
pub(crate) fn with_kind(err: PyErr, kind: &str) -> PyErr {
    Python::attach(|py| {
        // Setting an attribute on a fresh exception instance cannot fail in practice; if it
        // did, the exception would still carry its message.
        let _ = err.value(py).setattr("kind", kind);
    });
    err
}

/// A refused post as Python sees it.
pub(crate) fn post_error(e: &ses_core::PostError) -> PyErr {
    match e {
        ses_core::PostError::Rejected(r) => with_kind(EventRejected::new_err(r.to_string()), r.kind()),
        ses_core::PostError::Usage(u) => usage(u),
        // PostError is non-exhaustive: anything new is at least an SES error.
        other => with_kind(SesError::new_err(other.to_string()), other.kind()),
    }
}

/// A usage error as Python sees it.
pub(crate) fn usage(e: &ses_core::UsageError) -> PyErr {
    with_kind(UsageError::new_err(e.to_string()), e.kind())
}
