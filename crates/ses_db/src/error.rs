//! What can go wrong with a database, always naming the file.

use std::path::{Path, PathBuf};

/// An error of the SES database, naming the file and what to do where there is something.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DbError {
    /// The file exists and overwriting it was not asked for.
    #[error("{}: the file exists; pass --db-overwrite to replace it, or choose another name", .path.display())]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// The file is not an SES database (another SQLite database, or not SQLite at all).
    #[error("{}: not an SES database ({reason}); it was left untouched", .path.display())]
    NotSes {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        reason: String,
    },
    /// The file was written by a newer version of the testbed.
    #[error(
        "{}: schema version {found} is newer than this ses ({supported}); it was left untouched: use a newer ses",
        .path.display()
    )]
    Newer {
        /// The file.
        path: PathBuf,
        /// Its schema version.
        found: i64,
        /// The newest this build knows.
        supported: i64,
    },
    /// SQLite failed (a read-only file, a full disk, a corrupt file).
    #[error("{}: {source}", .path.display())]
    Sqlite {
        /// The file.
        path: PathBuf,
        /// What SQLite said.
        #[source]
        source: rusqlite::Error,
    },
    /// A stored value cannot be read back (the file was edited by hand, say).
    #[error("{}: {what}", .path.display())]
    Data {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where.
        what: String,
    },
    /// The SES refused the restored state.
    #[error("{}: cannot restore at {t} s: {source}", .path.display())]
    Restore {
        /// The file.
        path: PathBuf,
        /// The time asked for.
        t: f64,
        /// What the SES said.
        #[source]
        source: ses_core::RestoreError,
    },
    /// A file operation around the database failed (removing an old one).
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
}

impl DbError {
    /// Whether the error is the user's input (exit status 2 at the command line) rather than
    /// a failure of the run.
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Self::Exists { .. } | Self::NotSes { .. } | Self::Newer { .. } | Self::Data { .. })
    }
}

/// Attaches the file's name to a SQLite error.
pub(crate) trait AtPath<T> {
    fn at(self, path: &Path) -> Result<T, DbError>;
}

impl<T> AtPath<T> for Result<T, rusqlite::Error> {
    fn at(self, path: &Path) -> Result<T, DbError> {
        self.map_err(|source| DbError::Sqlite { path: path.to_owned(), source })
    }
}
