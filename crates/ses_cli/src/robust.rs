//! `ses generate` and the randomized robustness batch (`ses batch --generate`): random
//! scenarios with faults, run under the invariant checker, with the command that reproduces
//! a failing seed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use ses_sim::robustness::{self, CheckOptions, GenerateOptions, Outcome};
use ses_sim::scenario::Scenario;

use crate::Failure;
use crate::scenario_cmds::AtomicFile;

/// Arguments of `ses generate`.
#[derive(Debug, clap::Args)]
pub struct GenerateArgs {
    /// The generator's seed.
    #[arg(long)]
    seed: u64,
    /// Write the scenario here (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// ISAC's URDF, for scenarios with a simulated robot (default: robots/isac.urdf in the
    /// working directory or in the source tree `ses` was built from, with a warning when
    /// neither exists; `--robot none` generates replay-only scenarios).
    #[arg(long)]
    robot: Option<PathBuf>,
    /// A simulated day at high event rates instead of a short run.
    #[arg(long)]
    soak: bool,
    /// No faults.
    #[arg(long)]
    no_faults: bool,
}

/// ISAC's URDF: `robots/isac.urdf` under the working directory, else in the source tree this
/// binary was built from (so that `ses batch --generate` run from elsewhere still simulates
/// the robot), else none.
fn default_robot() -> Option<PathBuf> {
    let built_from = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/isac.urdf");
    [PathBuf::from("robots/isac.urdf"), built_from].into_iter().find(|p| p.exists())
}

/// The generator's options from the command line.
pub fn generate_options(robot: Option<&Path>, soak: bool, no_faults: bool) -> Result<GenerateOptions, Failure> {
    let robot = match robot {
        Some(p) if p == Path::new("none") => None,
        Some(p) => Some(p.to_owned()),
        None => {
            let found = default_robot();
            if found.is_none() {
                errln!(
                    "warning: no robot: robots/isac.urdf is neither in {} nor in the tree this `ses` was built \
                     from; generating replay-only scenarios (give --robot PATH, or --robot none to say so)",
                    std::env::current_dir()
                        .map_or_else(|_| "the working directory".into(), |d| d.display().to_string())
                );
            }
            found
        }
    };
    let robot_urdf = robot
        .map(|p| p.canonicalize().with_context(|| format!("--robot {}: cannot find the URDF", p.display())))
        .transpose()
        .map_err(Failure::BadInput)?;
    let mut options = GenerateOptions { robot_urdf, faults: !no_faults, ..GenerateOptions::default() };
    if soak {
        options = GenerateOptions::soak(options.robot_urdf);
    }
    Ok(options)
}

pub fn generate(args: &GenerateArgs) -> Result<(), Failure> {
    let options = generate_options(args.robot.as_deref(), args.soak, args.no_faults)?;
    let generated = robustness::generate(args.seed, &options);
    match &args.out {
        Some(path) => {
            let (file, mut handle) = AtomicFile::create(path)?;
            std::io::Write::write_all(&mut handle, generated.text.as_bytes())
                .with_context(|| format!("{}: cannot write", path.display()))
                .map_err(Failure::Run)?;
            drop(handle);
            file.commit()?;
        }
        None => out!("{}", generated.text),
    }
    Ok(())
}

