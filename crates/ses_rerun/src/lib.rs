//! Rerun recordings of a Sensory Ego-Sphere run: robot, world, dome salience, events, focus and bindings.
//!
//! A [`Recorder`] writes one `.rrd` file. It logs the dome once as a mesh and then only its
//! vertex colours per scan (an entity per node would make the viewer crawl), keeps every live
//! event in one point cloud that is re-logged when the set of live events changes (so purges
//! show), and draws the focus of attention, the bound group, the robot's links, its sensors'
//! fields of view and the ground-truth sources. Entity paths are in [`paths`] and in the
//! README's table; the time line is [`TIMELINE`], in seconds of simulated time.
//!
//! The file is written under a temporary name beside the target and renamed into place by
//! [`Recorder::finish`], after rerun has written its footer (which it does only when the
//! stream is dropped). A recorder dropped without `finish` (an error, a panic) deletes the
//! temporary file, so a failed run leaves no half-written recording under the requested name.
//!
//! # Example
//! ```no_run
//! use ses_core::{BindingOptions, EventInput, Ses, SesOptions};
//! use ses_rerun::Recorder;
//!
//! let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
//! let mut rec = Recorder::create("run.rrd".as_ref(), "ses_testbed").unwrap();
//! rec.log_dome(ses.dome()).unwrap();
//! rec.set_time(1.0);
//! let id = ses.post(EventInput::new("ir_motion", "ir", 20.0, Some(0.0)), 1.0).unwrap();
//! rec.log_event(ses.event(id).unwrap()).unwrap();
//! let scan = ses.scan(1.0).unwrap();
//! rec.log_scan(&ses, &scan).unwrap();
//! rec.log_purge(&ses.take_purged()).unwrap();
//! let path = rec.finish().unwrap().expect("a file recording has a path");
//! assert!(path.exists());
//! ```

mod attention;
mod blueprint;
mod colour;
mod columns;
mod error;
mod events;
mod lifecycle;
pub mod paths;
mod robot;
mod shapes;
mod sink;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use rerun::{
    AnnotationContext, Arrows3D, AsComponents, Color, EntityPath, LineStrips3D, Mesh3D, Points3D, Quaternion,
    SeriesLines, TextLog, Transform3D, ViewCoordinates,
};
use ses_core::{Event, EventId, NodeId, Scan, Ses};
use ses_dome::Dome;

pub use blueprint::{WorldView, send_blueprint, send_default_blueprint};
pub use columns::COLUMN_ROWS_EVERY_SECS;
pub use error::RecordError;
use events::{LiveEvent, event_label};
use lifecycle::blueprint_to;
pub use robot::{COLLISION, RobotLink, SENSORS as SENSOR_GROUP, VISUAL, VisualShape};
pub use shapes::{Shape, frustum_strips};

/// The time line every temporal row is logged on: simulated time in seconds.
pub const TIMELINE: &str = "sim_time";

/// Radius of the event points: just outside the unit dome, so the mesh does not hide them.
pub const EVENT_RADIUS: f64 = 1.03;
/// Radius of the focus node's point.
pub const FOCUS_POINT_RADIUS: f64 = 1.06;
/// Length of the focus arrow from the origin. Longer than the dome's radius: the mesh is
/// opaque, so only the part outside it is seen.
pub const FOCUS_ARROW_LENGTH: f64 = 1.35;
/// Simulated seconds between rows of the live event points at most, when no scan writes them:
/// re-logging every live point at every registration cost a sixth of a recorded run.
pub const EVENT_ROWS_EVERY_SECS: f64 = 0.1;
/// Length of the axes drawn at each sensor's frame, metres.
pub const SENSOR_AXIS_LENGTH: f32 = 0.15;
/// Radius of the binding's line strip.
pub const BINDING_RADIUS: f64 = 1.05;
/// Salience (and incidence, and task relevance) drawn at the middle of the colour ramp: the
/// map is `x / (x + SALIENCE_HALF)`, fixed so colours compare across time.
pub const SALIENCE_HALF: f64 = 1.0;

