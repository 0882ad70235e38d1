//! Reproduces the seed dissertation's experiments on the Sensory Ego-Sphere and scores them against ground truth: tables, plots and a report.
//!
//! The eight experiments of the seed's chapter V (spec section 9) are scenario files under
//! `scenarios/experiments/`; [`run`] loads them, generates randomised trials from them in
//! code (positions, separations, timing, sensor errors, all drawn from one seed), sends every
//! trial through `ses_sim::runner::run` (simulated sources and SPMs where the seed used the
//! robot, replayed events where it replayed data), and scores the outcome against ground
//! truth: every event carries the name of the source that caused it. [`write`] turns the
//! result into `report.md`, `report.json` and PNG plots.
//!
//! ```no_run
//! let options = ses_report::ReportOptions::reduced(10);
//! let report = ses_report::run(&options).expect("the experiments run");
//! ses_report::write(&report, std::path::Path::new("report")).expect("the report is written");
//! ```

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ses_core::Dome;
use ses_sim::scenario::Scenario;

pub mod experiments;
mod markdown;
pub mod plot;
pub mod run_log;
pub mod score;
pub mod stats;

pub use experiments::{EXPERIMENTS, Report};

/// Why the report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// An experiment's scenario file is invalid.
    #[error("{0}")]
    Scenario(#[from] ses_sim::scenario::ScenarioError),
    /// A trial's run failed.
    #[error("running {scenario}: {message}")]
    Run {
        /// The trial's scenario name.
        scenario: String,
        /// What the runner said.
        message: String,
    },
    /// A trial could not be set up (a dome, a world).
    #[error("{0}")]
    Setup(String),
    /// A plot failed.
    #[error("{0}")]
    Plot(#[from] plot::PlotError),
    /// Writing the report failed.
    #[error("{path}: {message}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// Bad options.
    #[error("{0}")]
    BadInput(String),
}

/// How many randomised trials each experiment runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Trials {
    /// Spatial binding: trials per group (A and B).
    pub spatial: usize,
    /// Temporal binding: trials per separation (5, 10, 15 deg).
    pub temporal: usize,
    /// Task relevance: trials per row of Table 7.
    pub task_relevance: usize,
    /// Attention vs database search, Lang, Deniz, Robonaut: randomised variants of each.
    pub variants: usize,
}

impl Trials {
    /// The full counts of `ses report`.
    pub const FULL: Self = Self { spatial: 400, temporal: 200, task_relevance: 40, variants: 100 };
}

/// What [`run`] does.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReportOptions {
    /// Trial counts.
    pub trials: Trials,
    /// Seed of every trial's randomness.
    pub seed: u64,
    /// Worker threads (0: as many as the machine has cores).
    pub jobs: usize,
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self { trials: Trials::FULL, seed: 2004, jobs: 0 }
    }
}

impl ReportOptions {
    /// At most `n` trials of every kind (at least 1).
    #[must_use]
    pub fn reduced(n: usize) -> Self {
        let n = n.max(1);
        let full = Trials::FULL;
        Self {
            trials: Trials {
                spatial: full.spatial.min(n),
                temporal: full.temporal.min(n),
                task_relevance: full.task_relevance.min(n),
                variants: full.variants.min(n),
            },
            ..Self::default()
        }
    }
}

/// Runs every experiment.
///
/// # Errors
/// [`ReportError`] when a scenario file is invalid or a trial's run fails.
pub fn run(options: &ReportOptions) -> Result<Report, ReportError> {
    experiments::run_all(options, &mut |_, _, _| {})
}

