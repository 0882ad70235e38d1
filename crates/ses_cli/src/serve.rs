//! `ses serve`: the SES as a live service on Zenoh (crate `ses_serve`).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::anyhow;
use ses_sim::runner::NoObserver;

use crate::Failure;

/// Where the service's time comes from.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ClockArg {
    /// The system clock (Unix seconds); scans at `scan_hz`.
    System,
    /// The `t` of the events put: deterministic, as a replay.
    Events,
}

/// Arguments of `ses serve`.
/// Where `--rerun-connect` streams without a value: a viewer started with `rerun`.
pub const DEFAULT_VIEWER: &str = "rerun+http://127.0.0.1:9876/proxy";

#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// The robot's name: the key space is `ses/<name>/...`.
    #[arg(long, default_value = "ses")]
    name: String,
    /// Where time comes from.
    #[arg(long, value_enum, default_value = "system")]
    clock: ClockArg,
    /// Zenoh endpoint to listen on (repeatable; default tcp/127.0.0.1:7447).
    #[arg(long)]
    listen: Vec<String>,
    /// Zenoh endpoint to connect to, e.g. a router (repeatable).
    #[arg(long)]
    connect: Vec<String>,
    /// Zenoh's own JSON5 config file (routers, TLS, access control).
    #[arg(long)]
    zenoh_config: Option<PathBuf>,
    /// A scenario whose [ses], [binding] and [[task]] sections configure the service.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// The SES database as the service's journal: every registration committed before it is
    /// published; an existing file is continued (the SES restored from it).
    #[arg(long)]
    db: Option<PathBuf>,
    /// Record the service's SES as a Rerun recording here (as `ses run --rrd` does).
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Stream the service's SES to a running Rerun viewer as it goes (Rerun's gRPC proxy
    /// URL; without a value the default of a viewer started with `rerun`). With `--rrd`
    /// too, both get it.
    #[arg(long, num_args = 0..=1, default_missing_value = DEFAULT_VIEWER, value_name = "URL")]
    rerun_connect: Option<String>,
    /// Also write the results stream here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Largest event payload accepted, bytes.
    #[arg(long, default_value_t = 64 * 1024)]
    max_payload: usize,
    /// Under the system clock, refuse events stamped more than this many seconds ahead.
    #[arg(long, default_value_t = 1.0)]
    future_skew: f64,
    /// Inputs queued before new ones are dropped and counted (`dropped` lines).
    #[arg(long, default_value_t = 65_536)]
    queue: usize,
    /// No start-up and shutdown messages.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: &ServeArgs) -> Result<(), Failure> {
    let scenario = match &args.scenario {
        Some(path) => Some(crate::scenario_cmds::load(path)?),
        None => None,
    };
    if !(args.future_skew.is_finite() && args.future_skew >= 0.0) {
        return Err(Failure::BadInput(anyhow!("--future-skew {}: expected seconds >= 0", args.future_skew)));
    }
    let options = ses_serve::ServeOptions {
        name: args.name.clone(),
        clock: match args.clock {
            ClockArg::System => ses_serve::Clock::System,
            ClockArg::Events => ses_serve::Clock::Events,
        },
        listen: args.listen.clone(),
        connect: args.connect.clone(),
        zenoh_config: args.zenoh_config.clone(),
        scenario,
        max_payload: args.max_payload,
        future_skew_secs: args.future_skew,
        queue: args.queue,
        db: args.db.clone(),
    };
    let file: Option<Box<dyn std::io::Write + Send>> = match &args.out {
        Some(path) => Some(Box::new(std::io::BufWriter::new(
            std::fs::File::create(path).map_err(|e| Failure::BadInput(anyhow!("{}: {e}", path.display())))?,
        ))),
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop)).map_err(|e| Failure::Run(e.into()))?;
    }
    let listen = if args.listen.is_empty() { vec!["tcp/127.0.0.1:7447".to_owned()] } else { args.listen.clone() };
    let quiet = args.quiet;
    let name = args.name.clone();
    let mut ready = || {
        if !quiet {
            errln!("ses serve: ready, robot `{name}` on {} (key space ses/{name}/...)", listen.join(", "));
        }
    };
    let mut recording = match (&args.rrd, &args.rerun_connect) {
        (None, None) => None,
        (path, live) => {
            Some(ses_cli::recording::RerunObserver::open(path.as_deref(), live.as_deref()).map_err(|e| {
                Failure::BadInput(match path {
                    Some(p) => anyhow!("{}: {e}", p.display()),
                    None => anyhow!(e),
                })
            })?)
        }
    };
    let observer: &mut dyn ses_sim::runner::Observer = match &mut recording {
        Some(recording) => recording,
        None => &mut NoObserver,
    };
    let served = ses_serve::serve(&options, file, &stop, observer, &mut ready);
    if let Some(recording) = recording {
        recording.finish().map_err(|e| Failure::Run(anyhow!(e)))?;
    }
    let summary = served.map_err(|e| match e {
        ses_serve::ServeError::Zenoh(_) | ses_serve::ServeError::Scenario(_) => Failure::BadInput(anyhow!(e)),
        ses_serve::ServeError::Db(db) if db.is_bad_input() => Failure::BadInput(anyhow!(db)),
        e => Failure::Run(anyhow!(e)),
    })?;
    if !quiet {
        let c = &summary.counts;
        errln!(
            "ses serve: stopped after {:.1} s: events {}  rejected {}  focus changes {}  bindings {}",
            summary.sim_secs,
            c.events,
            c.rejected,
            c.foa_changes,
            c.bindings
        );
    }
    Ok(())
}
