//! The recorder's frequent rows, kept back and sent as columns.
//!
//! Four kinds of row come at every scan or nearly: the vertex colours of the dome and of its
//! layers, the scalar series (focus salience, event counts), the live events' point cloud and
//! the positions of the moving sources.
//! Logged one by one, each row is serialized on the simulation's thread and handed to rerun's
//! batcher through a channel (a thread wake-up per row); together they cost more than the run
//! being recorded. Here they are appended to plain vectors, and every
//! [`COLUMN_ROWS_EVERY_SECS`] of simulated time (and at the end) each entity's rows go to rerun
//! as one chunk with `send_columns`: one serialization and one hand-over per entity and
//! period, the same rows and times in the file.

use std::collections::BTreeMap;
use std::sync::Arc;

use rerun::Loggable as _;
use rerun::components::Position3D;
use rerun::external::arrow::array::{ArrayRef, FixedSizeListArray, Float32Array, UInt16Array, UInt32Array};
use rerun::external::arrow::datatypes::DataType;
use rerun::{Color, EntityPath, Mesh3D, Points3D, RecordingStream, Scalars, SerializedComponentBatch, TimeColumn};

use crate::TIMELINE;

/// Rows of the frequent entities are sent as columns once this much simulated time has
/// passed since the last send (and by `Recorder::finish`), when recording to a file only. A
/// recorder that also streams to a viewer sends them at every scan.
pub const COLUMN_ROWS_EVERY_SECS: f64 = 5.0;

/// Rows of one scalar series.
#[derive(Debug, Default)]
struct ScalarRows {
    times: Vec<f64>,
    values: Vec<f64>,
}

/// Rows of one mesh's vertex colours.
#[derive(Debug, Default)]
struct ColourRows {
    times: Vec<f64>,
    /// Packed RGBA, as rerun's `Color` holds it.
    colours: Vec<u32>,
    lengths: Vec<usize>,
}

/// Rows of one point cloud, with class ids or (a moving source) without.
#[derive(Debug, Default)]
struct PointRows {
    times: Vec<f64>,
    positions: Vec<[f32; 3]>,
    classes: Vec<u16>,
    lengths: Vec<usize>,
}

/// The rows kept back, per entity.
#[derive(Debug)]
pub(crate) struct Columns {
    scalars: BTreeMap<EntityPath, ScalarRows>,
    colours: BTreeMap<EntityPath, ColourRows>,
    points: BTreeMap<EntityPath, PointRows>,
    /// Simulated time of the last send.
    sent_at: Option<f64>,
    /// Simulated seconds between sends.
    every: f64,
}

/// What failed while sending: the entity and rerun's error.
pub(crate) type SendError = (EntityPath, rerun::RecordingStreamError);

impl Columns {
    /// Rows sent every `every` simulated seconds (0: at each scan).
    pub(crate) fn every(every: f64) -> Self {
        Self { scalars: BTreeMap::new(), colours: BTreeMap::new(), points: BTreeMap::new(), sent_at: None, every }
    }

    pub(crate) fn push_scalar(&mut self, path: &EntityPath, t: f64, value: f64) {
        let rows = self.scalars.entry(path.clone()).or_default();
        rows.times.push(t);
        rows.values.push(value);
    }

    pub(crate) fn push_colours(&mut self, path: &EntityPath, t: f64, colours: &[Color]) {
        let rows = self.colours.entry(path.clone()).or_default();
        rows.times.push(t);
        rows.colours.extend(colours.iter().map(|c| c.0.0));
        rows.lengths.push(colours.len());
    }

    /// One point, without a class id (its label and colour are static).
    pub(crate) fn push_point(&mut self, path: &EntityPath, t: f64, position: [f32; 3]) {
        let rows = self.points.entry(path.clone()).or_default();
        rows.times.push(t);
        rows.positions.push(position);
        rows.lengths.push(1);
    }

    pub(crate) fn push_points(&mut self, path: &EntityPath, t: f64, points: impl Iterator<Item = ([f32; 3], u16)>) {
        let rows = self.points.entry(path.clone()).or_default();
        rows.times.push(t);
        let before = rows.positions.len();
        for (p, c) in points {
            rows.positions.push(p);
            rows.classes.push(c);
        }
        rows.lengths.push(rows.positions.len() - before);
    }

    /// Whether the rows are due at simulated time `t`.
    pub(crate) fn due(&self, t: f64) -> bool {
        self.sent_at.is_none_or(|sent| t - sent >= self.every)
    }

    /// Sends every row kept back, one chunk per entity, and notes `t` as the time of the send.
    pub(crate) fn send(&mut self, stream: &RecordingStream, t: f64) -> Result<(), SendError> {
        self.sent_at = Some(t);
        for (path, rows) in std::mem::take(&mut self.scalars) {
            let times = TimeColumn::new_duration_secs(TIMELINE, rows.times);
            let columns = Scalars::new(rows.values).columns_of_unit_batches().map_err(|e| (path.clone(), e.into()))?;
            stream.send_columns(path.clone(), [times], columns).map_err(|e| (path, e))?;
        }
        for (path, rows) in std::mem::take(&mut self.colours) {
            let times = TimeColumn::new_duration_secs(TIMELINE, rows.times);
            // The packed colours as they are: rerun's own serializer takes them one by one.
            let array = Arc::new(UInt32Array::from(rows.colours));
            let column = SerializedComponentBatch::new(array, Mesh3D::descriptor_vertex_colors())
                .partitioned(rows.lengths)
                .map_err(|e| (path.clone(), e.into()))?;
            stream.send_columns(path.clone(), [times], [column]).map_err(|e| (path, e))?;
        }
        for (path, rows) in std::mem::take(&mut self.points) {
            let times = TimeColumn::new_duration_secs(TIMELINE, rows.times);
            // As built, in one go: rerun's own serializers take the values one by one.
            let positions = positions_array(rows.positions).map_err(|e| (path.clone(), e))?;
            let mut columns = vec![
                SerializedComponentBatch::new(positions, Points3D::descriptor_positions())
                    .partitioned(rows.lengths.iter().copied())
                    .map_err(|e| (path.clone(), e.into()))?,
            ];
            if !rows.classes.is_empty() {
                let classes = Arc::new(UInt16Array::from(rows.classes));
                columns.push(
                    SerializedComponentBatch::new(classes, Points3D::descriptor_class_ids())
                        .partitioned(rows.lengths)
                        .map_err(|e| (path.clone(), e.into()))?,
                );
            }
            stream.send_columns(path.clone(), [times], columns).map_err(|e| (path, e))?;
        }
        Ok(())
    }
}

/// Positions as rerun's `Position3D` column holds them (three `f32` per point).
fn positions_array(positions: Vec<[f32; 3]>) -> Result<ArrayRef, rerun::RecordingStreamError> {
    let DataType::FixedSizeList(item, 3) = Position3D::arrow_datatype() else {
        return Err(rerun::SerializationError::not_implemented("Position3D", "a column not of three floats").into());
    };
    let values = Float32Array::from(positions.into_iter().flatten().collect::<Vec<f32>>());
    let array = FixedSizeListArray::try_new(item, 3, Arc::new(values), None)
        .map_err(|e| rerun::RecordingStreamError::from(rerun::SerializationError::from(e)))?;
    Ok(Arc::new(array))
}
