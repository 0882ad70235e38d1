//! `ses run --rrd`: the run logged to a Rerun recording as it happens.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use ses_core::{EventId, Scan, Ses};
use ses_rerun::{RecordError, Recorder, RobotLink, VisualShape, moved};
use ses_sim::robot::VisualGeometry;
use ses_sim::runner::{Observer, ObserverError};
use ses_sim::sim::Simulation;

/// Logs what the runner reports into a recording.
pub struct RerunObserver {
    recorder: Recorder,
    per_modality: BTreeMap<String, u64>,
    /// Whether the robot's tree, visuals, collision shapes and sensor mounts were logged.
    robot_logged: bool,
    /// What was last logged of each source: rows are written only when it moved.
    last_poses: BTreeMap<String, Isometry3<f64>>,
    /// Whether the robot's collision shapes are logged (a layer of their own).
    collision: bool,
}

fn err(e: RecordError) -> ObserverError {
    ObserverError::new(e)
}

impl RerunObserver {
    /// Starts a recording at `path` (written beside it, renamed into place by `finish`).
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        Self::open(Some(path), None)
    }

    /// Starts a recording to a file, to a running Rerun viewer (its gRPC proxy URL), or both.
    pub fn open(path: Option<&Path>, live: Option<&str>) -> Result<Self, RecordError> {
        let recorder = Recorder::open(path, live, "ses_testbed")?;
        Ok(Self {
            recorder,
            per_modality: BTreeMap::new(),
            robot_logged: false,
            last_poses: BTreeMap::new(),
            collision: false,
        })
    }

    /// Also logs the robot's collision shapes, as a layer of their own that the default view
    /// leaves out (`ses run --rrd-collision`). Off by default: the collision shapes of most
    /// robots repeat their visuals, and each is an entity the file and the viewer pay for.
    #[must_use]
    pub fn with_collision(mut self, collision: bool) -> Self {
        self.collision = collision;
        self
    }

    /// Closes the recording and moves its file into place (`None`: a viewer only).
    pub fn finish(self) -> Result<Option<PathBuf>, RecordError> {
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

    /// Logs the robot once: its link tree, the URDF's visual geometry (meshes and primitives,
    /// static), its collision shapes (a layer of their own, when asked for) and its sensors'
    /// mounts.
    fn log_robot(&mut self, sim: &Simulation) -> Result<(), ObserverError> {
        let links: Vec<RobotLink> =
            sim.robot_links().into_iter().map(|(name, parent)| RobotLink { name, parent }).collect();
        self.recorder.set_robot(&links);
        if let Some(visuals) = sim.robot_visuals() {
            let mut per_link = vec![0usize; links.len()];
            for visual in &visuals.visuals {
                let link = visual.link;
                match &visual.geometry {
                    VisualGeometry::Primitive(kind) => {
                        let index = next(&mut per_link, link);
                        let shape = VisualShape::Shape(*kind);
                        self.recorder
                            .log_link_visual(link, index, &visual.link_from_visual, shape, visual.rgba)
                            .map_err(err)?;
                    }
                    VisualGeometry::Meshes(meshes) => {
                        for mesh in meshes {
                            let index = next(&mut per_link, link);
                            let shape = VisualShape::Mesh {
                                positions: &mesh.positions,
                                normals: &mesh.normals,
                                triangles: &mesh.triangles,
                            };
                            // The URDF's material wins over the file's own colour, as in RViz.
                            let rgba = visual.rgba.or(mesh.rgba);
                            self.recorder
                                .log_link_visual(link, index, &visual.link_from_visual, shape, rgba)
                                .map_err(err)?;
                        }
                    }
                }
            }
            // A link the URDF draws with nothing is drawn by its collision shapes.
            let drawn: Vec<bool> = per_link.iter().map(|&n| n > 0).collect();
            let names = sim.link_names().iter().map(|n| (*n).to_owned()).collect::<Vec<_>>();
            for drawn_shape in sim.robot_shapes() {
                let Some(index) = names.iter().position(|n| *n == drawn_shape.link) else { continue };
                let shape = drawn_shape.shape;
                let (shape_index, link_from_drawn) = (drawn_shape.index, drawn_shape.link_from_drawn);
                if self.collision {
                    self.recorder.log_link_collision(index, shape_index, &link_from_drawn, shape).map_err(err)?;
                }
                if !drawn[index] {
                    let visual = next(&mut per_link, index);
                    self.recorder
                        .log_link_visual(index, visual, &link_from_drawn, VisualShape::Shape(shape), None)
                        .map_err(err)?;
                }
            }
            // What could not be drawn goes to the recording's own log.
            for warning in &visuals.warnings {
                self.recorder.log_text("WARN", warning).map_err(err)?;
            }
        }
        if let Some((link, link_from_ses)) = sim.ses_frame_mount() {
            self.recorder.log_ses_frame(link, &link_from_ses).map_err(err)?;
        }
        for m in sim.sensor_mounts() {
            self.recorder
                .log_sensor_mount(&m.name, m.link, &m.link_from_sensor, m.fov_deg, m.range_m.min(2.0))
                .map_err(err)?;
        }
        // The world view framed on the robot and the sources around it, with the SES origin.
        let mut points: Vec<nalgebra::Vector3<f64>> =
            sim.link_poses().into_iter().map(|(_, pose)| pose.translation.vector).collect();
        points.extend(sim.source_positions().into_iter().map(|(_, p)| p));
        points.push(nalgebra::Vector3::zeros());
        let (lo, hi) = points.iter().fold(
            (nalgebra::Vector3::repeat(f64::INFINITY), nalgebra::Vector3::repeat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        let centre = (lo + hi) / 2.0;
        let radius = ((hi - lo).norm() / 2.0).max(0.5);
        self.recorder.frame_world([centre.x, centre.y, centre.z], radius).map_err(err)?;
        self.robot_logged = true;
        Ok(())
    }

    /// Logs what moved in the world: the robot's joints (a link's transform only when its
    /// joint moved) and the sources.
    pub fn world(&mut self, t: f64, sim: &Simulation) -> Result<(), ObserverError> {
        self.recorder.set_time(t);
        if !self.robot_logged {
            self.log_robot(sim)?;
        }
        for (link, pose) in sim.link_local_poses().iter().enumerate() {
            self.recorder.log_link_transform(link, pose).map_err(err)?;
        }
        for (name, position) in sim.source_positions() {
            let pose = Isometry3::translation(position.x, position.y, position.z);
            if moved(self.last_poses.get(name), &pose) {
                self.recorder.log_source(name, [position.x, position.y, position.z]).map_err(err)?;
                self.last_poses.insert(name.to_owned(), pose);
            }
        }
        Ok(())
    }
}

/// The next free visual index of `link`.
fn next(per_link: &mut [usize], link: usize) -> usize {
    let index = per_link[link];
    per_link[link] += 1;
    index
}

impl Observer for RerunObserver {
    fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        RerunObserver::start(self, ses)
    }
    fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        RerunObserver::event(self, t, ses, id)
    }
    fn purge(&mut self, t: f64, ids: &[EventId]) -> Result<(), ObserverError> {
        RerunObserver::purge(self, t, ids)
    }
    fn task(&mut self, t: f64, _ses: &Ses, name: &str, value: f64) -> Result<(), ObserverError> {
        RerunObserver::task(self, t, name, value)
    }
    fn scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        RerunObserver::scan(self, t, ses, scan)
    }
    fn world(&mut self, t: f64, sim: &Simulation) -> Result<(), ObserverError> {
        RerunObserver::world(self, t, sim)
    }
}