/// What a recorder has logged so far: rows per entity, as the read-back counts them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordStats {
    /// Temporal rows per entity path (written as in [`paths`], without a leading `/`).
    pub rows: BTreeMap<String, u64>,
    /// Static rows per entity path.
    pub static_rows: BTreeMap<String, u64>,
    /// Calls of [`Recorder::log_scan`].
    pub scans: u64,
    /// Calls of [`Recorder::log_event`].
    pub events_logged: u64,
    /// Live events removed by [`Recorder::log_purge`].
    pub events_purged: u64,
    /// Points written to [`paths::EVENTS`] over all its rows (live events times re-logs).
    pub event_points: u64,
    /// Inputs skipped because a number was NaN or infinite, or a shape had a negative size.
    pub skipped_invalid: u64,
    /// Vertices of the robot's visual meshes (logged once, static).
    pub mesh_vertices: u64,
}

impl RecordStats {
    /// Temporal rows logged to `path` (0 when none).
    #[must_use]
    pub fn rows_of(&self, path: &str) -> u64 {
        self.rows.get(path.trim_start_matches('/')).copied().unwrap_or(0)
    }

    /// Static rows logged to `path` (0 when none).
    #[must_use]
    pub fn static_rows_of(&self, path: &str) -> u64 {
        self.static_rows.get(path.trim_start_matches('/')).copied().unwrap_or(0)
    }
}

/// Label class of an event: its modality, module and identity.
type ClassKey = (String, String, Option<String>);

/// The dome's per-node layers, each a mesh entity sharing the dome's geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layer {
    Salience,
    Incidence,
    TaskRelevance,
    Habituation,
}

impl Layer {
    const ALL: [Self; 4] = [Self::Salience, Self::Incidence, Self::TaskRelevance, Self::Habituation];

    fn path(self) -> &'static str {
        match self {
            Self::Salience => paths::DOME,
            Self::Incidence => paths::LAYER_INCIDENCE,
            Self::TaskRelevance => paths::LAYER_TASK_RELEVANCE,
            Self::Habituation => paths::LAYER_HABITUATION,
        }
    }
}

/// The incidence, task-relevance and habituation layers are recoloured every this many
/// scans (salience every scan): at the default 10 Hz scan rate, once a second.
pub const LAYER_EVERY: u64 = 10;

/// Colour of robot links.
const LINK_COLOUR: [u8; 3] = [170, 176, 186];
/// Colour of sensor frusta.
const FRUSTUM_COLOUR: [u8; 3] = [250, 230, 120];
/// Colour of ground-truth sources.
const SOURCE_COLOUR: [u8; 3] = [255, 255, 255];
/// Colour of the focus arrow and node.
const FOCUS_COLOUR: [u8; 3] = [0, 230, 255];
/// Colour of the binding strip.
const BINDING_COLOUR: [u8; 3] = [255, 255, 255];

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

fn scaled(unit: [f32; 3], r: f64) -> [f32; 3] {
    let r = r as f32;
    [unit[0] * r, unit[1] * r, unit[2] * r]
}

fn unit_of(az_deg: f64, el_deg: f64) -> [f32; 3] {
    let u = ses_dome::unit_from_az_el(az_deg, el_deg);
    [u.x as f32, u.y as f32, u.z as f32]
}

