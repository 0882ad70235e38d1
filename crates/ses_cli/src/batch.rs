//! `ses batch`: one scenario over many seeds and a parameter grid, on one machine or cut into
//! shards for a cluster's job array, and `ses batch merge` putting the shards back together.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, anyhow};
use serde::{Deserialize, Serialize};
use ses_core::Dome;
use ses_sim::results::Counts;
use ses_sim::runner::{self, NoObserver};
use ses_sim::scenario::Scenario;
use ses_sim::sweep::{Grid, Shard, Trial, trials};

use crate::Failure;
use crate::scenario_cmds::{AtomicFile, load, parse_seeds, seeds_bar};

/// Arguments of `ses batch`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BatchArgs {
    #[command(subcommand)]
    command: Option<BatchCommand>,
    /// The scenario file (TOML); leave out with `--generate`.
    #[arg(required_unless_present = "generate")]
    scenario: Option<PathBuf>,
    /// Seeds as `A..B` (B excluded) or `A..=B`.
    #[arg(long, required = true)]
    seeds: Option<String>,
    /// Runs at once (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Write `seed-N.jsonl` for every seed into this folder (`point-P/seed-N.jsonl` with
    /// `--grid`), and the outcomes as `batch.json` (`batch-shard-I-of-N.json` with `--shard`).
    #[arg(long, conflicts_with_all = ["check", "generate"])]
    out: Option<PathBuf>,
    /// A parameter grid (TOML, `[grid]` with `"field" = [values]` lines, e.g.
    /// `"binding.t_b" = [1.0, 3.0]`): every combination runs for every seed.
    #[arg(long, conflicts_with_all = ["check", "generate"])]
    grid: Option<PathBuf>,
    /// Run only the I-th of N deterministic slices of the trials (I from 0), e.g.
    /// `--shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"`; needs `--out`. Combine the
    /// shards with `ses batch merge`.
    #[arg(long, requires = "out", conflicts_with_all = ["check", "generate"])]
    shard: Option<Shard>,
    /// Run every seed under the invariant checker (see `ses run --check`).
    #[arg(long)]
    check: bool,
    /// Generate a random scenario with faults for every seed (see `ses generate`) and check it.
    #[arg(long, conflicts_with = "scenario")]
    generate: bool,
    /// With `--generate`: ISAC's URDF (default robots/isac.urdf in the working directory or
    /// in the source tree `ses` was built from; `none` for
    /// replay-only scenarios).
    #[arg(long, requires = "generate")]
    robot: Option<PathBuf>,
    /// With `--generate`: a simulated day at high event rates per seed (the long soak).
    #[arg(long, requires = "generate")]
    soak: bool,
    /// No progress bar (there is none when stderr is not a terminal either).
    #[arg(long)]
    quiet: bool,
}

/// `ses batch merge`.
#[derive(Debug, clap::Subcommand)]
enum BatchCommand {
    /// Combine the outputs of the shards of one batch (`--shard I/N`) into the statistics the
    /// batch run on one machine prints.
    Merge {
        /// Folders given to `--out` (every `batch*.json` in them is read), or the files.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
    },
}

/// The outcomes a batch (or one shard of it) writes, and `merge` reads.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct BatchFile {
    /// `ses-batch/1`.
    format: String,
    /// The scenario's name.
    scenario: String,
    /// The scenario file, as given.
    scenario_path: String,
    /// SHA-256 of the scenario (as TOML, defaults written out), the grid and the seeds: the
    /// shards of one batch share it.
    digest: String,
    /// The seeds, in order.
    seeds: Vec<u64>,
    /// The grid's axes: `[field, [values]]`.
    grid: Vec<(String, Vec<toml::Value>)>,
    /// The grid's point labels, `field = value, ...`.
    points: Vec<String>,
    /// Which slice this file holds.
    shard_index: u32,
    /// Of how many.
    shard_count: u32,
    /// The trials run, in trial order.
    trials: Vec<TrialRecord>,
}

const FORMAT: &str = "ses-batch/1";

/// One trial's outcome.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct TrialRecord {
    index: usize,
    point: usize,
    seed: u64,
    /// The closing counts, `None` when the run failed.
    counts: Option<Counts>,
    wall_clock_secs: f64,
    error: Option<String>,
}

