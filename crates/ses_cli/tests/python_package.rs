//! The Python package `egosphere` (crates/ses_py) under pytest: its own tests, the same
//! stream from Python as from `ses run`, and the Dask sweep example on two local workers.
//!
//! Needs a venv with the package built from this checkout (`SES_PY_PYTHON`, made by
//! `crates/ses_py/install-dev.sh`, which `.ci/run` runs); without it the test says it skipped.

use std::path::Path;
use std::process::Command;

#[test]
fn pytest_of_the_python_package() {
    let Some(python) = std::env::var_os("SES_PY_PYTHON") else {
        eprintln!("skipped: SES_PY_PYTHON is not set (bash crates/ses_py/install-dev.sh makes it)");
        return;
    };
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Command::new(python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "crates/ses_py/tests/python"])
        .current_dir(&repo)
        .env("SES_BIN", env!("CARGO_BIN_EXE_ses"))
        .env("SES_REPO", &repo)
        .output()
        .expect("the venv's Python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}");
    eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "pytest failed:\n{stdout}");
    assert!(stdout.contains(" passed") && !stdout.contains(" skipped"), "every Python test ran:\n{stdout}");
}
