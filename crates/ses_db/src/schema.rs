//! The schema, its versions and migrations, and opening a file safely: a file is checked
//! read-only before anything writes to it, so one that is not an SES database, or is of a
//! newer version, is left as it was.

use std::path::Path;

use rusqlite::{Connection, OpenFlags};

use crate::error::{AtPath, DbError};

/// `PRAGMA application_id` of an SES database ("SESD"): what tells it from other SQLite files.
pub const APPLICATION_ID: i32 = 0x5345_5344; // 1,397,052,228

/// The migrations, one per schema version: applying the first `n` gives version `n`.
const MIGRATIONS: [&str; 2] =
    [include_str!("migrations/0001_seed_tables.sql"), include_str!("migrations/0002_journal.sql")];

/// The schema version this build writes (`PRAGMA user_version`).
pub const SCHEMA_VERSION: i64 = MIGRATIONS.len() as i64;

/// The schema of version `version` exactly (for tests of migrations: a file of an older
/// version).
///
/// # Errors
/// SQLite's, naming the file.
#[doc(hidden)]
pub fn create_at_version(path: &Path, version: i64) -> Result<Connection, DbError> {
    let mut conn = Connection::open(path).at(path)?;
    setup(&conn, path)?;
    migrate(&mut conn, path, 0, version)?;
    Ok(conn)
}

/// What [`inspect`] found in an existing file.
pub(crate) struct Found {
    pub(crate) version: i64,
}

/// Reads an existing file's identity without writing to it.
pub(crate) fn inspect(path: &Path) -> Result<Found, DbError> {
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let conn = Connection::open_with_flags(path, flags).at(path)?;
    let not_ses = |reason: String| DbError::NotSes { path: path.to_owned(), reason };
    let id: i32 = match conn.query_row("PRAGMA application_id", [], |r| r.get(0)) {
        Ok(id) => id,
        Err(rusqlite::Error::SqliteFailure(e, _)) if e.code == rusqlite::ErrorCode::NotADatabase => {
            return Err(not_ses("not an SQLite file".into()));
        }
        Err(e) => return Err(DbError::Sqlite { path: path.to_owned(), source: e }),
    };
    if id != APPLICATION_ID {
        let tables: i64 = conn.query_row("SELECT COUNT(*) FROM sqlite_master", [], |r| r.get(0)).at(path)?;
        return Err(not_ses(if tables == 0 && id == 0 {
            "an empty SQLite file".into()
        } else {
            format!("an SQLite database with application id {id:#x}, not {APPLICATION_ID:#x}")
        }));
    }
    let version: i64 = conn.query_row("PRAGMA user_version", [], |r| r.get(0)).at(path)?;
    if version > SCHEMA_VERSION {
        return Err(DbError::Newer { path: path.to_owned(), found: version, supported: SCHEMA_VERSION });
    }
    if version < 1 {
        return Err(not_ses(format!("schema version {version}")));
    }
    Ok(Found { version })
}

/// Makes a new database at `path` with the current schema. An existing file is refused
/// unless `overwrite`, and even then only if it is an SES database (a file of any other kind
/// is never replaced).
pub(crate) fn create(path: &Path, overwrite: bool) -> Result<Connection, DbError> {
    if path.exists() {
        if !overwrite {
            return Err(DbError::Exists { path: path.to_owned() });
        }
        match inspect(path) {
            Ok(_) | Err(DbError::Newer { .. }) => {}
            Err(e) => return Err(e),
        }
        for suffix in ["", "-wal", "-shm"] {
            let file = format!("{}{suffix}", path.display());
            match std::fs::remove_file(&file) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(source) => return Err(DbError::Io { path: file.into(), source }),
            }
        }
    }
    let flags = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_CREATE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let mut conn = Connection::open_with_flags(path, flags).at(path)?;
    // A new file holds nothing a crash could lose: its schema is written without waiting for
    // the disk (four fsyncs, the most of a short run's set-up), then the run's setting
    // applies.
    conn.pragma_update(None, "synchronous", "OFF").at(path)?;
    conn.pragma_update(None, "journal_mode", "WAL").at(path)?;
    migrate(&mut conn, path, 0, SCHEMA_VERSION)?;
    setup(&conn, path)?;
    Ok(conn)
}

/// Opens an existing SES database for writing, migrating an older schema to the current one
/// (in one transaction: a migration that fails changes nothing).
pub(crate) fn open_for_writing(path: &Path) -> Result<Connection, DbError> {
    let found = inspect(path)?;
    let mut conn = Connection::open(path).at(path)?;
    setup(&conn, path)?;
    migrate(&mut conn, path, found.version, SCHEMA_VERSION)?;
    make_indexes(&conn, path)?;
    Ok(conn)
}

/// Opens an existing SES database read-only (of this version or an older one).
pub(crate) fn open_read_only(path: &Path) -> Result<(Connection, i64), DbError> {
    let found = inspect(path)?;
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let conn = Connection::open_with_flags(path, flags).at(path)?;
    Ok((conn, found.version))
}

/// WAL journaling (readers never block the writer, and a killed writer loses only its open
/// transaction), `synchronous = NORMAL` (durable against the process dying, not against the
/// machine losing power: enough for a run's journal), and the application id.
fn setup(conn: &Connection, path: &Path) -> Result<(), DbError> {
    conn.pragma_update(None, "journal_mode", "WAL").at(path)?;
    conn.pragma_update(None, "synchronous", "NORMAL").at(path)?;
    conn.pragma_update(None, "foreign_keys", "OFF").at(path)?;
    Ok(())
}

/// Applies migrations `from + 1 ..= to` in one transaction.
fn migrate(conn: &mut Connection, path: &Path, from: i64, to: i64) -> Result<(), DbError> {
    if from >= to {
        return Ok(());
    }
    let tx = conn.transaction().at(path)?;
    for sql in MIGRATIONS.iter().take(usize::try_from(to).unwrap_or(0)).skip(usize::try_from(from).unwrap_or(0)) {
        tx.execute_batch(sql).at(path)?;
    }
    tx.pragma_update(None, "application_id", APPLICATION_ID).at(path)?;
    tx.pragma_update(None, "user_version", to).at(path)?;
    tx.commit().at(path)
}

/// The indexes of the `ses` table (by node, by SPM, by time), made when a run ends rather
/// than kept up at every registration (three B-trees an event would cost more than the run).
pub(crate) fn make_indexes(conn: &Connection, path: &Path) -> Result<(), DbError> {
    conn.execute_batch(
        "CREATE INDEX IF NOT EXISTS ses_by_node ON ses(node);
         CREATE INDEX IF NOT EXISTS ses_by_spm ON ses(spm, id);
         CREATE INDEX IF NOT EXISTS ses_by_time ON ses(t_registered);",
    )
    .at(path)
}

/// Whether `table` (or view) exists: a file of an older version lacks the newer ones.
pub(crate) fn has_table(conn: &Connection, table: &str) -> bool {
    conn.query_row("SELECT 1 FROM sqlite_master WHERE name = ?1", [table], |_| Ok(())).is_ok()
}
