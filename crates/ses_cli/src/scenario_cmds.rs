//! `ses run` and `ses check`, and what `ses batch` shares with them.

use std::fs::File;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use ses_core::{EventId, EventInput, Scan, Ses};
use ses_sim::runner::{self, Observer, ObserverError, RunSummary};
use ses_sim::scenario::Scenario;
use ses_sim::sim::Simulation;

use ses_cli::recording::RerunObserver;

use crate::Failure;

/// Arguments of `ses run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Seed of every random stream (default: the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// Write the results stream (JSON Lines) here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write a Rerun recording of the run here (open it with `rerun FILE`).
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Also record the robot's collision shapes, as a layer the default view hides.
    #[arg(long)]
    rrd_collision: bool,
    /// Stream the run to a running Rerun viewer as it goes (Rerun's gRPC proxy URL; without
    /// a value the default of a viewer started with `rerun`). With `--rrd` too, both get it.
    #[arg(long, num_args = 0..=1, default_missing_value = crate::serve::DEFAULT_VIEWER, value_name = "URL")]
    rerun_connect: Option<String>,
    /// Write the SES database (the seed's tables in SQLite) here, as the run goes: one
    /// transaction per scan, so a run that is killed leaves every scan committed before.
    #[arg(long)]
    db: Option<PathBuf>,
    /// Replace the file given to `--db` if it exists (only an SES database is replaced).
    #[arg(long, requires = "db")]
    db_overwrite: bool,
    /// Write every event the SPMs posted as `[[event]]` entries here, for replay.
    #[arg(long)]
    record_events: Option<PathBuf>,
    /// No progress bar and no summary.
    #[arg(long)]
    quiet: bool,
    /// Run under the invariant checker (twice, to compare the streams) and report what broke,
    /// instead of writing outputs.
    #[arg(long, conflicts_with_all = ["out", "rrd", "rerun_connect", "record_events", "db"])]
    check: bool,
}

/// Arguments of `ses check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scenario files to validate.
    #[arg(required = true)]
    scenarios: Vec<PathBuf>,
}

/// A progress bar over `total` seeds on stderr, when it is a terminal and not `quiet`:
/// how many are done, elapsed and remaining time. `None` otherwise, so that logs stay clean.
pub fn seeds_bar(total: usize, label: &str, quiet: bool) -> Option<indicatif::ProgressBar> {
    (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(total as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} seeds, {elapsed} elapsed, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(label.to_owned());
        bar
    })
}

pub(crate) fn load(path: &Path) -> Result<Scenario, Failure> {
    Scenario::load(path).map_err(|e| Failure::BadInput(e.into()))
}

/// A file written beside its final name and renamed into place only on success, so a
/// failed run leaves nothing half-written under the requested name (the temporary file is
/// removed when this is dropped uncommitted).
pub struct AtomicFile {
    temp: tempfile::TempPath,
    target: PathBuf,
}

impl AtomicFile {
    /// Creates the temporary file in the target's folder.
    pub fn create(target: &Path) -> Result<(Self, File), Failure> {
        let name =
            target.file_name().ok_or_else(|| Failure::BadInput(anyhow!("{}: not a file name", target.display())))?;
        let folder = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let (file, temp) = plain(&mut tempfile::Builder::new(), false)
            .prefix(&format!(".{}.", name.to_string_lossy()))
            .suffix(".partial")
            .tempfile_in(folder)
            .with_context(|| format!("{}: cannot create the output", target.display()))
            .map_err(Failure::BadInput)?
            .into_parts();
        Ok((Self { temp, target: target.to_owned() }, file))
    }

    /// Renames the finished file into place.
    pub fn commit(self) -> Result<(), Failure> {
        let target = self.target;
        self.temp
            .persist(&target)
            .map_err(|e| e.error)
            .with_context(|| format!("{}: cannot move the output into place", target.display()))
            .map_err(Failure::Run)?;
        Ok(())
    }
}

/// A temporary file (or, with `folder`, a folder) with the permissions of one made the
/// ordinary way (0o666, or 0o777 for a folder, less the umask), not tempfile's owner-only
/// default: it becomes the user's output.
pub fn plain<'b, 'p, 's>(
    builder: &'b mut tempfile::Builder<'p, 's>,
    folder: bool,
) -> &'b mut tempfile::Builder<'p, 's> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(if folder { 0o777 } else { 0o666 }));
    }
    #[cfg(not(unix))]
    let _ = folder;
    builder
}

/// Progress on a terminal, the inputs for `--record-events`, the `--rrd` recording.
struct CliObserver {
    bar: Option<indicatif::ProgressBar>,
    recorded: Option<Vec<(f64, EventInput)>>,
    recording: Option<RerunObserver>,
    db: Option<ses_db::DbWriter>,
    quiet: bool,
}

impl CliObserver {
    /// Each of the database writer and the recording, in turn, stopping at the first error.
    fn both(
        &mut self,
        mut db: impl FnMut(&mut ses_db::DbWriter) -> Result<(), ObserverError>,
        mut recording: impl FnMut(&mut RerunObserver) -> Result<(), ObserverError>,
    ) -> Result<(), ObserverError> {
        self.db.as_mut().map_or(Ok(()), &mut db)?;
        self.recording.as_mut().map_or(Ok(()), &mut recording)
    }
}