pub fn batch(args: &BatchArgs) -> Result<(), Failure> {
    if let Some(BatchCommand::Merge { paths }) = &args.command {
        return merge(paths);
    }
    let seeds_text = args.seeds.as_deref().ok_or_else(|| Failure::BadInput(anyhow!("--seeds is required")))?;
    let seeds = parse_seeds(seeds_text)?;
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from)).max(1);
    if args.generate || args.check {
        let generate = args
            .generate
            .then(|| crate::robust::generate_options(args.robot.as_deref(), args.soak, false))
            .transpose()?;
        if generate.as_ref().is_some_and(|g| g.is_soak() && g.robot_urdf.is_none()) {
            return Err(Failure::BadInput(anyhow!("--soak needs a robot: give --robot robots/isac.urdf")));
        }
        let robot_arg = args.robot.as_ref().map_or(String::new(), |r| format!(" --robot {}", r.display()));
        let bar = seeds_bar(seeds.len(), if args.generate { "robustness" } else { "checking" }, args.quiet);
        let outcome = crate::robust::batch(args.scenario.as_deref(), generate, &seeds, jobs, &robot_arg, bar.as_ref());
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        return outcome;
    }
    let scenario_path = args.scenario.as_deref().ok_or_else(|| Failure::BadInput(anyhow!("no scenario given")))?;
    let base = load(scenario_path)?;
    let grid = args.grid.as_deref().map(Grid::load).transpose().map_err(|e| Failure::BadInput(e.into()))?;
    let grid = grid.unwrap_or_default();
    // Every point is checked before anything runs: a typo in the grid fails at once, not
    // after hours on a cluster.
    let scenarios = grid.scenarios(&base).map_err(|e| Failure::BadInput(e.into()))?;
    let points = grid.points();
    let shard = args.shard.unwrap_or_default();
    let all = trials(points.len(), &seeds);
    let mine = shard.select(&all);
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the output folder", dir.display()))
            .map_err(Failure::BadInput)?;
    }
    // One dome per frequency, shared by every point that has it.
    let mut by_frequency: std::collections::BTreeMap<u32, Arc<Dome>> = std::collections::BTreeMap::new();
    let mut domes = Vec::with_capacity(scenarios.len());
    for s in &scenarios {
        let frequency = s.ses.frequency;
        let dome = match by_frequency.get(&frequency.get()) {
            Some(dome) => Arc::clone(dome),
            None => {
                let dome =
                    Arc::new(Dome::new(frequency).map_err(|e| Failure::BadInput(anyhow!("ses.frequency: {e}")))?);
                by_frequency.insert(frequency.get(), Arc::clone(&dome));
                dome
            }
        };
        domes.push(dome);
    }
    let with_grid = !grid.axes.is_empty();
    let bar = seeds_bar(mine.len(), &base.scenario.name, args.quiet);
    let records = ses_sim::par::par_map(mine.len(), jobs, |k| {
        let trial = mine[k];
        let stream = args.out.as_ref().map(|dir| {
            if with_grid {
                dir.join(format!("point-{}", trial.point)).join(format!("seed-{}.jsonl", trial.seed))
            } else {
                dir.join(format!("seed-{}.jsonl", trial.seed))
            }
        });
        let record = run_one(trial, &scenarios[trial.point], &domes[trial.point], stream.as_deref());
        if let Some(bar) = &bar {
            bar.inc(1);
        }
        record
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let file = BatchFile {
        format: FORMAT.into(),
        scenario: base.scenario.name.clone(),
        scenario_path: scenario_path.display().to_string(),
        digest: digest(&base, &grid, &seeds),
        seeds,
        grid: grid.axes.clone(),
        points: points.iter().map(ses_sim::sweep::Point::label).collect(),
        shard_index: shard.index,
        shard_count: shard.count,
        trials: records,
    };
    if let Some(dir) = &args.out {
        let name = if shard.count == 1 {
            "batch.json".to_owned()
        } else {
            format!("batch-shard-{}-of-{}.json", shard.index, shard.count)
        };
        write_json(&dir.join(name), &file)?;
    }
    if shard.count > 1 {
        outln!("shard {shard} of the batch: {} of {} trials", file.trials.len(), all.len());
    }
    report(&file, &file.trials)
}

/// Runs one trial; a failure (or a panic) is recorded, not propagated: the other trials go on.
fn run_one(trial: Trial, scenario: &Scenario, dome: &Arc<Dome>, stream: Option<&Path>) -> TrialRecord {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match stream {
        Some(path) => {
            if let Some(folder) = path.parent() {
                std::fs::create_dir_all(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
            }
            let (file, handle) = AtomicFile::create(path).map_err(|e| format!("{e:?}"))?;
            let summary = runner::run(scenario, trial.seed, Some(Arc::clone(dome)), handle, &mut NoObserver)
                .map_err(|e| e.to_string())?;
            file.commit().map_err(|e| format!("{e:?}"))?;
            Ok(summary)
        }
        None => runner::run(scenario, trial.seed, Some(Arc::clone(dome)), std::io::sink(), &mut NoObserver)
            .map_err(|e| e.to_string()),
    }));
    let outcome = outcome.unwrap_or_else(|_| Err("panicked".into()));
    let (counts, wall_clock_secs, error) = match outcome {
        Ok(s) => (Some(s.counts), s.wall_clock_secs, None),
        Err(e) => (None, 0.0, Some(e)),
    };
    TrialRecord { index: trial.index, point: trial.point, seed: trial.seed, counts, wall_clock_secs, error }
}

