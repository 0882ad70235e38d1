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

mod blueprint;
mod colour;
mod columns;
mod error;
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
pub use robot::{COLLISION, RobotLink, SENSORS as SENSOR_GROUP, VISUAL, VisualShape};
pub use shapes::{LinkShape, frustum_strips};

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

/// A live event as the recorder draws it.
#[derive(Debug, Clone, Copy)]
struct LiveEvent {
    position: [f32; 3],
    class: u16,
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

/// An event's label: `"spm identifier"`, or `"spm"` without an identifier.
fn event_label(spm: &str, identifier: Option<&str>) -> String {
    match identifier {
        Some(id) => format!("{spm} {id}"),
        None => spm.to_owned(),
    }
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

    /// Writes the live events as one row if they changed since the last write.
    fn flush_events(&mut self) -> Result<(), RecordError> {
        if !self.events_dirty {
            return Ok(());
        }
        let path = EntityPath::from(paths::EVENTS);
        if !self.event_radius_logged {
            self.log_row(&path, &Points3D::update_fields().with_radii([0.012]), true)?;
            self.event_radius_logged = true;
        }
        if self.classes_dirty {
            // Static, and a superset of every earlier one: class ids never change meaning.
            let context = AnnotationContext::new(
                self.class_descriptions
                    .iter()
                    .map(|(id, label, c)| (*id, label.as_str(), rerun::datatypes::Rgba32::from_rgb(c[0], c[1], c[2]))),
            );
            self.log_row(&path, &context, true)?;
            self.classes_dirty = false;
        }
        let count = self.live.len() as u64;
        self.columns.push_points(&path, self.time_secs, self.live.values().map(|e| (e.position, e.class)));
        self.count_row(&path);
        self.stats.event_points += count;
        self.events_dirty = false;
        self.events_written_at = self.time_secs;
        Ok(())
    }

    fn class_of(&mut self, e: &Event) -> u16 {
        let key: ClassKey = (e.sensor.clone(), e.spm.clone(), e.identifier.clone());
        if let Some(&id) = self.classes.get(&key) {
            return id;
        }
        // Class 0 is left out (it means "background" to segmentation images); past u16::MAX
        // classes, new ones share the last.
        let Ok(id) = u16::try_from(self.classes.len() + 1) else { return u16::MAX };
        let colour = self.palette.rgb(&e.sensor);
        self.class_descriptions.push((id, event_label(&e.spm, e.identifier.as_deref()), colour));
        self.classes.insert(key, id);
        self.classes_dirty = true;
        id
    }

    // ----- the API ------------------------------------------------------------------------

    /// Logs the dome as static meshes of the unit sphere ([`paths::DOME`] and one per layer,
    /// sharing its geometry) and the root's view coordinates (x forward, y left, z up); the
    /// blueprint ([`send_blueprint`]) follows at [`Recorder::finish`]. Call once; a second call with a dome of the same frequency does
    /// nothing, one with another dome replaces the geometry. [`Recorder::log_scan`] calls it
    /// with the SES's dome if nothing was logged yet.
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses a row.
    pub fn log_dome(&mut self, dome: &Dome) -> Result<(), RecordError> {
        self.take_pending()?;
        if self.dome_units.is_some() && self.dome_frequency == dome.frequency().get() {
            return Ok(());
        }
        let units: Vec<[f32; 3]> =
            dome.nodes().iter().map(|n| [n.unit.x as f32, n.unit.y as f32, n.unit.z as f32]).collect();
        let triangles: Vec<[u32; 3]> = dome.faces().iter().map(|f| f.map(ses_core::NodeId::get)).collect();
        self.log_row(&EntityPath::from(paths::ROOT), &ViewCoordinates::FLU(), true)?;
        // Geometry only: vertex colours are temporal, and static colours would shadow them.
        let mesh = Mesh3D::new(units.iter().copied())
            .with_triangle_indices(triangles.iter().copied())
            .with_vertex_normals(units.iter().copied());
        for layer in Layer::ALL {
            self.log_row(&EntityPath::from(layer.path()), &mesh, true)?;
        }
        if self.streaming
            && let Some(stream) = &self.stream
        {
            // A viewer gets its layout now (a file's comes at `finish`, framed).
            blueprint_to(stream, &self.application_id, &WorldView::default())?;
        }
        self.dome_units = Some(units);
        self.dome_frequency = dome.frequency().get();
        self.last_colours = Default::default();
        Ok(())
    }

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

    /// Logs one attention scan: the vertex colours of the dome (salience) and of each layer
    /// mesh (incidence, task relevance, `1 - H`) from [`Ses::layers`]; the focus arrow and
    /// node, and the binding strip, when they change; the focus salience on
    /// [`paths::FOCUS_SALIENCE`] (0 without a focus), every scan; and a [`paths::LOG`] line for
    /// each change of focus and each new binding. A layer whose colours did not change since
    /// its last row is not logged again.
    ///
    /// # Errors
    /// [`RecordError::DomeMismatch`] when the SES's dome is not the one logged;
    /// [`RecordError::Log`] when rerun refuses a row.
    pub fn log_scan(&mut self, ses: &Ses, scan: &Scan) -> Result<(), RecordError> {
        self.take_pending()?;
        self.flush_events()?;
        if self.dome_units.is_none() {
            self.log_dome(ses.dome())?;
        }
        let logged = self.dome_units.as_ref().map_or(0, Vec::len);
        if logged != ses.dome().node_count() {
            return Err(RecordError::DomeMismatch { logged, ses: ses.dome().node_count() });
        }

        // Salience every scan, from the SES's incremental map (O(nodes)); the toggled layers
        // (incidence, task relevance, habituation) need a pass over every live event, so
        // they are recomputed every LAYER_EVERY-th scan.
        let all_layers = self.stats.scans.is_multiple_of(LAYER_EVERY);
        let layers = if all_layers { Some(ses.layers()) } else { None };
        let salience = match &layers {
            Some(l) => std::borrow::Cow::Borrowed(&l.salience),
            None => std::borrow::Cow::Owned(ses.salience()),
        };
        let mut scratch = std::mem::take(&mut self.colour_scratch);
        for (i, layer) in Layer::ALL.into_iter().enumerate() {
            let values: &[f64] = match (layer, &layers) {
                (Layer::Salience, _) => &salience,
                (Layer::Incidence, Some(l)) => &l.incidence,
                (Layer::TaskRelevance, Some(l)) => &l.task_relevance,
                (Layer::Habituation, Some(l)) => &l.habituation,
                (_, None) => continue,
            };
            scratch.clear();
            if layer == Layer::Habituation {
                scratch.extend(values.iter().map(|&h| colour::ramp_table(1.0 - h)));
            } else {
                scratch.extend(values.iter().map(|&x| colour::ramp_table(colour::saturate(x, SALIENCE_HALF))));
            }
            if self.last_colours[i] != scratch {
                let path = EntityPath::from(layer.path());
                self.columns.push_colours(&path, self.time_secs, &scratch);
                self.count_row(&path);
                std::mem::swap(&mut self.last_colours[i], &mut scratch);
            }
        }
        self.colour_scratch = scratch;

        self.log_focus(ses, scan)?;
        self.log_binding(ses, scan)?;

        if self.named_series.insert(paths::FOCUS_SALIENCE.to_owned()) {
            let names = SeriesLines::new().with_names(["focus salience"]);
            self.log_row(&EntityPath::from(paths::FOCUS_SALIENCE), &names, true)?;
        }
        let salience = scan.focus.as_ref().map_or(0.0, |f| f.salience);
        let path = EntityPath::from(paths::FOCUS_SALIENCE);
        self.columns.push_scalar(&path, self.time_secs, salience);
        self.count_row(&path);
        self.stats.scans += 1;
        if self.columns.due(self.time_secs) {
            self.send_columns()?;
        }
        Ok(())
    }

    fn log_focus(&mut self, ses: &Ses, scan: &Scan) -> Result<(), RecordError> {
        let node = scan.focus.as_ref().map(|f| f.node);
        if node == self.last_focus && self.stats.scans > 0 {
            return Ok(());
        }
        let first_scan = self.stats.scans == 0;
        self.last_focus = node;
        match &scan.focus {
            Some(focus) => {
                let unit = ses.dome().node(focus.node).unit;
                let unit = [unit.x as f32, unit.y as f32, unit.z as f32];
                let arrow = Arrows3D::from_vectors([scaled(unit, FOCUS_ARROW_LENGTH)])
                    .with_origins([[0.0, 0.0, 0.0]])
                    .with_colors([rgb(FOCUS_COLOUR)])
                    .with_radii([0.01]);
                self.log_at(paths::FOCUS, &arrow)?;
                let label = format!("node {} (az {:.1}, el {:.1})", focus.node, focus.az_deg, focus.el_deg);
                let point = Points3D::new([scaled(unit, FOCUS_POINT_RADIUS)])
                    .with_colors([rgb(FOCUS_COLOUR)])
                    .with_radii([0.035])
                    .with_labels([label]);
                self.log_at(paths::FOCUS_NODE, &point)?;
                let text = format!(
                    "focus: node {} at az {:.1} el {:.1} deg, salience {:.3}, {} contributing events",
                    focus.node,
                    focus.az_deg,
                    focus.el_deg,
                    focus.salience,
                    focus.contributors.len()
                );
                self.log_at(paths::LOG, &TextLog::new(text).with_level(rerun::TextLogLevel::INFO))?;
            }
            None => {
                self.log_at(paths::FOCUS, &Arrows3D::clear_fields())?;
                self.log_at(paths::FOCUS_NODE, &Points3D::clear_fields())?;
                if !first_scan {
                    let text = "focus: none (nothing salient)";
                    self.log_at(paths::LOG, &TextLog::new(text).with_level(rerun::TextLogLevel::INFO))?;
                }
            }
        }
        Ok(())
    }

    fn log_binding(&mut self, ses: &Ses, scan: &Scan) -> Result<(), RecordError> {
        let events = scan.binding.as_ref().map(|b| b.events.clone());
        if events == self.last_binding && self.stats.scans > 0 {
            return Ok(());
        }
        self.last_binding.clone_from(&events);
        let Some(binding) = &scan.binding else {
            return self.log_at(paths::BINDING, &LineStrips3D::clear_fields());
        };
        let mut strip = Vec::with_capacity(binding.events.len() + 1);
        let mut names = Vec::with_capacity(binding.events.len());
        for id in &binding.events {
            if let Some(e) = ses.event(*id) {
                strip.push(scaled(unit_of(e.az_deg, e.el_deg.unwrap_or(0.0)), BINDING_RADIUS));
                names.push(format!("#{id} {}", event_label(&e.spm, e.identifier.as_deref())));
            } else if let Some(live) = self.live.get(id) {
                strip.push(scaled(live.position, BINDING_RADIUS / EVENT_RADIUS));
                names.push(format!("#{id}"));
            }
        }
        if strip.len() == 1 {
            // One event: draw it from the focus node, so the group is still visible.
            let unit = ses.dome().node(binding.node).unit;
            strip.insert(0, scaled([unit.x as f32, unit.y as f32, unit.z as f32], BINDING_RADIUS));
        }
        let label = format!("bound: {}", names.join(" + "));
        let strips = LineStrips3D::new([strip])
            .with_colors([rgb(BINDING_COLOUR)])
            .with_radii([0.006])
            .with_labels([label.clone()]);
        self.log_at(paths::BINDING, &strips)?;
        let text =
            format!("{label} at node {}, detected {:.2}..{:.2} s", binding.node, binding.t_first, binding.t_last);
        self.log_at(paths::LOG, &TextLog::new(text).with_level(rerun::TextLogLevel::INFO))
    }

    /// Adds an event to the live set drawn on [`paths::EVENTS`]: a point at its actual
    /// (az, el) (el 0 for one-dimensional events), coloured by modality and labelled
    /// `"spm identifier"` through the entity's annotation context. Written at the next
    /// `set_time`, `log_scan` or `finish`. Logging the same id again moves its point.
    ///
    /// # Errors
    /// An error left pending by [`Recorder::set_time`].
    pub fn log_event(&mut self, e: &Event) -> Result<(), RecordError> {
        self.take_pending()?;
        let el_deg = e.el_deg.unwrap_or(0.0);
        if !e.az_deg.is_finite() || !el_deg.is_finite() {
            self.stats.skipped_invalid += 1;
            return Ok(());
        }
        let class = self.class_of(e);
        let position = scaled(unit_of(e.az_deg, el_deg), EVENT_RADIUS);
        self.live.insert(e.id, LiveEvent { position, class });
        self.events_dirty = true;
        self.stats.events_logged += 1;
        Ok(())
    }

    /// Removes purged events from the live set (ids not in it are ignored); the next write of
    /// [`paths::EVENTS`] leaves them out, which is how a purge shows.
    ///
    /// # Errors
    /// An error left pending by [`Recorder::set_time`].
    pub fn log_purge(&mut self, ids: &[EventId]) -> Result<(), RecordError> {
        self.take_pending()?;
        for id in ids {
            if self.live.remove(id).is_some() {
                self.stats.events_purged += 1;
                self.events_dirty = true;
            }
        }
        Ok(())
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
fn blueprint_to(
    stream: &rerun::RecordingStream,
    app: &rerun::ApplicationId,
    view: &WorldView,
) -> Result<(), RecordError> {
    send_blueprint(stream, app.clone(), view).map_err(|source| RecordError::Log { entity: "blueprint".into(), source })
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