/// [`run`], calling `progress(done, total, next)` before each experiment (its name) and once
/// at the end (`done == total`), so that a caller can show how far the report is.
///
/// # Errors
/// As [`run`].
pub fn run_with_progress(
    options: &ReportOptions,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<Report, ReportError> {
    experiments::run_all(options, progress)
}

/// Writes `report.md`, `report.json` and the plots into `dir` (created if missing).
///
/// # Errors
/// [`ReportError::Io`] or [`ReportError::Plot`].
pub fn write(report: &Report, dir: &Path) -> Result<(), ReportError> {
    let io = |path: &Path, e: std::io::Error| ReportError::Io { path: path.to_owned(), message: e.to_string() };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    experiments::plot_all(report, dir)?;
    let json = serde_json::to_string_pretty(report)
        .map_err(|e| ReportError::Io { path: dir.join("report.json"), message: e.to_string() })?;
    let json_path = dir.join("report.json");
    std::fs::write(&json_path, json).map_err(|e| io(&json_path, e))?;
    let md_path = dir.join("report.md");
    std::fs::write(&md_path, markdown::render(report)).map_err(|e| io(&md_path, e))?;
    Ok(())
}

/// The experiment scenario files, compiled in; relative paths inside them (the URDFs)
/// resolve against the repository's `scenarios/experiments/` folder.
const SCENARIOS: &[(&str, &str)] = &[
    ("spatial-binding-a.toml", include_str!("../../../scenarios/experiments/spatial-binding-a.toml")),
    ("spatial-binding-b.toml", include_str!("../../../scenarios/experiments/spatial-binding-b.toml")),
    ("temporal-binding.toml", include_str!("../../../scenarios/experiments/temporal-binding.toml")),
    ("task-relevance.toml", include_str!("../../../scenarios/experiments/task-relevance.toml")),
    ("habituation.toml", include_str!("../../../scenarios/experiments/habituation.toml")),
    ("attention-vs-database.toml", include_str!("../../../scenarios/experiments/attention-vs-database.toml")),
    ("lang.toml", include_str!("../../../scenarios/experiments/lang.toml")),
    ("deniz.toml", include_str!("../../../scenarios/experiments/deniz.toml")),
    ("robonaut-wrench.toml", include_str!("../../../scenarios/experiments/robonaut-wrench.toml")),
    ("robonaut-drill.toml", include_str!("../../../scenarios/experiments/robonaut-drill.toml")),
];

/// The folder the experiment scenarios live in.
#[must_use]
pub fn scenario_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/experiments")
}

/// Names of the experiment scenario files.
#[must_use]
pub fn scenario_names() -> Vec<&'static str> {
    SCENARIOS.iter().map(|(name, _)| *name).collect()
}

/// Parses one of the experiment scenarios.
///
/// # Errors
/// [`ReportError::Scenario`] if it is invalid, [`ReportError::BadInput`] if there is no such
/// file.
pub fn load_scenario(name: &str) -> Result<Scenario, ReportError> {
    let (_, text) = SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| ReportError::BadInput(format!("no experiment scenario named {name}")))?;
    Ok(Scenario::parse(text, &scenario_dir().join(name))?)
}

/// A seed for trial `i` of experiment `name`, independent of every other trial's.
#[must_use]
pub fn trial_seed(seed: u64, name: &str, i: usize) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    for b in name.bytes().chain((i as u64).to_le_bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    // A final avalanche so that neighbouring indices give unrelated streams.
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^ (h >> 33)
}

/// `f(i)` for `i` in `0..n` on `jobs` threads, results in index order (so the outcome does
/// not depend on the thread count).
///
/// # Errors
/// The first error by index.
pub fn par_map<T: Send, F>(n: usize, jobs: usize, f: F) -> Result<Vec<T>, ReportError>
where
    F: Fn(usize) -> Result<T, ReportError> + Sync,
{
    ses_sim::par::par_map(n, jobs, f).into_iter().collect()
}

/// The shared N = 14 dome.
///
/// # Errors
/// [`ReportError::Setup`] if the dome cannot be built.
pub fn dome(frequency: u32) -> Result<Arc<Dome>, ReportError> {
    Dome::new(frequency).map(Arc::new).map_err(|e| ReportError::Setup(format!("dome N = {frequency}: {e}")))
}
