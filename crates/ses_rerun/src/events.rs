//! The events layer: every live event in one point cloud, re-logged when the set of live
//! events changes (so purges show), labelled by modality, module and identity.

use super::*;

impl Recorder {
    /// Writes the live events as one row if they changed since the last write.
    pub(crate) fn flush_events(&mut self) -> Result<(), RecordError> {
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

    pub(crate) fn class_of(&mut self, e: &Event) -> u16 {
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
}

/// A live event as the recorder draws it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LiveEvent {
    pub(crate) position: [f32; 3],
    pub(crate) class: u16,
}

/// An event's label: `"spm identifier"`, or `"spm"` without an identifier.
pub(crate) fn event_label(spm: &str, identifier: Option<&str>) -> String {
    match identifier {
        Some(id) => format!("{spm} {id}"),
        None => spm.to_owned(),
    }
}
