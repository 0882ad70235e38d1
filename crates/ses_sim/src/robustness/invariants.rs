//! Invariants checked throughout a run, as an [`Observer`]: salience finite and non-negative,
//! the focus a valid node (the most salient one) or none, no live event with Age >= 1,
//! incremental salience equal to a from-scratch recomputation at sampled scans, and live
//! memory bounded by what was posted within the longest age limit.

use std::collections::{BTreeMap, VecDeque};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use ses_core::{EventId, EventInput, Scan, Ses};

use crate::runner::{Observer, ObserverError};

/// Relative error allowed between incremental and from-scratch salience.
pub const SALIENCE_TOLERANCE: f64 = 1e-9;

/// One broken invariant.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Simulation time, seconds.
    pub t: f64,
    /// Which invariant.
    pub invariant: &'static str,
    /// What was seen.
    pub detail: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "t = {} s: {}: {}", self.t, self.invariant, self.detail)
    }
}

/// Checks invariants at every scan of a run.
#[derive(Debug)]
pub struct InvariantChecker {
    rng: StdRng,
    from_scratch_probability: f64,
    /// Checks made, by invariant.
    pub checks: BTreeMap<&'static str, u64>,
    /// What broke (at most [`Self::MAX_VIOLATIONS`] kept; `violation_count` counts all).
    pub violations: Vec<Violation>,
    /// Every violation seen.
    pub violation_count: u64,
    /// Inputs the SPMs and the replay posted.
    pub inputs: u64,
    /// Inputs the SES accepted.
    pub accepted: u64,
    posted: VecDeque<f64>,
    longest_age_limit: f64,
    age_factor: f64,
    /// Largest number of live events seen.
    pub peak_live: usize,
    /// Node salience (inhibition applied) just before the current scan.
    map_before_scan: Vec<f64>,
    have_map_before_scan: bool,
}

impl InvariantChecker {
    /// Violations kept in full.
    pub const MAX_VIOLATIONS: usize = 50;

    /// A checker that compares salience with a from-scratch recomputation at a share
    /// `from_scratch_probability` of scans (drawn from `seed`, so deterministic).
    #[must_use]
    pub fn new(seed: u64, from_scratch_probability: f64) -> Self {
        Self {
            rng: StdRng::seed_from_u64(seed ^ 0x1a7a_71a7),
            from_scratch_probability: from_scratch_probability.clamp(0.0, 1.0),
            checks: BTreeMap::new(),
            violations: Vec::new(),
            violation_count: 0,
            inputs: 0,
            accepted: 0,
            posted: VecDeque::new(),
            longest_age_limit: 0.0,
            age_factor: 1.0,
            peak_live: 0,
            map_before_scan: Vec::new(),
            have_map_before_scan: false,
        }
    }

    /// Whether no invariant broke.
    #[must_use]
    pub fn ok(&self) -> bool {
        self.violation_count == 0
    }

    /// Total checks made.
    #[must_use]
    pub fn total_checks(&self) -> u64 {
        self.checks.values().sum()
    }

    fn check(&mut self, t: f64, invariant: &'static str, ok: bool, detail: impl FnOnce() -> String) {
        *self.checks.entry(invariant).or_default() += 1;
        if !ok {
            self.violation_count += 1;
            if self.violations.len() < Self::MAX_VIOLATIONS {
                self.violations.push(Violation { t, invariant, detail: detail() });
            }
        }
    }

    /// Adds the checks and violations another checker recorded (the stream's, say).
    pub fn absorb(&mut self, other: &Self) {
        for (name, n) in &other.checks {
            *self.checks.entry(name).or_default() += n;
        }
        self.violation_count += other.violation_count;
        let room = Self::MAX_VIOLATIONS.saturating_sub(self.violations.len());
        self.violations.extend(other.violations.iter().take(room).cloned());
    }

    /// Records a violation found outside the observer (the harness's own checks).
    pub fn record(&mut self, t: f64, invariant: &'static str, ok: bool, detail: impl FnOnce() -> String) {
        self.check(t, invariant, ok, detail);
    }

