//! The `ses` command line: run, check and batch scenarios, write reports, and describe domes.
//!
//! `main` parses, calls [`run`], prints the error chain and returns the exit status of
//! `shared/spec/INTERFACES.md`: 0 success, 1 the run failed, 2 bad input.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod dome;

/// The Sensory Ego-Sphere testbed.
#[derive(Debug, Parser)]
#[command(name = "ses", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Node, edge and spacing statistics of a dome.
    Dome(dome::DomeArgs),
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
        Command::Dome(args) => dome::run(&args),
    }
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
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