/// Writes one Sensory Ego-Sphere run to a `.rrd` file; see the crate docs for the layout.
///
/// All rows are logged at the time last given to [`Recorder::set_time`]. Changes to the set
/// of live events ([`Recorder::log_event`], [`Recorder::log_purge`]) are batched: they are
/// written as one row of [`paths::EVENTS`] at the next `set_time` (before the clock moves),
/// `log_scan` or `finish`, so thousands of events cost one row per time step.
pub struct Recorder {
    /// `None` only after `finish` or during drop.
    stream: Option<rerun::RecordingStream>,
    /// The recording's application, which its blueprint shares.
    application_id: rerun::ApplicationId,
    /// Where `finish` leaves the file (`None`: live only).
    target: Option<PathBuf>,
    /// The file being written, removed when the recorder is dropped unfinished.
    temp: Option<tempfile::TempPath>,
    /// Its path (kept for errors and [`Recorder::temp_path`] once `temp` is persisted).
    temp_file: Option<PathBuf>,
    /// Whether rows also stream to a viewer ([`Recorder::open`]): the blueprint is sent at
    /// once and the columns at every scan.
    streaming: bool,
    /// An error from `set_time`'s flush, returned by the next fallible call.
    pending_error: Option<RecordError>,
    /// Node directions of the logged dome.
    dome_units: Option<Vec<[f32; 3]>>,
    dome_frequency: u32,
    last_colours: [Vec<Color>; 4],
    colour_scratch: Vec<Color>,
    live: BTreeMap<EventId, LiveEvent>,
    events_dirty: bool,
    /// The time set last, and the time of the last row of event points (seconds).
    time_secs: f64,
    events_written_at: f64,
    classes: BTreeMap<ClassKey, u16>,
    class_descriptions: Vec<(u16, String, [u8; 3])>,
    classes_dirty: bool,
    palette: colour::ModalityPalette,
    last_focus: Option<NodeId>,
    last_binding: Option<Vec<EventId>>,
    named_series: BTreeSet<String>,
    last_counts: BTreeMap<String, u64>,
    /// The frequent rows kept back, sent as columns.
    columns: columns::Columns,
    /// Whether the event points' static radius was logged.
    event_radius_logged: bool,
    /// Sources whose static label, radius and colour were logged.
    sources_styled: BTreeSet<String>,
    /// The world view of the blueprint [`Recorder::finish`] sends ([`Recorder::frame_world`]).
    world_view: Option<WorldView>,
    frusta: BTreeMap<String, (f64, f64)>,
    /// Entity path of each robot link ([`Recorder::set_robot`]).
    robot_paths: Vec<EntityPath>,
    /// The transform last written for each link.
    robot_transforms: Vec<Option<Isometry3<f64>>>,
    stats: RecordStats,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("target", &self.target)
            .field("temp", &self.temp_file)
            .field("live_events", &self.live.len())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl Recorder {
    /// What has been logged so far.
    #[must_use]
    pub fn stats(&self) -> &RecordStats {
        &self.stats
    }

    /// Number of events the recorder currently draws as live.
    #[must_use]
    pub fn live_event_count(&self) -> usize {
        self.live.len()
    }

    // ----- rows ---------------------------------------------------------------------------

    fn log_row(&mut self, path: &EntityPath, row: &dyn AsComponents, is_static: bool) -> Result<(), RecordError> {
        let Some(stream) = &self.stream else { return Ok(()) };
        let logged = if is_static { stream.log_static(path.clone(), row) } else { stream.log(path.clone(), row) };
        logged.map_err(|source| RecordError::Log { entity: paths::key(path), source })?;
        let counts = if is_static { &mut self.stats.static_rows } else { &mut self.stats.rows };
        *counts.entry(paths::key(path)).or_default() += 1;
        Ok(())
    }

    /// Counts a row kept back in [`columns::Columns`].
    fn count_row(&mut self, path: &EntityPath) {
        *self.stats.rows.entry(paths::key(path)).or_default() += 1;
    }

    /// Sends the rows kept back.
    fn send_columns(&mut self) -> Result<(), RecordError> {
        let Some(stream) = &self.stream else { return Ok(()) };
        self.columns
            .send(stream, self.time_secs)
            .map_err(|(path, source)| RecordError::Log { entity: paths::key(&path), source })
    }

    fn log_at(&mut self, path: &str, row: &dyn AsComponents) -> Result<(), RecordError> {
        self.log_row(&EntityPath::from(path), row, false)
    }

    fn take_pending(&mut self) -> Result<(), RecordError> {
        self.pending_error.take().map_or(Ok(()), Err)
    }

    // ----- the API ------------------------------------------------------------------------

    /// Sets the time of the rows that follow, on [`TIMELINE`], in seconds. Event changes
    /// pending at the old time are written first when the last row of event points is at
    /// least [`EVENT_ROWS_EVERY_SECS`] old (every scan writes them too, so with scans at that
    /// rate or faster the points change once per scan); the rows kept back are sent when
    /// [`COLUMN_ROWS_EVERY_SECS`] have passed since the last send. A non-finite time is ignored (and
    /// counted in [`RecordStats::skipped_invalid`]); an error writing the pending events is
    /// returned by the next call that can fail.
    pub fn set_time(&mut self, t_secs: f64) {
        if !t_secs.is_finite() {
            self.stats.skipped_invalid += 1;
            return;
        }
        if t_secs - self.events_written_at >= EVENT_ROWS_EVERY_SECS
            && let Err(e) = self.flush_events()
        {
            self.pending_error.get_or_insert(e);
        }
        if self.columns.due(t_secs)
            && let Err(e) = self.send_columns()
        {
            self.pending_error.get_or_insert(e);
        }
        self.time_secs = t_secs;
        if let Some(stream) = &self.stream {
            stream.set_duration_secs(TIMELINE, t_secs);
        }
    }

    /// A line on [`paths::LOG`] (task changes, say) at `level` (`"INFO"`, `"WARN"`, ...;
    /// upper-cased).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_text(&mut self, level: &str, text: &str) -> Result<(), RecordError> {
        self.take_pending()?;
        let row = TextLog::new(text).with_level(level.to_uppercase());
        self.log_at(paths::LOG, &row)
    }