    fn check_salience(&mut self, t: f64, ses: &Ses, scan: &Scan) {
        let salience = ses.salience();
        let bad = salience.iter().position(|s| !(s.is_finite() && *s >= 0.0));
        self.check(t, "salience_finite_nonnegative", bad.is_none(), || {
            let k = bad.unwrap_or(0);
            format!("node {k} has salience {}", salience[k])
        });
        let nodes = ses.dome().node_count();
        // The map the focus was chosen from (with inhibition of return applied), when the
        // runner showed it before the scan.
        let before = self.have_map_before_scan.then(|| std::mem::take(&mut self.map_before_scan));
        match &scan.focus {
            Some(focus) => {
                let valid = (focus.node.get() as usize) < nodes && focus.salience.is_finite() && focus.salience > 0.0;
                self.check(t, "focus_valid", valid, || {
                    format!("focus node {:?} of {nodes} with salience {}", focus.node, focus.salience)
                });
                // The most salient node of the map the scan chose from wins; ties go to the
                // lowest id. (That map is read before the scan: "habit_boost" salience and age
                // rules change it once binding has found what belongs together. See
                // ses_core's regression test for seed 257.)
                if valid && let Some(before) = &before {
                    let at = before[focus.node.get() as usize];
                    let beaten = before.iter().enumerate().find(|&(k, &s)| {
                        s > at * (1.0 + 1e-12) || (k < focus.node.get() as usize && s >= at * (1.0 + 1e-12) && s > 0.0)
                    });
                    self.check(t, "focus_most_salient", beaten.is_none(), || {
                        let (k, s) = beaten.unwrap_or((0, &0.0));
                        format!("focus node {:?} had {at}, node {k} had {s}", focus.node)
                    });
                }
            }
            None => {
                if let Some(before) = &before {
                    let peak = before.iter().copied().fold(0.0_f64, f64::max);
                    self.check(t, "focus_none_only_when_nothing_salient", peak <= 0.0, || {
                        format!("no focus but the peak salience was {peak}")
                    });
                }
            }
        }
        if let Some(before) = before {
            self.map_before_scan = before;
        }
        if self.from_scratch_probability > 0.0 && self.rng.random_bool(self.from_scratch_probability) {
            let scratch = ses_core::reference::salience(ses);
            let scale = scratch.iter().copied().fold(0.0_f64, f64::max);
            let floor = (1e-6 * scale).max(1e-300);
            let mut worst = (0.0_f64, 0usize);
            for (k, (a, b)) in salience.iter().zip(&scratch).enumerate() {
                let e = (a - b).abs() / b.max(floor);
                if e > worst.0 || e.is_nan() {
                    worst = (e, k);
                }
            }
            self.check(t, "salience_matches_from_scratch", worst.0 <= SALIENCE_TOLERANCE, || {
                let k = worst.1;
                format!(
                    "node {k}: incremental {} vs from scratch {} (relative error {:e})",
                    salience[k], scratch[k], worst.0
                )
            });
        }
    }

    fn check_memory(&mut self, t: f64, ses: &Ses) {
        let mut oldest: Option<(EventId, f64)> = None;
        for e in ses.events() {
            self.longest_age_limit = self.longest_age_limit.max(e.age_limit_secs);
            let age = e.age(t);
            if (age >= 1.0 || age.is_nan()) && oldest.is_none_or(|(_, a)| age > a) {
                oldest = Some((e.id, age));
            }
        }
        self.check(t, "no_live_event_past_its_age", oldest.is_none(), || {
            let (id, age) = oldest.unwrap_or((EventId::default(), 0.0));
            format!("event {id} is live with Age {age}")
        });
        // Every live event was posted within the longest age limit (an age rule may have
        // lengthened it), so live memory is bounded by the posting rate times that limit.
        let window = self.longest_age_limit * self.age_factor;
        while self.posted.front().is_some_and(|&p| p < t - window) {
            self.posted.pop_front();
        }
        let live = ses.live_count();
        self.peak_live = self.peak_live.max(live);
        let bound = self.posted.len();
        self.check(t, "live_memory_bounded", live <= bound, || {
            format!("{live} live events, but only {bound} were posted in the last {window} s")
        });
    }
}

impl Observer for InvariantChecker {
    fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        self.age_factor = ses.binding_options().age_rules.iter().map(|r| r.factor.max(1.0)).product();
        Ok(())
    }

    fn input(&mut self, _t: f64, _input: &EventInput) {
        self.inputs += 1;
    }

    fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        self.accepted += 1;
        self.posted.push_back(t);
        if let Some(e) = ses.event(id) {
            self.longest_age_limit = self.longest_age_limit.max(e.age_limit_secs);
            let node_ok = e.node.index() < ses.dome().node_count();
            let finite = e.az_deg.is_finite() && e.el_deg.is_none_or(f64::is_finite) && e.t_detect <= t;
            self.check(t, "event_valid", node_ok && finite, || {
                format!("event {} at node {:?} az {} el {:?} t_detect {}", id, e.node, e.az_deg, e.el_deg, e.t_detect)
            });
        }
        Ok(())
    }

    fn before_scan(&mut self, _t: f64, ses: &Ses) {
        self.map_before_scan.clear();
        self.map_before_scan.extend(ses.dome().node_ids().map(|node| ses.node_salience(node)));
        self.have_map_before_scan = true;
    }

    fn scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        self.check_salience(t, ses, scan);
        self.have_map_before_scan = false;
        self.check_memory(t, ses);
        Ok(())
    }
}