/// What identifies a batch: its scenario (defaults written out, so an edit shows), grid and
/// seeds.
fn digest(scenario: &Scenario, grid: &Grid, seeds: &[u64]) -> String {
    use sha2::{Digest, Sha256};
    let mut hash = Sha256::new();
    hash.update(scenario.to_toml().as_bytes());
    hash.update(serde_json::to_vec(&grid.axes).unwrap_or_default());
    hash.update(serde_json::to_vec(seeds).unwrap_or_default());
    format!("{:x}", hash.finalize())
}

fn write_json(path: &Path, file: &BatchFile) -> Result<(), Failure> {
    let (atomic, mut handle) = AtomicFile::create(path)?;
    serde_json::to_writer_pretty(&mut handle, file)
        .map_err(std::io::Error::from)
        .and_then(|()| std::io::Write::write_all(&mut handle, b"\n"))
        .with_context(|| format!("{}: cannot write the batch's outcomes", path.display()))
        .map_err(Failure::Run)?;
    atomic.commit()
}

/// `ses batch merge`: reads the shards' files, checks that they are the shards of one batch,
/// each once and none missing, and prints what the unsharded batch prints.
fn merge(paths: &[PathBuf]) -> Result<(), Failure> {
    let bad = |e: anyhow::Error| Failure::BadInput(e);
    let mut files = Vec::new();
    for path in paths {
        if path.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(path)
                .with_context(|| format!("{}: cannot read the folder", path.display()))
                .map_err(bad)?
                .filter_map(|entry| entry.ok().map(|e| e.path()))
                .filter(|p| {
                    let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                    name.starts_with("batch") && name.ends_with(".json")
                })
                .collect();
            if found.is_empty() {
                return Err(bad(anyhow!("{}: no batch*.json in this folder (was it given to --out?)", path.display())));
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(path.clone());
        }
    }
    let mut shards: Vec<(PathBuf, BatchFile)> = Vec::with_capacity(files.len());
    for path in files {
        let text =
            std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display())).map_err(bad)?;
        let file: BatchFile = serde_json::from_str(&text)
            .with_context(|| format!("{}: not the outcomes of `ses batch --out`", path.display()))
            .map_err(bad)?;
        if file.format != FORMAT {
            return Err(bad(anyhow!("{}: format `{}`: expected `{FORMAT}`", path.display(), file.format)));
        }
        shards.push((path, file));
    }
    let (first_path, first) = &shards[0];
    let mut seen: std::collections::BTreeMap<u32, &Path> = std::collections::BTreeMap::new();
    for (path, file) in &shards {
        if file.digest != first.digest || file.shard_count != first.shard_count {
            return Err(bad(anyhow!(
                "{} and {} are from different batches (scenario, grid, seeds or shard count differ)",
                first_path.display(),
                path.display()
            )));
        }
        if file.shard_index >= file.shard_count {
            return Err(bad(anyhow!("{}: shard {} of {}", path.display(), file.shard_index, file.shard_count)));
        }
        if let Some(other) = seen.insert(file.shard_index, path) {
            return Err(bad(anyhow!(
                "shard {}/{} is given twice: {} and {}",
                file.shard_index,
                file.shard_count,
                other.display(),
                path.display()
            )));
        }
    }
    if seen.len() != first.shard_count as usize {
        // Named up to a point: a count edited to billions must not list them all.
        let missing: Vec<String> = (0..first.shard_count)
            .filter(|i| !seen.contains_key(i))
            .take(20)
            .map(|i| format!("{i}/{}", first.shard_count))
            .collect();
        let more = first.shard_count as usize - seen.len() - missing.len();
        let more = if more > 0 { format!(" and {more} more") } else { String::new() };
        return Err(bad(anyhow!("missing shards: {}{more} (run them, or give their folders)", missing.join(", "))));
    }
    let mut records: Vec<TrialRecord> = shards.iter().flat_map(|(_, f)| f.trials.iter().cloned()).collect();
    records.sort_by_key(|r| r.index);
    let expected = trials(first.points.len(), &first.seeds);
    let complete = records.len() == expected.len()
        && records.iter().zip(&expected).all(|(r, t)| r.index == t.index && r.point == t.point && r.seed == t.seed);
    if !complete {
        return Err(bad(anyhow!(
            "the shards hold {} trials where the batch has {}: a file was edited or truncated",
            records.len(),
            expected.len()
        )));
    }
    report(first, &records)
}

