//! Retrieval (the SES Manager's queries, spec 3; seed III): live events by SPM, modality,
//! identifier, tag, node, location (rings around the node nearest a direction), direction
//! cone, time range and age, every condition given narrowing the result.

use ses_dome::{Dome, Metric, NodeId, unit_from_az_el};

use crate::event::{Event, EventId};
use crate::spread::Spreads;
use crate::store::Store;

/// A location for [`Query::near`]: the node nearest a direction plus `rings` rings around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Near {
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// Elevation, degrees.
    pub el_deg: f64,
    /// Rings around the nearest node (0 = the node alone).
    pub rings: u32,
}

/// A cone for [`Query::cone`]: events whose actual direction is within `half_angle_deg` of a
/// direction (one-dimensional events are taken at el = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// Elevation, degrees.
    pub el_deg: f64,
    /// Half opening angle, degrees.
    pub half_angle_deg: f64,
}

/// A retrieval query (the SES Manager's). Every field set narrows the result.
///
/// # Example
/// ```
/// use ses_core::{Query, Cone};
/// // "Events within 10 deg of this direction in the last 2 s, from these sensors."
/// let q = Query::default()
///     .cone(Cone { az_deg: 20.0, el_deg: 0.0, half_angle_deg: 10.0 })
///     .within_last(2.0)
///     .sensors(&["sound", "visual"]);
/// assert_eq!(q.sensors.len(), 2);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Query<'a> {
    /// Module name.
    pub spm: Option<&'a str>,
    /// Any of these modalities (empty = any).
    pub sensors: Vec<&'a str>,
    /// Identifier.
    pub identifier: Option<&'a str>,
    /// A tag word.
    pub tag: Option<&'a str>,
    /// Registration node.
    pub node: Option<NodeId>,
    /// Location neighbourhood.
    pub near: Option<Near>,
    /// Direction cone.
    pub cone: Option<Cone>,
    /// Earliest detection time, seconds.
    pub t_from: Option<f64>,
    /// Latest detection time, seconds.
    pub t_to: Option<f64>,
    /// Largest age `(now - t_detect) / L_e`.
    pub max_age: Option<f64>,
    /// Detected no longer than this many seconds ago.
    pub last_secs: Option<f64>,
}

impl<'a> Query<'a> {
    /// Events from this SPM.
    #[must_use]
    pub fn spm(mut self, spm: &'a str) -> Self {
        self.spm = Some(spm);
        self
    }
    /// Events from any of these modalities.
    #[must_use]
    pub fn sensors(mut self, sensors: &[&'a str]) -> Self {
        self.sensors = sensors.to_vec();
        self
    }
    /// Events of one modality.
    #[must_use]
    pub fn sensor(mut self, sensor: &'a str) -> Self {
        self.sensors = vec![sensor];
        self
    }
    /// Events with this identifier.
    #[must_use]
    pub fn identifier(mut self, identifier: &'a str) -> Self {
        self.identifier = Some(identifier);
        self
    }
    /// Events carrying this tag.
    #[must_use]
    pub fn tag(mut self, tag: &'a str) -> Self {
        self.tag = Some(tag);
        self
    }
    /// Events registered at this node.
    #[must_use]
    pub fn node(mut self, node: NodeId) -> Self {
        self.node = Some(node);
        self
    }
    /// Events registered within `rings` rings of the node nearest a direction.
    #[must_use]
    pub fn near(mut self, az_deg: f64, el_deg: f64, rings: u32) -> Self {
        self.near = Some(Near { az_deg, el_deg, rings });
        self
    }
    /// Events whose direction lies in a cone.
    #[must_use]
    pub fn cone(mut self, cone: Cone) -> Self {
        self.cone = Some(cone);
        self
    }
    /// Events detected in `[t_from, t_to]`.
    #[must_use]
    pub fn between(mut self, t_from: f64, t_to: f64) -> Self {
        self.t_from = Some(t_from);
        self.t_to = Some(t_to);
        self
    }
    /// Events no older than this age.
    #[must_use]
    pub fn max_age(mut self, age: f64) -> Self {
        self.max_age = Some(age);
        self
    }
    /// Events detected within the last `secs` seconds.
    #[must_use]
    pub fn within_last(mut self, secs: f64) -> Self {
        self.last_secs = Some(secs);
        self
    }
}

/// A query's view of the SES: the store and the tables it is read through, at one time.
pub(crate) struct Retrieval<'s> {
    pub(crate) store: &'s Store,
    pub(crate) spreads: &'s Spreads,
    pub(crate) dome: &'s Dome,
    pub(crate) metric: Metric,
    pub(crate) frequency: u32,
    /// The SES's clock, seconds.
    pub(crate) now: f64,
}

