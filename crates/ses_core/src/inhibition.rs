//! Inhibition of return (spec 5, an option the seed names as future work): a node that has
//! held the focus for `dwell` seconds has its salience, and that of the nodes within
//! `radius_edges` of it, scaled by `1 - strength` for `duration` seconds, so the focus moves
//! on.

use ses_dome::{Dome, NodeId};

use crate::focus::Focus;
use crate::options::InhibitionOptions;

/// Inhibited regions as (until when, node indexes).
pub(crate) type Regions = Vec<(f64, Vec<u32>)>;

/// Nodes inhibited until a time.
#[derive(Debug, Clone)]
struct InhibitedRegion {
    until: f64,
    nodes: Vec<u32>,
}

/// The inhibition factor of every node, and what it follows.
#[derive(Debug, Clone)]
pub(crate) struct Inhibition {
    options: InhibitionOptions,
    /// Factor per node: 1, or `1 - strength` where inhibited.
    factor: Vec<f64>,
    regions: Vec<InhibitedRegion>,
    /// The node holding the focus, and since when.
    dwell: Option<(NodeId, f64)>,
}

impl Inhibition {
    /// No node inhibited, on a dome of `nodes` nodes.
    pub(crate) fn new(options: InhibitionOptions, nodes: usize) -> Self {
        Self { options, factor: vec![1.0; nodes], regions: Vec::new(), dwell: None }
    }

    /// Whether inhibition of return is on.
    #[inline]
    pub(crate) fn on(&self) -> bool {
        self.options.on
    }

    /// The factor per node.
    #[inline]
    pub(crate) fn factors(&self) -> &[f64] {
        &self.factor
    }

    /// The inhibited regions (until when, which nodes) and the dwell being timed.
    pub(crate) fn state(&self) -> (Regions, Option<(NodeId, f64)>) {
        (self.regions.iter().map(|r| (r.until, r.nodes.clone())).collect(), self.dwell)
    }

    /// Restores regions and dwell as [`Inhibition::state`] gave them; node indexes outside
    /// the dome are skipped.
    pub(crate) fn restore(&mut self, regions: Regions, dwell: Option<(NodeId, f64)>) {
        let n = self.factor.len();
        self.regions = regions
            .into_iter()
            .map(|(until, nodes)| InhibitedRegion {
                until,
                nodes: nodes.into_iter().filter(|&k| (k as usize) < n).collect(),
            })
            .collect();
        self.dwell = dwell;
        self.factor.iter_mut().for_each(|f| *f = 1.0);
        let factor = 1.0 - self.options.strength;
        for region in &self.regions {
            for &k in &region.nodes {
                self.factor[k as usize] = factor;
            }
        }
    }

    /// Releases the regions whose time is up at `t`.
    pub(crate) fn expire(&mut self, t: f64) {
        if !self.options.on || self.regions.is_empty() {
            return;
        }
        let before = self.regions.len();
        self.regions.retain(|r| r.until > t);
        if self.regions.len() != before {
            self.factor.iter_mut().for_each(|f| *f = 1.0);
            let factor = 1.0 - self.options.strength;
            for region in &self.regions {
                for &k in &region.nodes {
                    self.factor[k as usize] = factor;
                }
            }
        }
    }

    /// Follows the focus found at `t`: once one node has held it for `dwell` seconds, that
    /// node's neighbourhood is inhibited.
    pub(crate) fn track(&mut self, focus: Option<&Focus>, t: f64, dome: &Dome) {
        if !self.options.on {
            return;
        }
        let Some(focus) = focus else {
            self.dwell = None;
            return;
        };
        match self.dwell {
            Some((node, since)) if node == focus.node => {
                if t - since >= self.options.dwell {
                    let nodes: Vec<u32> =
                        dome.ring_neighbourhood(node, self.options.radius_edges).iter().map(|r| r.node.get()).collect();
                    let factor = 1.0 - self.options.strength;
                    for &k in &nodes {
                        self.factor[k as usize] = factor;
                    }
                    self.regions.push(InhibitedRegion { until: t + self.options.duration, nodes });
                    self.dwell = None;
                }
            }
            _ => self.dwell = Some((focus.node, t)),
        }
    }
}
