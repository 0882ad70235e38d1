//! `ses db`: reading an SES database (`ses run --db`).

use std::path::PathBuf;

use anyhow::anyhow;

use crate::Failure;
use crate::scenario_cmds::db_failure;

/// `ses db ...`.
#[derive(Debug, clap::Subcommand)]
pub enum DbCommand {
    /// Schema version, status, counts and time span of a database.
    Info {
        /// The database file.
        file: PathBuf,
        /// Print as JSON.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(command: &DbCommand) -> Result<(), Failure> {
    match command {
        DbCommand::Info { file, json } => {
            let db = ses_db::Database::open_read_only(file).map_err(|e| match e {
                ses_db::DbError::Io { .. } => Failure::BadInput(anyhow!(e)),
                e => db_failure(e),
            })?;
            let info = db.info().map_err(db_failure)?;
            if *json {
                outln!("{}", serde_json::to_string_pretty(&info).map_err(|e| Failure::Run(e.into()))?);
                return Ok(());
            }
            outln!("{}", info.path.display());
            outln!("  schema version  {}", info.schema_version);
            outln!(
                "  scenario        {} (seed {})",
                info.scenario.as_deref().unwrap_or("?"),
                info.seed.as_deref().unwrap_or("?")
            );
            outln!("  status          {}", info.status.as_deref().unwrap_or("?"));
            match info.time_span {
                Some((a, b)) => outln!("  time span       {a:.3} s to {b:.3} s"),
                None => outln!("  time span       (nothing recorded)"),
            }
            outln!("  events          {} ({} purged)", info.events, info.purged);
            outln!("  rejected        {}", info.rejected);
            outln!("  scans           {}", info.scans);
            outln!("  focus changes   {}", info.focus_changes);
            outln!("  bindings        {}", info.bindings);
            outln!("  task rows       {}", info.task_rows);
            outln!("  attention rows  {}", info.attention_rows);
            outln!("  nodes           {}", info.nodes);
            Ok(())
        }
    }
}
