//! `ses report`: runs the seed's experiments and writes the report folder.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::anyhow;

use crate::Failure;

/// Arguments of `ses report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The folder to write `report.md`, `report.json` and the plots into.
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// At most this many randomised trials of each kind (default: the full counts).
    #[arg(long)]
    trials: Option<usize>,
    /// Seed of every trial.
    #[arg(long, default_value_t = 2004)]
    seed: u64,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// No progress bar (there is none when stderr is not a terminal either).
    #[arg(long)]
    quiet: bool,
}

/// A sibling of `out` for the report being written, so that a failure leaves `out` as it was.
fn staging(out: &Path, what: &str) -> Result<PathBuf, Failure> {
    let name =
        out.file_name().ok_or_else(|| Failure::BadInput(anyhow!("--out {}: not a folder name", out.display())))?;
    let mut staged = std::ffi::OsString::from(".");
    staged.push(name);
    staged.push(format!(".{what}-{}", std::process::id()));
    Ok(out.with_file_name(staged))
}

pub fn run(args: &ReportArgs) -> Result<(), Failure> {
    let out = &args.out;
    if out.exists() && !(out.is_dir() && (out.join("report.md").exists() || is_empty_dir(out))) {
        return Err(Failure::BadInput(anyhow!(
            "--out {}: exists and is not a report folder (no report.md); refusing to replace it",
            out.display()
        )));
    }
    if args.trials == Some(0) {
        return Err(Failure::BadInput(anyhow!("--trials 0: expected at least 1")));
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| Failure::BadInput(anyhow!("{}: cannot create the folder: {e}", parent.display())))?;
    }
    let mut options = match args.trials {
        Some(n) => ses_report::ReportOptions::reduced(n),
        None => ses_report::ReportOptions::default(),
    };
    options.seed = args.seed;
    options.jobs = args.jobs.unwrap_or(0);
    let start = Instant::now();
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(ses_report::EXPERIMENTS as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg:24} [{bar:40}] {pos}/{len} experiments, {elapsed} elapsed, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let report = ses_report::run_with_progress(&options, &mut |done, _, next| {
        if let Some(bar) = &bar {
            bar.set_position(done as u64);
            bar.set_message(next.to_owned());
        }
    })
    .map_err(|e| Failure::Run(e.into()))?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    // Written into a temporary folder beside the target (removed if anything fails before
    // it is moved into place).
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = out.file_name().map_or_else(|| "report".into(), |n| n.to_string_lossy().into_owned());
    let staging_dir = crate::scenario_cmds::plain(&mut tempfile::Builder::new(), true)
        .prefix(&format!(".{name}.partial"))
        .tempdir_in(parent)
        .map_err(|e| {
            Failure::Run(anyhow!("{}: cannot create a folder to write the report in: {e}", parent.display()))
        })?;
    ses_report::write(&report, staging_dir.path()).map_err(|e| Failure::Run(e.into()))?;
    let staged = staging_dir.keep();
    // Swap the finished folder into place; an old report is moved aside first and removed
    // only once the new one is there.
    let old = staging(out, "old")?;
    let had_old = out.exists();
    if had_old {
        std::fs::rename(out, &old).map_err(|e| Failure::Run(anyhow!("{}: cannot replace it: {e}", out.display())))?;
    }
    if let Err(e) = std::fs::rename(&staged, out) {
        if had_old {
            let _ = std::fs::rename(&old, out);
        }
        let _ = std::fs::remove_dir_all(&staged);
        return Err(Failure::Run(anyhow!("{}: cannot move the report into place: {e}", out.display())));
    }
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    outln!("report written to {} in {:.1} s", out.display(), start.elapsed().as_secs_f64());
    for (name, secs) in &report.timings_secs {
        outln!("  {name:<24} {secs:>7.1} s");
    }
    Ok(())
}

fn is_empty_dir(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_none())
}