/// Prints the statistics of `records` point by point, the failures on stderr; fails when any
/// trial failed.
fn report(batch: &BatchFile, records: &[TrialRecord]) -> Result<(), Failure> {
    let mut failed = Vec::new();
    for (point, label) in batch.points.iter().enumerate() {
        let counts: Vec<(Counts, f64)> = records
            .iter()
            .filter(|r| r.point == point)
            .filter_map(|r| r.counts.map(|c| (c, r.wall_clock_secs)))
            .collect();
        if counts.is_empty() && records.iter().all(|r| r.point != point) {
            continue;
        }
        let title =
            if batch.grid.is_empty() { batch.scenario.clone() } else { format!("{} [{label}]", batch.scenario) };
        print_summary(&title, &counts);
    }
    for r in records {
        if let Some(e) = &r.error {
            let label = batch.points.get(r.point).map_or("", String::as_str);
            if batch.grid.is_empty() {
                errln!("seed {} failed: {e}", r.seed);
                errln!("  reproduce: ses run {} --seed {}", batch.scenario_path, r.seed);
                failed.push(format!("seed {}", r.seed));
            } else {
                errln!("grid point {} ({label}), seed {} failed: {e}", r.point, r.seed);
                errln!("  reproduce: ses run {} --seed {} with {label}", batch.scenario_path, r.seed);
                failed.push(format!("point {} seed {}", r.point, r.seed));
            }
        }
    }
    if !failed.is_empty() {
        return Err(Failure::Run(anyhow!("{} of {} runs failed: {}", failed.len(), records.len(), failed.join(", "))));
    }
    Ok(())
}

fn print_summary(title: &str, runs: &[(Counts, f64)]) {
    if runs.is_empty() {
        outln!("{title}: 0 seeds (every run failed)");
        return;
    }
    let n = runs.len() as f64;
    let stat = |f: &dyn Fn(&(Counts, f64)) -> f64| -> (f64, f64, f64) {
        let values: Vec<f64> = runs.iter().map(f).collect();
        let mean = values.iter().sum::<f64>() / n;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (mean, min, max)
    };
    outln!("{title}: {} seeds", runs.len());
    outln!("  {:<14} {:>10} {:>10} {:>10}", "", "mean", "min", "max");
    type Column<'a> = (&'a str, &'a dyn Fn(&(Counts, f64)) -> f64);
    let rows: [Column<'_>; 6] = [
        ("events", &|(c, _)| c.events as f64),
        ("rejected", &|(c, _)| c.rejected as f64),
        ("focus changes", &|(c, _)| c.foa_changes as f64),
        ("bindings", &|(c, _)| c.bindings as f64),
        ("purged", &|(c, _)| c.purged as f64),
        ("wall clock s", &|(_, w)| *w),
    ];
    for (label, f) in rows {
        let (mean, min, max) = stat(f);
        outln!("  {label:<14} {mean:>10.2} {min:>10.2} {max:>10.2}");
    }
}
