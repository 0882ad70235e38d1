//! Where a recording's rows go: a file written beside its target and renamed into place at
//! the end, a running viewer over Rerun's gRPC, or both through one stream.

use std::path::{Path, PathBuf};

use rerun::sink::GrpcSink;
use rerun::{ApplicationId, RecordingStream};

use crate::RecordError;

/// How long `Recorder::open` tries to reach a viewer before refusing its address.
pub(crate) const LIVE_CONNECT_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(2);
/// How long `Recorder::finish` waits for a viewer to take the last rows.
pub(crate) const LIVE_FLUSH_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(30);

/// The stream for `file`, `live` or both, and the temporary file it writes (renamed into
/// place by `Recorder::finish`).
pub(crate) fn open_stream(
    app: &ApplicationId,
    file: Option<&Path>,
    live: Option<&str>,
) -> Result<(RecordingStream, Option<tempfile::TempPath>), RecordError> {
    let builder = rerun::RecordingStreamBuilder::new(app.clone()).enabled(true);
    let grpc = live.map(grpc_sink).transpose()?;
    match (file, grpc) {
        (None, None) => Err(RecordError::NoSink),
        (None, Some(grpc)) => {
            let stream = builder
                .set_sinks((grpc,))
                .map_err(|source| RecordError::Create { path: PathBuf::from(live.unwrap_or_default()), source })?;
            Ok((stream, None))
        }
        (Some(path), grpc) => {
            let temp = temp_beside(path)?;
            let stream = match grpc {
                None => builder.save(&*temp),
                Some(grpc) => rerun::sink::FileSink::new(&*temp)
                    .map_err(rerun::RecordingStreamError::from)
                    .and_then(|file| builder.set_sinks((file, grpc))),
            }
            .map_err(|source| RecordError::Create { path: temp.to_path_buf(), source })?;
            Ok((stream, Some(temp)))
        }
    }
}

/// A sink to the viewer at `url`, refused when it is not a proxy URL or nothing answers there.
fn grpc_sink(url: &str) -> Result<GrpcSink, RecordError> {
    match url.parse::<rerun::external::re_uri::RedapUri>() {
        Ok(rerun::external::re_uri::RedapUri::Proxy(uri)) => {
            // Rerun's client waits for ever for a viewer that is not there (its queue
            // fills and the flush at the end never returns): look first.
            let address = (uri.origin.host.to_string(), uri.origin.port);
            let reachable = std::net::ToSocketAddrs::to_socket_addrs(&address).is_ok_and(|mut addrs| {
                addrs.any(|a| std::net::TcpStream::connect_timeout(&a, LIVE_CONNECT_TIMEOUT).is_ok())
            });
            if !reachable {
                return Err(RecordError::Url {
                    url: url.to_owned(),
                    reason: "no viewer answers there (start one with `rerun`, or check the port)".into(),
                });
            }
            Ok(GrpcSink::new(uri))
        }
        Ok(_) => Err(RecordError::Url { url: url.to_owned(), reason: "not a proxy URL".into() }),
        Err(e) => Err(RecordError::Url { url: url.to_owned(), reason: e.to_string() }),
    }
}

/// A temporary file beside `path` (`.<name>.<random>.part`), for a recording that
/// `finish` renames into place.
fn temp_beside(path: &Path) -> Result<tempfile::TempPath, RecordError> {
    let Some(file_name) = path.file_name() else {
        return Err(RecordError::NotAFile { path: path.to_owned() });
    };
    if path.is_dir() {
        return Err(RecordError::NotAFile { path: path.to_owned() });
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    if !folder.is_dir() {
        return Err(RecordError::MissingFolder { path: path.to_owned(), folder });
    }
    let mut builder = tempfile::Builder::new();
    // The permissions of a file made the ordinary way (0o666 less the umask), not
    // tempfile's owner-only default: the recording is the user's output.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder
        .prefix(&format!(".{}.", file_name.to_string_lossy()))
        .suffix(".part")
        .tempfile_in(&folder)
        .map_err(|source| RecordError::Io { action: "create the temporary recording in", path: folder.clone(), source })
        .map(tempfile::NamedTempFile::into_temp_path)
}