    /// One point of each modality's event-count series, `plots/events/<modality>`, for the
    /// modalities whose count changed since the last call (kept back and sent as columns,
    /// [`COLUMN_ROWS_EVERY_SECS`]).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses a row.
    pub fn log_counts(&mut self, per_modality: &[(String, u64)]) -> Result<(), RecordError> {
        self.take_pending()?;
        for (modality, count) in per_modality {
            let path = paths::event_count(modality);
            let key = paths::key(&path);
            if !self.named_series.contains(&key) {
                let c = self.palette.rgb(modality);
                let style = SeriesLines::new().with_names([modality.as_str()]).with_colors([rgb(c)]);
                self.log_row(&path, &style, true)?;
                self.named_series.insert(key.clone());
            }
            // A count only changes when an event arrives: a row then, not every scan.
            if self.last_counts.get(&key) != Some(count) {
                self.columns.push_scalar(&path, self.time_secs, *count as f64);
                self.count_row(&path);
                self.last_counts.insert(key, *count);
            }
        }
        Ok(())
    }

    /// A ground-truth source's position in the world frame, a labelled point at
    /// `world/sources/<name>` (its own entity, so it can be hidden). Non-finite positions are
    /// skipped (and counted).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_source(&mut self, name: &str, position: [f64; 3]) -> Result<(), RecordError> {
        self.take_pending()?;
        if !position.iter().all(|x| x.is_finite()) {
            self.stats.skipped_invalid += 1;
            return Ok(());
        }
        let p = [position[0] as f32, position[1] as f32, position[2] as f32];
        let path = paths::source(name);
        if self.sources_styled.insert(name.to_owned()) {
            let style =
                Points3D::update_fields().with_labels([name]).with_radii([0.04]).with_colors([rgb(SOURCE_COLOUR)]);
            self.log_row(&path, &style, true)?;
        }
        self.columns.push_point(&path, self.time_secs, p);
        self.count_row(&path);
        Ok(())
    }
}

/// Smallest change of a pose, metres or radians, that is written again.
pub const POSE_TOLERANCE: f64 = 1e-4;

/// Whether `now` differs from `last` (or there is none) by more than [`POSE_TOLERANCE`]: a
/// pose that moved less is not worth a row.
#[must_use]
pub fn moved(last: Option<&Isometry3<f64>>, now: &Isometry3<f64>) -> bool {
    last.is_none_or(|last| {
        (last.translation.vector - now.translation.vector).norm() > POSE_TOLERANCE
            || last.rotation.angle_to(&now.rotation) > POSE_TOLERANCE
    })
}

/// `Transform3D` of a pose, `None` when a number is not finite.
fn transform_of(pose: &Isometry3<f64>) -> Option<Transform3D> {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    let numbers = [t.x, t.y, t.z, q.i, q.j, q.k, q.w];
    if !numbers.iter().all(|x| x.is_finite()) {
        return None;
    }
    Some(Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_name_module_and_identity() {
        assert_eq!(event_label("face_detection", Some("kim")), "face_detection kim");
        assert_eq!(event_label("ir_motion", None), "ir_motion");
    }

    #[test]
    fn non_finite_poses_are_refused() {
        let mut pose = Isometry3::identity();
        assert!(transform_of(&pose).is_some());
        pose.translation.vector.x = f64::NAN;
        assert!(transform_of(&pose).is_none());
    }

    #[test]
    fn a_count_series_gets_a_row_only_when_the_count_changes() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let mut rec = Recorder::create(&dir.path().join("counts.rrd"), "ses_test").expect("a recorder");
        for step in 0..20u64 {
            rec.set_time(step as f64 * 0.1);
            rec.log_counts(&[("ir".to_owned(), step / 2)]).expect("a row");
        }
        assert_eq!(rec.stats().rows_of("plots/events/ir"), 10);
        rec.finish().expect("the recording closes");
    }
}
