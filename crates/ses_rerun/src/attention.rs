//! The attention layers: the dome logged once as a mesh, then its per-node salience,
//! incidence, task relevance and habituation as vertex colours at each scan, the focus of
//! attention and its contributors, and the bound group.

use super::*;

impl Recorder {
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

    pub(crate) fn log_focus(&mut self, ses: &Ses, scan: &Scan) -> Result<(), RecordError> {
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

    pub(crate) fn log_binding(&mut self, ses: &Ses, scan: &Scan) -> Result<(), RecordError> {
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
}
