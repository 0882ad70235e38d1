//! The `ses` command line: run, check and batch scenarios, generate robustness scenarios, reproduce the seed's experiments, describe domes, complete shell commands.
//!
//! `main` parses, calls [`run`], prints the error chain and returns the exit status of
//! `shared/spec/INTERFACES.md`: 0 success, 1 the run failed, 2 bad input.

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// `print!` for the command's output on stdout. A reader that has gone away
/// (`ses ... | head`) ends the command quietly with success, as it does for other Unix tools,
/// instead of the panic `print!` gives; any other write error is a run failure.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!($($arg)*))
    };
}

/// `println!` for the command's output on stdout; see [`out!`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprintln!` for diagnostics on stderr, minus its panic when stderr is gone (`ses ... 2>&1
/// | head`): a diagnostic nobody can read is dropped, and the exit status still tells.
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::write_stderr(format_args!("{}\n", format_args!($($arg)*)))
    };
}

mod batch;
mod db;
mod dome;
mod report;
mod robust;
mod scenario_cmds;
mod serve;

/// `ses --version`: the crate's version and the git revision it was built from.
const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (git ", env!("SES_GIT_REVISION"), ")");

/// The Sensory Ego-Sphere testbed.
#[derive(Debug, Parser)]
#[command(name = "ses", version = VERSION, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one scenario headlessly, faster than real time.
    Run(scenario_cmds::RunArgs),
    /// Validate scenario files without running them.
    Check(scenario_cmds::CheckArgs),
    /// Run one scenario over many seeds in parallel, with a summary of outcome statistics.
    Batch(batch::BatchArgs),
    /// Node, edge and spacing statistics of a dome.
    Dome(dome::DomeArgs),
    /// Serve the SES on Zenoh: SPMs post events and agents query it from other processes.
    Serve(serve::ServeArgs),
    /// Read an SES database written by `ses run --db`.
    #[command(subcommand)]
    Db(db::DbCommand),
    /// Write a random scenario with faults (the robustness generator) for a seed.
    Generate(robust::GenerateArgs),
    /// Run the seed's experiments and write a report: tables beside the seed's numbers, and plots.
    Report(report::ReportArgs),
    /// Print the JSON Schema of scenario files (for editors: completion and validation of TOML).
    Schema,
    /// Print a completion script for a shell, e.g. `ses completions bash > ~/.local/share/bash-completion/completions/ses`.
    Completions {
        /// The shell: bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
}

/// How a command failed, which decides the exit status.
#[derive(Debug)]
enum Failure {
    /// Bad arguments or bad input files: exit 2.
    BadInput(anyhow::Error),
    /// The run itself failed: exit 1.
    Run(anyhow::Error),
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Run(args) => scenario_cmds::run(&args),
        Command::Check(args) => scenario_cmds::check(&args),
        Command::Batch(args) => batch::batch(&args),
        Command::Dome(args) => dome::run(&args),
        Command::Db(command) => db::run(&command),
        Command::Serve(args) => serve::run(&args),
        Command::Generate(args) => robust::generate(&args),
        Command::Report(args) => report::run(&args),
        Command::Schema => {
            let schema = ses_sim::scenario::json_schema();
            outln!("{}", serde_json::to_string_pretty(&schema).map_err(|e| Failure::Run(e.into()))?);
            Ok(())
        }
        Command::Completions { shell } => {
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "ses", &mut script);
            out!("{}", String::from_utf8_lossy(&script));
            Ok(())
        }
    }
}

/// Writes the command's output; see [`out!`]. Output is written only after a command's work
/// is done and its files are closed, so leaving here loses nothing.
fn write_stdout(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        errln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

fn write_stderr(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    // Nothing is left to report a failure to.
    let _ = std::io::stderr().lock().write_fmt(args);
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help and version to stdout with success; everything else is bad input.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::BadInput(e)) => {
            errln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            errln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
