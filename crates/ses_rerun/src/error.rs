//! What can go wrong making a recording.

use std::path::PathBuf;

/// Why a recording could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The folder the recording should go into does not exist (rerun would not create it).
    #[error("cannot create recording {}: folder {} does not exist", path.display(), folder.display())]
    MissingFolder {
        /// The requested recording.
        path: PathBuf,
        /// Its missing folder.
        folder: PathBuf,
    },
    /// The requested path names a folder, or has no file name.
    #[error("cannot create recording {}: expected a file name, found a folder", path.display())]
    NotAFile {
        /// The requested recording.
        path: PathBuf,
    },
    /// The application id is empty.
    #[error("the application id of a recording must not be empty")]
    ApplicationId,
    /// A viewer's address that is not a Rerun gRPC proxy URL.
    #[error("cannot stream to {url}: {reason} (a viewer's address looks like rerun+http://127.0.0.1:9876/proxy)")]
    Url {
        /// The address given.
        url: String,
        /// Why it was refused.
        reason: String,
    },
    /// Neither a file nor a viewer to record to.
    #[error("a recording needs a file or a viewer to go to")]
    NoSink,
    /// Rerun could not open its file sink.
    #[error("cannot create recording {}: {source}", path.display())]
    Create {
        /// The file rerun was asked to write.
        path: PathBuf,
        /// Rerun's error.
        #[source]
        source: rerun::RecordingStreamError,
    },
    /// Rerun refused a row.
    #[error("cannot log to entity {entity}: {source}")]
    Log {
        /// The entity path (or `blueprint`).
        entity: String,
        /// Rerun's error.
        #[source]
        source: rerun::RecordingStreamError,
    },
    /// The rows could not be written to the file.
    #[error("cannot write recording {}: {source}", path.display())]
    Flush {
        /// The file being written.
        path: PathBuf,
        /// Rerun's error.
        #[source]
        source: rerun::sink::SinkFlushError,
    },
    /// A file operation failed.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done, e.g. "rename the finished recording to".
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A scan came from an SES whose dome is not the one logged.
    #[error("the dome logged has {logged} nodes but the SES's has {ses}: log the SES's own dome")]
    DomeMismatch {
        /// Nodes of the dome logged by `log_dome`.
        logged: usize,
        /// Nodes of the SES's dome.
        ses: usize,
    },
}
