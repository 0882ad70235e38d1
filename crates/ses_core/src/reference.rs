//! A slow reference for the attention network (spec 5), independent of the SES's machinery:
//! every node's salience recomputed from the live events alone, read through the public API
//! (each event's direction, node, times, words and the History count the pre-filter gave it),
//! the task table, the options and the dome's distances. It shares none of the SES's caches:
//! no stored task weight, habituation factor or incidence multiplier, no neighbourhood or
//! kernel table, no band spread, no accumulator. The differential tests compare
//! [`crate::Ses::salience`] with it over simulated days; benchmarks time the SES against it.
//!
//! # Example
//! ```
//! use ses_core::{BindingOptions, EventInput, Ses, SesOptions, reference};
//! let mut ses = Ses::new(SesOptions::default(), BindingOptions::default())?;
//! ses.post(EventInput::new("ir_motion", "ir", 30.0, Some(5.0)), 1.0)?;
//! ses.advance(2.0)?;
//! for (a, b) in ses.salience().iter().zip(reference::salience(&ses)) {
//!     assert!((a - b).abs() <= 1e-12);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::{BTreeMap, VecDeque};

use ses_dome::{Dome, Metric, NodeId};

use crate::event::Event;
use crate::options::{Decay, OneD, SalienceForm, SesOptions, TaskRelevanceForm};
use crate::ses::{MAX_HABIT_BOOST, Ses};
use crate::tasks::Task;

/// The band of a one-dimensional event (spec 5): elevations from -45 to 10 degrees at its
/// azimuth, sampled every eighth of the dome's node spacing (the icosahedron's edge, atan 2
/// = 63.43 degrees, over the frequency), the last sample at 10 exactly.
const BAND_LOW_DEG: f64 = -45.0;
const BAND_HIGH_DEG: f64 = 10.0;

/// The salience of every node at the SES's present time, without inhibition of return,
/// recomputed from the live events.
#[must_use]
pub fn salience(ses: &Ses) -> Vec<f64> {
    let dome = ses.dome();
    let options = ses.options();
    let t = ses.now();
    let mut out = vec![0.0; dome.node_count()];
    // Spreads of point kernels from a node, by node and width, computed once per call.
    let mut kernels: BTreeMap<(u32, u64), Vec<(usize, f64)>> = BTreeMap::new();
    for event in ses.events() {
        let habituation = options.habituation.value(event.habituation_count);
        let alpha = if event.boosted { (1.0 / habituation).min(MAX_HABIT_BOOST) } else { habituation };
        let a_tr = task_weight(ses.tasks(), event);
        let (alpha, beta) = match (options.task_relevance, options.salience) {
            (TaskRelevanceForm::Multiplicative, _) => (if a_tr > 0.0 { alpha * a_tr } else { alpha }, 0.0),
            (TaskRelevanceForm::Additive, SalienceForm::Paper) => (alpha, a_tr * habituation),
            (TaskRelevanceForm::Additive, SalienceForm::TrImmune | SalienceForm::HabitBoost) => (alpha, a_tr),
        };
        let age = (t - event.t_detect) / event.age_limit_secs;
        let decay = match options.decay {
            Decay::Linear => 1.0 - age,
            Decay::Exponential => (-age).exp(),
        };
        let a_i = options.spm.get(&event.spm).and_then(|s| s.a_i).unwrap_or(options.a_i);
        // A one-dimensional event spread as a band: from every node nearest a sample of the
        // band, with a_I halved (spec 5); otherwise from its registration node.
        let band = event.el_deg.is_none() && options.one_d.is_band();
        let (centres, width) =
            if band { (band_nodes(dome, options, event.az_deg), a_i / 2.0) } else { (vec![event.node], a_i) };
        // The event's spread, summed over its centres node by node.
        let mut spread: BTreeMap<usize, f64> = BTreeMap::new();
        for centre in centres {
            let kernel = kernels
                .entry((centre.get(), width.to_bits()))
                .or_insert_with(|| point_kernel(dome, options, centre, width));
            for &(k, weight) in kernel.iter() {
                *spread.entry(k).or_insert(0.0) += weight;
            }
        }
        // A normalised band peaks at 1.
        let peak = spread.values().copied().fold(0.0, f64::max);
        let scale = if band && options.one_d == OneD::NormalisedBand && peak > 0.0 { 1.0 / peak } else { 1.0 };
        for (k, weight) in spread {
            out[k] += weight * scale * (alpha * decay + beta);
        }
    }
    out
}

/// `a_TR` of an event: the largest value among the current tasks one of whose words it
/// carries (0 if none).
fn task_weight(tasks: &[Task], event: &Event) -> f64 {
    tasks
        .iter()
        .filter(|task| task.value > 0.0 && task.words.iter().any(|w| carries(event, w)))
        .map(|task| task.value)
        .fold(0.0, f64::max)
}

/// Whether `word` is the event's SPM, modality, identifier or one of its tags.
fn carries(event: &Event, word: &str) -> bool {
    event.spm == word
        || event.sensor == word
        || event.identifier.as_deref() == Some(word)
        || event.tags.iter().any(|tag| tag == word)
}

/// The kernel `g(E) exp(-D^2 / a_I)` (eq 4.1, 4.2) from `centre` over the nodes within
/// `max_edges` hops, found by a breadth-first search over the dome's neighbours.
fn point_kernel(dome: &Dome, options: &SesOptions, centre: NodeId, a_i: f64) -> Vec<(usize, f64)> {
    let mut hops = vec![u32::MAX; dome.node_count()];
    let mut queue = VecDeque::from([centre]);
    hops[centre.index()] = 0;
    let mut out = Vec::new();
    while let Some(node) = queue.pop_front() {
        let h = hops[node.index()];
        let d = dome.distance_deg(centre, node, options.metric);
        let g = if h == 0 || !options.edge_factor { 1.0 } else { 1.0 / f64::from(h) };
        out.push((node.index(), g * (-(d * d) / a_i).exp()));
        if h == options.max_edges {
            continue;
        }
        for &next in dome.neighbours(node) {
            if hops[next.index()] == u32::MAX {
                hops[next.index()] = h + 1;
                queue.push_back(next);
            }
        }
    }
    out
}

/// The distinct nodes nearest the band's samples at `az_deg`, in order of elevation.
fn band_nodes(dome: &Dome, options: &SesOptions, az_deg: f64) -> Vec<NodeId> {
    // The spacing written out as the SES writes it: on a meridian along a cell boundary
    // (az = 0 on some domes) a sample belongs to whichever cell rounding picks, so the
    // samples must fall on the same elevations bit for bit (atan 2 in degrees, computed,
    // differs in the last place and moved one band's node at frequency 1).
    let step_deg = 63.434_948_822_922 / f64::from(options.frequency.get()) / 8.0;
    let samples = ((BAND_HIGH_DEG - BAND_LOW_DEG) / step_deg).ceil() as u32;
    let mut nodes = Vec::new();
    for s in 0..=samples {
        let el = (BAND_LOW_DEG + f64::from(s) * step_deg).min(BAND_HIGH_DEG);
        let node = match options.metric {
            Metric::Sphere => dome.nearest(&ses_dome::unit_from_az_el(az_deg, el), Metric::Sphere),
            Metric::AzEl => dome.nearest_az_el(az_deg, el, Metric::AzEl),
        };
        // A stored event's azimuth is finite.
        let Ok(node) = node else { continue };
        if !nodes.contains(&node) {
            nodes.push(node);
        }
    }
    nodes
}
