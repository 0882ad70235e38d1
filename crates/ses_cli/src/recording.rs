//! `ses run --rrd`: the run logged to a Rerun recording as it happens.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use ses_core::{EventId, Scan, Ses};
use ses_rerun::{LinkShape, RecordError, Recorder};
use ses_sim::runner::{Observer, ObserverError};
use ses_sim::sim::{ShapeKind, Simulation};

/// A drawn robot shape: its name, its link's index in the model, link_from_drawn, and the
/// pose last logged.
type DrawnShape = (String, usize, Isometry3<f64>, Option<Isometry3<f64>>);

/// Logs what the runner reports into a recording.
pub struct Recording {
    recorder: Recorder,
    per_modality: BTreeMap<String, u64>,
    shapes: Vec<DrawnShape>,
    shapes_logged: bool,
    /// What was last logged of each robot shape, sensor and source: rows are written only
    /// when something moved (most links and sensors stand still most of the time).
    last_poses: BTreeMap<String, Isometry3<f64>>,
}

/// Moves smaller than this (metres, or radians of rotation) are not logged again.
const POSE_TOLERANCE: f64 = 1e-4;

fn moved(last: Option<&Isometry3<f64>>, now: &Isometry3<f64>) -> bool {
    last.is_none_or(|last| {
        (last.translation.vector - now.translation.vector).norm() > POSE_TOLERANCE
            || last.rotation.angle_to(&now.rotation) > POSE_TOLERANCE
    })
}

fn err(e: RecordError) -> ObserverError {
    ObserverError::new(e)
}

impl Recording {
    /// Starts a recording at `path` (written beside it, renamed into place by `finish`).
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let recorder = Recorder::create(path, "ses_testbed")?;
        Ok(Self {
            recorder,
            per_modality: BTreeMap::new(),
            shapes: Vec::new(),
            shapes_logged: false,
            last_poses: BTreeMap::new(),
        })
    }

    /// Closes the recording and moves it into place.
    pub fn finish(self) -> Result<PathBuf, RecordError> {
        self.recorder.finish()
    }

    /// Logs the dome once, before the first step.
    pub fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        self.recorder.log_dome(ses.dome()).map_err(err)
    }

    /// Logs a registered event.
    pub fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        let Some(event) = ses.event(id) else { return Ok(()) };
        self.recorder.set_time(t);
        *self.per_modality.entry(event.sensor.clone()).or_insert(0) += 1;
        self.recorder.log_event(event).map_err(err)
    }

    /// Logs purged events.
    pub fn purge(&mut self, t: f64, ids: &[EventId]) -> Result<(), ObserverError> {
        self.recorder.set_time(t);
        self.recorder.log_purge(ids).map_err(err)
    }

    /// Logs a task change.
    pub fn task(&mut self, t: f64, name: &str, value: f64) -> Result<(), ObserverError> {
        self.recorder.set_time(t);
        self.recorder.log_text("INFO", &format!("task `{name}` value {value}")).map_err(err)
    }

    /// Logs a scan: salience colours, focus, binding, plots.
    pub fn scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        self.recorder.set_time(t);
        self.recorder.log_scan(ses, scan).map_err(err)?;
        let counts: Vec<(String, u64)> = self.per_modality.iter().map(|(k, v)| (k.clone(), *v)).collect();
        self.recorder.log_counts(&counts).map_err(err)
    }

    /// Logs what moved in the world: robot links, sensors, sources.
    pub fn world(&mut self, t: f64, sim: &Simulation) -> Result<(), ObserverError> {
        self.recorder.set_time(t);
        if !self.shapes_logged {
            let names = sim.link_names();
            for (name, kind, link, link_from_drawn) in sim.robot_shapes() {
                let shape = match kind {
                    ShapeKind::Box { half_extents } => LinkShape::Box { half_extents },
                    ShapeKind::Sphere { radius } => LinkShape::Sphere { radius },
                    ShapeKind::Cylinder { radius, half_length } => LinkShape::Cylinder { radius, half_length },
                    ShapeKind::Capsule { radius, half_length } => LinkShape::Capsule { radius, half_length },
                };
                self.recorder.log_link_geometry(&name, shape).map_err(err)?;
                if let Some(index) = names.iter().position(|n| *n == link) {
                    self.shapes.push((name, index, link_from_drawn, None));
                }
            }
            self.shapes_logged = true;
        }
        let links = sim.link_poses_in_order();
        let mut poses: Vec<(String, Isometry3<f64>)> = Vec::new();
        for (name, link, drawn, last) in &mut self.shapes {
            let Some(Some(link_pose)) = links.get(*link) else { continue };
            let pose = link_pose * *drawn;
            if moved(last.as_ref(), &pose) {
                *last = Some(pose);
                poses.push((name.clone(), pose));
            }
        }
        if !poses.is_empty() {
            self.recorder.log_link_poses(&poses).map_err(err)?;
        }
        for (name, pose, fov, range) in sim.sensor_poses() {
            let key = format!("sensor/{name}");
            if moved(self.last_poses.get(&key), &pose) {
                self.recorder.log_sensor_frustum(&name, &pose, fov, range.min(2.0)).map_err(err)?;
                self.last_poses.insert(key, pose);
            }
        }
        for (name, position) in sim.source_positions() {
            let key = format!("source/{name}");
            let pose = Isometry3::translation(position.x, position.y, position.z);
            if moved(self.last_poses.get(&key), &pose) {
                self.recorder.log_source(name, [position.x, position.y, position.z]).map_err(err)?;
                self.last_poses.insert(key, pose);
            }
        }
        Ok(())
    }
}

impl Observer for Recording {
    fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        Recording::start(self, ses)
    }
    fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        Recording::event(self, t, ses, id)
    }
    fn purge(&mut self, t: f64, ids: &[EventId]) -> Result<(), ObserverError> {
        Recording::purge(self, t, ids)
    }
    fn task(&mut self, t: f64, _ses: &Ses, name: &str, value: f64) -> Result<(), ObserverError> {
        Recording::task(self, t, name, value)
    }
    fn scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        Recording::scan(self, t, ses, scan)
    }
    fn world(&mut self, t: f64, sim: &Simulation) -> Result<(), ObserverError> {
        Recording::world(self, t, sim)
    }
}