impl Observer for CliObserver {
    fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        self.both(|d| d.start(ses), |r| r.start(ses))
    }
    fn warning(&mut self, message: &str) {
        if let Some(db) = &mut self.db {
            db.warning(message);
        }
        if !self.quiet {
            errln!("warning: {message}");
        }
    }
    fn input(&mut self, t: f64, input: &EventInput) {
        if let Some(recorded) = &mut self.recorded {
            recorded.push((t, input.clone()));
        }
    }
    fn rejected(&mut self, t: f64, spm: &str, kind: &'static str, reason: &str) {
        if let Some(db) = &mut self.db {
            db.rejected(t, spm, kind, reason);
        }
    }
    fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        self.both(|d| d.event(t, ses, id), |r| r.event(t, ses, id))
    }
    fn purge(&mut self, t: f64, ids: &[EventId]) -> Result<(), ObserverError> {
        self.both(|d| d.purge(t, ids), |r| r.purge(t, ids))
    }
    fn task(&mut self, t: f64, ses: &Ses, name: &str, value: f64) -> Result<(), ObserverError> {
        self.both(|d| d.task(t, ses, name, value), |r| r.task(t, name, value))
    }
    fn scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        self.both(|d| d.scan(t, ses, scan), |r| r.scan(t, ses, scan))
    }
    fn focus_changed(&mut self, t: f64, focus: Option<&ses_core::Focus>) -> Result<(), ObserverError> {
        self.db.as_mut().map_or(Ok(()), |d| d.focus_changed(t, focus))
    }
    fn binding_changed(&mut self, t: f64, binding: Option<&ses_core::Binding>) -> Result<(), ObserverError> {
        self.db.as_mut().map_or(Ok(()), |d| d.binding_changed(t, binding))
    }
    fn world(&mut self, t: f64, sim: &Simulation) -> Result<(), ObserverError> {
        self.both(|d| d.world(t, sim), |r| r.world(t, sim))
    }
    fn progress(&mut self, t: f64, duration: f64) {
        if let Some(bar) = &self.bar {
            bar.set_position((t / duration * 1000.0) as u64);
        }
    }
}

pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let scenario = load(&args.scenario)?;
    let seed = args.seed.unwrap_or(scenario.scenario.seed);
    if args.check {
        return crate::robust::run_checked(&args.scenario, &scenario, seed);
    }
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(1000);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent}% {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(scenario.scenario.name.clone());
        bar
    });
    if args.rrd_collision && args.rrd.is_none() && args.rerun_connect.is_none() {
        return Err(Failure::BadInput(anyhow!("--rrd-collision needs --rrd or --rerun-connect")));
    }
    let recording = match (&args.rrd, &args.rerun_connect) {
        (None, None) => None,
        (path, live) => Some(
            RerunObserver::open(path.as_deref(), live.as_deref())
                .map_err(|e| {
                    Failure::BadInput(match path {
                        Some(p) => anyhow!("{}: {e}", p.display()),
                        None => anyhow!(e),
                    })
                })?
                .with_collision(args.rrd_collision),
        ),
    };
    let db = match &args.db {
        Some(path) => Some(
            // A database that cannot be made is a bad output name, as for `--out`.
            ses_db::DbWriter::create(path, args.db_overwrite, ses_db::RunInfo::of(&scenario, seed))
                .map_err(|e| Failure::BadInput(anyhow!(e)))?,
        ),
        None => None,
    };
    let recorded = args.record_events.as_ref().map(|_| Vec::new());
    let mut observer = CliObserver { bar, recorded, recording, db, quiet: args.quiet };
    let ran = match &args.out {
        Some(path) => AtomicFile::create(path).and_then(|(file, handle)| {
            let summary = runner::run(&scenario, seed, None, handle, &mut observer)
                .map_err(|e| run_failure(&args.scenario, e))?;
            file.commit()?;
            Ok(summary)
        }),
        None => runner::run(&scenario, seed, None, std::io::sink(), &mut observer)
            .map_err(|e| run_failure(&args.scenario, e)),
    };
    // The database is the run's journal: kept whether the run succeeded or not, and marked.
    let summary = match (ran, observer.db.take()) {
        (Ok(summary), Some(db)) => {
            db.finish(&summary).map_err(db_failure)?;
            summary
        }
        (Ok(summary), None) => summary,
        (Err(e), Some(db)) => {
            let reason = match &e {
                Failure::BadInput(e) | Failure::Run(e) => format!("{e:#}"),
            };
            // The run's error is the one to report; a writer that cannot record it (it is
            // what stopped the run: a full disk) says so beside it.
            if let Err(db_err) = db.fail(&reason) {
                eprintln!("warning: {db_err}");
            }
            return Err(e);
        }
        (Err(e), None) => return Err(e),
    };
    if let Some(bar) = &observer.bar {
        bar.finish_and_clear();
    }
    if let Some(recording) = observer.recording.take() {
        recording.finish().map_err(|e| Failure::Run(anyhow!(e)))?;
    }
    if let (Some(path), Some(recorded)) = (&args.record_events, &observer.recorded) {
        let (file, mut handle) = AtomicFile::create(path)?;
        write_recorded(&mut handle, &scenario, recorded).map_err(|e| Failure::Run(e.into()))?;
        drop(handle);
        file.commit()?;
    }
    if !args.quiet {
        print_summary(&summary);
    }
    Ok(())
}

