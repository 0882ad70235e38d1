//! The file's lifecycle: a recording starts under a temporary name beside its target (and
//! or streams to a live viewer), is renamed into place by [`Recorder::finish`] once Rerun has
//! written its footer, and is deleted if the recorder is dropped without finishing.

use super::*;

impl Recorder {
    /// Starts a recording that [`Recorder::finish`] will leave at `path`. Rows go to a
    /// temporary file beside it (`.<name>.<pid>-<n>.part`) until then.
    ///
    /// # Errors
    /// [`RecordError::MissingFolder`] naming the path and its folder when the folder does not
    /// exist, [`RecordError::NotAFile`] when `path` is a folder, [`RecordError::ApplicationId`]
    /// for an empty id, [`RecordError::Create`] when rerun cannot open the file.
    pub fn create(path: &Path, application_id: &str) -> Result<Self, RecordError> {
        Self::open(Some(path), None, application_id)
    }

    /// Starts a recording to a file (as [`Recorder::create`]), to a running Rerun viewer or
    /// server at `live` (its gRPC proxy URL, `rerun+http://127.0.0.1:9876/proxy` for a viewer
    /// started with `rerun`), or to both. With a viewer the blueprint is sent at once and the
    /// rows of each scan go out with the scan, so the viewer follows the run.
    ///
    /// # Errors
    /// Those of [`Recorder::create`]; [`RecordError::Url`] when `live` is not a proxy URL;
    /// [`RecordError::NoSink`] when neither is given.
    pub fn open(file: Option<&Path>, live: Option<&str>, application_id: &str) -> Result<Self, RecordError> {
        // `enabled(true)`: the caller asked for a recording, whatever RERUN=off says.
        let app = rerun::ApplicationId::try_new(application_id).map_err(|_| RecordError::ApplicationId)?;
        let (stream, temp) = sink::open_stream(&app, file, live)?;
        let streaming = live.is_some();
        Ok(Self {
            stream: Some(stream),
            application_id: app,
            target: file.map(Path::to_owned),
            temp_file: temp.as_ref().map(|t| t.to_path_buf()),
            temp,
            streaming,
            columns: columns::Columns::every(if streaming { 0.0 } else { COLUMN_ROWS_EVERY_SECS }),
            pending_error: None,
            dome_units: None,
            dome_frequency: 0,
            last_colours: Default::default(),
            colour_scratch: Vec::new(),
            live: BTreeMap::new(),
            events_dirty: false,
            time_secs: f64::NEG_INFINITY,
            events_written_at: f64::NEG_INFINITY,
            classes: BTreeMap::new(),
            class_descriptions: Vec::new(),
            classes_dirty: false,
            palette: colour::ModalityPalette::default(),
            last_focus: None,
            last_binding: None,
            named_series: BTreeSet::new(),
            last_counts: BTreeMap::new(),
            event_radius_logged: false,
            world_view: None,
            sources_styled: BTreeSet::new(),
            frusta: BTreeMap::new(),
            robot_paths: Vec::new(),
            robot_transforms: Vec::new(),
            stats: RecordStats::default(),
        })
    }

    /// The path [`Recorder::finish`] will leave the recording at (`None`: a viewer only).
    #[must_use]
    pub fn target(&self) -> Option<&Path> {
        self.target.as_deref()
    }

    /// The temporary file being written (`None`: a viewer only).
    #[must_use]
    pub fn temp_path(&self) -> Option<&Path> {
        self.temp_file.as_deref()
    }

    /// Writes pending events, flushes, drops the stream (rerun writes the footer then) and
    /// renames the temporary file to the target. Returns the target.
    ///
    /// # Errors
    /// A pending or logging error, [`RecordError::Flush`] when the rows could not be
    /// written, [`RecordError::Io`] when the file is missing or cannot be renamed. The
    /// temporary file is removed on every error.
    pub fn finish(mut self) -> Result<Option<PathBuf>, RecordError> {
        self.take_pending()?;
        self.flush_events()?;
        self.send_columns()?;
        let flush_path = || self.temp_file.clone().or_else(|| self.target.clone()).unwrap_or_default();
        if let Some(stream) = self.stream.take() {
            if !self.streaming {
                // Once, at the end: each blueprint is a few dozen chunks of its own.
                let view = self.world_view.take().unwrap_or_default();
                blueprint_to(&stream, &self.application_id, &view)?;
            }
            let flushed = if self.streaming {
                stream.flush_with_timeout(sink::LIVE_FLUSH_TIMEOUT)
            } else {
                stream.flush_blocking()
            };
            flushed.map_err(|source| RecordError::Flush { path: flush_path(), source })?;
            drop(stream);
        }
        let (Some(target), Some(temp_file)) = (self.target.clone(), self.temp_file.clone()) else {
            return Ok(None);
        };
        std::fs::metadata(&temp_file).map_err(|source| RecordError::Io {
            action: "find the recording written to",
            path: temp_file.clone(),
            source,
        })?;
        if let Some(temp) = self.temp.take() {
            // On failure the temporary file comes back and is removed with it.
            temp.persist(&target).map_err(|e| RecordError::Io {
                action: "rename the finished recording to",
                path: target.clone(),
                source: e.error,
            })?;
        }
        Ok(Some(target))
    }
}

impl Drop for Recorder {
    /// Without a successful `finish`: closes the stream first, so that the temporary file,
    /// removed as `temp` drops after this, is not written to again.
    fn drop(&mut self) {
        drop(self.stream.take());
    }
}

/// Sends the blueprint with `view` into `stream`.
pub(crate) fn blueprint_to(
    stream: &rerun::RecordingStream,
    app: &rerun::ApplicationId,
    view: &WorldView,
) -> Result<(), RecordError> {
    send_blueprint(stream, app.clone(), view).map_err(|source| RecordError::Log { entity: "blueprint".into(), source })
}