impl<'s> Retrieval<'s> {
    /// Live events matching every condition of `query`, in id order.
    pub(crate) fn query(&self, query: &Query<'_>) -> Vec<&'s Event> {
        let mut out: Vec<&'s Event> = Vec::new();
        self.query_with(query, |e| out.push(e));
        out.sort_unstable_by_key(|e| e.id);
        out
    }

    /// Ids of the events registered within `rings` rings of the node nearest a direction,
    /// into `out` (cleared first), nearest first.
    pub(crate) fn events_near(&self, az_deg: f64, el_deg: f64, rings: u32, out: &mut Vec<EventId>) {
        out.clear();
        // A direction that is not finite has no events near it.
        let Ok(centre) = self.dome.nearest_az_el(az_deg, el_deg, self.metric) else { return };
        self.spreads.for_each_ring_node(centre, rings, |k| {
            let (front, back) = self.store.by_node[k].as_slices();
            out.extend(front.iter().map(|e| e.0));
            out.extend(back.iter().map(|e| e.0));
        });
    }

    fn query_with(&self, q: &Query<'_>, mut emit: impl FnMut(&'s Event)) {
        let t = self.now;
        let store = self.store;
        let cone_unit = q.cone.map(|c| (unit_from_az_el(c.az_deg, c.el_deg), c.half_angle_deg.to_radians().cos()));
        let accept = |e: &Event| -> bool {
            q.spm.is_none_or(|s| e.spm == s)
                && (q.sensors.is_empty() || q.sensors.contains(&e.sensor.as_str()))
                && q.identifier.is_none_or(|i| e.identifier.as_deref() == Some(i))
                && q.tag.is_none_or(|w| e.tags.binary_search_by(|t| t.as_str().cmp(w)).is_ok())
                && q.node.is_none_or(|n| e.node == n)
                && q.t_from.is_none_or(|a| e.t_detect >= a)
                && q.t_to.is_none_or(|b| e.t_detect <= b)
                && q.max_age.is_none_or(|a| e.age(t) <= a)
                && q.last_secs.is_none_or(|s| t - e.t_detect <= s)
                && cone_unit.is_none_or(|(axis, cos_half)| {
                    unit_from_az_el(e.az_deg, e.el_deg.unwrap_or(0.0)).dot(&axis) >= cos_half
                })
        };
        let mut by_slot = |slot: u32| {
            if let Some(r) = store.records[slot as usize].as_ref()
                && accept(&r.event)
            {
                emit(&r.event);
            }
        };
        if let Some(near) = q.near {
            let Ok(centre) = self.dome.nearest_az_el(near.az_deg, near.el_deg, self.metric) else { return };
            self.spreads
                .for_each_ring_node(centre, near.rings, |k| store.by_node[k].iter().for_each(|&(_, s)| by_slot(s)));
            return;
        }
        if let Some(node) = q.node {
            if let Some(list) = store.by_node.get(node.index()) {
                list.iter().for_each(|&(_, s)| by_slot(s));
            }
            return;
        }
        if let Some(cone) = q.cone
            && cone.half_angle_deg.is_finite()
            && cone.half_angle_deg < 60.0
        {
            // Nodes whose cells can hold a direction inside the cone: those within the cone's
            // angle plus one edge of its axis, found ring by ring.
            let Ok(centre) = self.dome.nearest_az_el(cone.az_deg, cone.el_deg, Metric::Sphere) else { return };
            let edge_deg = 63.434_948_822_922 / f64::from(self.frequency) / 1.6;
            let rings = ((cone.half_angle_deg.max(0.0) / edge_deg).ceil() as u32).saturating_add(2);
            for r in self.dome.ring_neighbourhood(centre, rings) {
                store.by_node[r.node.index()].iter().for_each(|&(_, s)| by_slot(s));
            }
            return;
        }
        let list = q
            .identifier
            .and_then(|i| store.by_identifier.get(i))
            .or_else(|| q.spm.and_then(|s| store.by_spm.get(s)).map(|spm| &spm.ids))
            .or_else(|| q.tag.and_then(|w| store.by_tag.get(w)));
        if let Some(list) = list {
            for &id in &list.ids {
                if let Some(slot) = store.slot(id) {
                    by_slot(slot);
                }
            }
            return;
        }
        if q.identifier.is_some() || q.spm.is_some() || q.tag.is_some() {
            return;
        }
        for slot in store.slots.iter() {
            by_slot(slot);
        }
    }
}