/// A database error as the command line reports it: a file that is in the way or not ours is
/// bad input (exit 2); a failure to write is a failed run.
pub(crate) fn db_failure(e: ses_db::DbError) -> Failure {
    if e.is_bad_input() { Failure::BadInput(anyhow!(e)) } else { Failure::Run(anyhow!(e)) }
}

/// A run's error as the command line reports it: a world that cannot be set up (a missing
/// URDF, a sensor on a link that does not exist) is bad input; anything else failed the run.
fn run_failure(path: &Path, e: runner::RunError) -> Failure {
    let error = anyhow!("{}: {e}", path.display());
    match e {
        runner::RunError::Setup(_) | runner::RunError::Options(_) => Failure::BadInput(error),
        _ => Failure::Run(error),
    }
}

fn print_summary(s: &RunSummary) {
    let c = &s.counts;
    outln!(
        "{}: seed {}, {:.1} s simulated in {:.3} s ({:.0}x real time)",
        s.scenario,
        s.seed,
        s.sim_secs,
        s.wall_clock_secs,
        s.sim_secs / s.wall_clock_secs.max(1e-9)
    );
    let w = &s.wall;
    let share = |x: f64| 100.0 * x / s.wall_clock_secs.max(1e-12);
    outln!(
        "  wall clock: physics {:.0} %, SPMs {:.0} %, SES {:.0} %, output and observers {:.0} %",
        share(w.physics_secs),
        share(w.spm_secs),
        share(w.ses_secs),
        share(w.output_secs)
    );
    outln!(
        "  events {}  rejected {}  purged {}  focus changes {}  bindings {}  task changes {}  scans {}",
        c.events,
        c.rejected,
        c.purged,
        c.foa_changes,
        c.bindings,
        c.task_changes,
        c.scans
    );
}

/// Writes a scenario that replays the recorded inputs with the same options and tasks.
fn write_recorded(out: &mut impl Write, scenario: &Scenario, recorded: &[(f64, EventInput)]) -> std::io::Result<()> {
    let text = std::fs::read_to_string(&scenario.path)?;
    // Keep everything but the simulated world and the replayed events of the original.
    writeln!(out, "# Events recorded from {} by `ses run --record-events`.", scenario.path.display())?;
    let mut skipping = false;
    for line in text.lines() {
        let header = line.trim_start();
        if header.starts_with('[') {
            skipping = header.starts_with("[[event]]")
                || header.starts_with("[[source")
                || header.starts_with("[robot")
                || header.starts_with("[[robot");
        }
        if !skipping {
            writeln!(out, "{line}")?;
        }
    }
    for (t, e) in recorded {
        ses_sim::scenario::write_replay_event(out, *t, e)?;
    }
    Ok(())
}

pub fn check(args: &CheckArgs) -> Result<(), Failure> {
    let mut failed = 0;
    for path in &args.scenarios {
        // A world is built too (robot, sensor mounts, sources) without being run.
        let checked = Scenario::load(path).map_err(anyhow::Error::from).and_then(|s| {
            if s.robot.is_some() || !s.sources.is_empty() {
                let sim = ses_sim::sim::Simulation::new(&s, s.scenario.seed)
                    .map_err(|e| anyhow!("{}: {e}", path.display()))?;
                for warning in sim.warnings() {
                    errln!("warning: {}: {warning}", path.display());
                }
            }
            Ok(s)
        });
        match checked {
            Ok(s) => outln!("ok: {} ({}, {} s)", path.display(), s.scenario.name, s.scenario.duration),
            Err(e) => {
                errln!("error: {e}");
                failed += 1;
            }
        }
    }
    if failed > 0 {
        return Err(Failure::BadInput(anyhow!("{failed} of {} scenario files are invalid", args.scenarios.len())));
    }
    Ok(())
}

pub(crate) fn parse_seeds(text: &str) -> Result<Vec<u64>, Failure> {
    let bad = || Failure::BadInput(anyhow!("--seeds {text}: expected A..B or A..=B with whole numbers A <= B"));
    let (a, b, inclusive) = if let Some((a, b)) = text.split_once("..=") {
        (a, b, true)
    } else if let Some((a, b)) = text.split_once("..") {
        (a, b, false)
    } else {
        return Err(bad());
    };
    let a: u64 = a.trim().parse().map_err(|_| bad())?;
    let b: u64 = b.trim().parse().map_err(|_| bad())?;
    let end = if inclusive { b.checked_add(1).ok_or_else(bad)? } else { b };
    if end < a {
        return Err(bad());
    }
    Ok((a..end).collect())
}