/// A scenario for a seed, with the faults the generator put in it.
type Seeded = Result<(Scenario, Vec<(&'static str, u64)>), String>;

/// One seed of the robustness batch.
struct SeedResult {
    outcome: Outcome,
    faults: Vec<(&'static str, u64)>,
}

/// Checks the seeds in parallel; returns the outcomes in seed order.
fn check_seeds(
    seeds: &[u64],
    jobs: usize,
    scenario_for: &(dyn Fn(u64) -> Seeded + Sync),
    options: CheckOptions,
    bar: Option<&indicatif::ProgressBar>,
) -> Vec<(u64, Result<SeedResult, String>)> {
    ses_sim::par::par_map(seeds.len(), jobs, |k| {
        let seed = seeds[k];
        // check_scenario catches the run's panics; this catches the generator's.
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| scenario_for(seed)))
            .unwrap_or_else(|_| Err("the generator panicked".into()))
            .map(|(scenario, faults)| SeedResult {
                outcome: robustness::check_scenario(&scenario, seed, None, options),
                faults,
            });
        if let Some(bar) = bar {
            bar.inc(1);
        }
        (seed, result)
    })
}

/// `ses batch --check` (a scenario file) or `ses batch --generate` (random scenarios).
pub fn batch(
    scenario: Option<&Path>,
    generate: Option<GenerateOptions>,
    seeds: &[u64],
    jobs: usize,
    robot_arg: &str,
    bar: Option<&indicatif::ProgressBar>,
) -> Result<(), Failure> {
    let options = CheckOptions {
        from_scratch_probability: if generate.as_ref().is_some_and(GenerateOptions::is_soak) { 0.001 } else { 0.05 },
        determinism: true,
    };
    let loaded = scenario.map(Scenario::load).transpose().map_err(|e| Failure::BadInput(e.into()))?;
    let scenario_for = |seed: u64| -> Seeded {
        match (&generate, &loaded) {
            (Some(g), _) => {
                let generated = robustness::generate(seed, g);
                let s = generated.scenario(seed).map_err(|e| format!("generator wrote an invalid scenario: {e}"))?;
                Ok((s, generated.faults))
            }
            (None, Some(s)) => Ok((s.clone(), Vec::new())),
            (None, None) => Err("no scenario".into()),
        }
    };
    let results = check_seeds(seeds, jobs, &scenario_for, options, bar);
    let mut faults: BTreeMap<&'static str, u64> = BTreeMap::new();
    let mut checks: BTreeMap<&'static str, u64> = BTreeMap::new();
    let (mut failed, mut events, mut rejected, mut inputs) = (Vec::new(), 0u64, 0u64, 0u64);
    for (seed, result) in &results {
        let reproduce = match (&generate, scenario) {
            (Some(g), _) => format!(
                "ses generate --seed {seed}{}{} --out random-{seed}.toml && ses run random-{seed}.toml --check",
                robot_arg,
                if g.is_soak() {
                    " --soak"
                } else if g.faults {
                    ""
                } else {
                    " --no-faults"
                },
            ),
            (None, Some(path)) => format!("ses run {} --seed {seed} --check", path.display()),
            (None, None) => String::new(),
        };
        match result {
            Ok(r) => {
                for (kind, n) in &r.faults {
                    *faults.entry(kind).or_default() += n;
                }
                for (name, n) in &r.outcome.checks {
                    *checks.entry(name).or_default() += n;
                }
                events += r.outcome.counts.events;
                rejected += r.outcome.counts.rejected;
                inputs += r.outcome.inputs;
                if !r.outcome.ok() {
                    errln!("seed {seed}: {} invariant checks failed", r.outcome.violation_count);
                    for v in &r.outcome.violations {
                        errln!("  {v}");
                    }
                    errln!("  reproduce: {reproduce}");
                    failed.push(*seed);
                }
            }
            Err(e) => {
                errln!("seed {seed}: {e}\n  reproduce: {reproduce}");
                failed.push(*seed);
            }
        }
    }
    outln!(
        "robustness: {} seeds, {inputs} inputs ({events} events, {rejected} rejected), {} invariant checks, {} failing seeds",
        results.len(),
        checks.values().sum::<u64>(),
        failed.len()
    );
    if !faults.is_empty() {
        outln!("  faults injected:");
        for (kind, n) in &faults {
            outln!("    {kind:<24} {n:>10}");
        }
    }
    outln!("  invariant checks:");
    for (name, n) in &checks {
        outln!("    {name:<40} {n:>10}");
    }
    if !failed.is_empty() {
        return Err(Failure::Run(anyhow!("{} of {} seeds broke an invariant: {failed:?}", failed.len(), seeds.len())));
    }
    Ok(())
}

/// `ses run --check`: one scenario and seed under the invariant checker.
pub fn run_checked(path: &Path, scenario: &Scenario, seed: u64) -> Result<(), Failure> {
    let outcome = robustness::check_scenario(scenario, seed, None, CheckOptions::default());
    outln!(
        "{}: seed {seed}, {} inputs, {} events, {} rejected, {} invariant checks, {} failed",
        scenario.scenario.name,
        outcome.inputs,
        outcome.counts.events,
        outcome.counts.rejected,
        outcome.total_checks(),
        outcome.violation_count
    );
    for v in &outcome.violations {
        errln!("  {v}");
    }
    if outcome.ok() {
        Ok(())
    } else {
        Err(Failure::Run(anyhow!("{}: {} invariant checks failed", path.display(), outcome.violation_count)))
    }
}
