//! Injected faults (`[robot.spm.faults]`), a wrapper around any SPM's output: a dropout
//! silences it, a stuck sensor repeats its last report, a storm adds false alarms in its
//! field of view, and a report can be corrupted (a non-finite direction, a detection time in
//! the future), delivered late (out of order) or twice. Faults draw from a random stream of
//! their own, so that adding one leaves the working reports as they were.

use nalgebra::{Isometry3, Point3, Vector3};
use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal, Poisson};
use ses_core::EventInput;
use ses_dome::unit_from_az_el;

use crate::scenario::FaultSpec;

/// What an SPM's faults let it do at a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Gate {
    /// Sense as usual.
    Working,
    /// Dead: nothing is sensed, and a target is acquired afresh afterwards.
    Dropped,
    /// Stuck: the last report again ([`Faults::last_report`], if there was one), nothing
    /// sensed.
    Stuck,
}

/// One SPM's faults and their random stream.
pub(super) struct Faults {
    spec: FaultSpec,
    rng: StdRng,
    /// The last report, which a stuck sensor repeats.
    last_report: Option<EventInput>,
}

impl Faults {
    pub(super) fn new(spec: FaultSpec, rng: StdRng) -> Self {
        Self { spec, rng, last_report: None }
    }

    /// What the SPM may do at `t` (a dropout wins over a stuck interval).
    pub(super) fn gate(&self, t: f64) -> Gate {
        if self.spec.dropout.iter().any(|iv| iv.contains(t)) {
            Gate::Dropped
        } else if self.spec.stuck.iter().any(|iv| iv.contains(t)) {
            Gate::Stuck
        } else {
            Gate::Working
        }
    }

    /// The last report, which a stuck sensor repeats.
    pub(super) fn last_report(&self) -> Option<&EventInput> {
        self.last_report.as_ref()
    }

    /// Remembers a report, for a stuck interval to repeat.
    pub(super) fn remember(&mut self, input: &EventInput) {
        self.last_report = Some(input.clone());
    }

    /// The false alarms of a storm in progress at `t`, for a sensor sampling at `rate_hz`
    /// with a field of view of `fov_deg` and a range of `range_m`: points in the world, in
    /// its field of view.
    pub(super) fn storm(
        &mut self,
        t: f64,
        rate_hz: f64,
        fov_deg: f64,
        range_m: f64,
        world_from_sensor: &Isometry3<f64>,
    ) -> Vec<Vector3<f64>> {
        let rate: f64 = self.spec.storm.iter().filter(|s| s.from <= t && t < s.to).map(|s| s.rate).sum();
        let Ok(poisson) = Poisson::new(rate / rate_hz) else { return Vec::new() };
        let count = poisson.sample(&mut self.rng) as u64;
        let half = (fov_deg / 2.0).min(180.0);
        (0..count.min(100_000))
            .map(|_| {
                let az = self.rng.random_range(-half..=half);
                let el = self.rng.random_range(-half.min(90.0)..=half.min(90.0));
                let in_sensor = unit_from_az_el(az, el) * range_m.min(3.0);
                (world_from_sensor * Point3::from(in_sensor)).coords
            })
            .collect()
    }

    /// What a faulty SPM makes of a report released at `release`: non-finite directions,
    /// detection times in the future, late delivery (out of order), duplicates. Returns the
    /// copies to post.
    pub(super) fn corrupt(&mut self, release: &mut f64, mut input: EventInput) -> Vec<EventInput> {
        let f = &self.spec;
        if !f.any() {
            return vec![input];
        }
        let rng = &mut self.rng;
        if f.non_finite > 0.0 && rng.random_bool(f.non_finite) {
            let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.random_range(0..3)];
            if input.el_deg.is_some() && rng.random_bool(0.5) {
                input.el_deg = Some(bad);
            } else {
                input.az_deg = bad;
            }
        }
        if f.future > 0.0 && rng.random_bool(f.future) {
            input.latency_secs = -rng.random_range(0.01..5.0);
        }
        if f.disorder > 0.0
            && let Ok(n) = Normal::new(0.0, f.disorder)
        {
            // Delivered late but stamped with when it was sensed: detection times out of order.
            let extra = n.sample(rng).abs();
            *release += extra;
            if input.latency_secs >= 0.0 {
                input.latency_secs += extra;
            }
        }
        if f.duplicate > 0.0 && rng.random_bool(f.duplicate) { vec![input.clone(), input] } else { vec![input] }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::scenario::{Interval, Storm};

    fn faults(spec: FaultSpec) -> Faults {
        Faults::new(spec, StdRng::seed_from_u64(7))
    }

    fn report() -> EventInput {
        EventInput::new("ir", "ir", 10.0, Some(5.0)).with_latency(0.1)
    }

    #[test]
    fn a_dropout_wins_over_a_stuck_interval_and_a_stuck_sensor_repeats_its_last_report() {
        let mut f = faults(FaultSpec {
            dropout: vec![Interval { from: 1.0, to: 2.0 }],
            stuck: vec![Interval { from: 1.5, to: 3.0 }],
            ..FaultSpec::default()
        });
        assert_eq!(f.gate(0.5), Gate::Working);
        assert_eq!(f.gate(1.7), Gate::Dropped);
        assert_eq!(f.gate(2.5), Gate::Stuck);
        assert_eq!(f.last_report(), None, "nothing reported yet, nothing to repeat");
        f.remember(&report());
        assert_eq!(f.last_report(), Some(&report()));
        assert_eq!(f.gate(3.0), Gate::Working, "intervals are half-open");
    }

    #[test]
    fn without_faults_a_report_passes_unchanged() {
        let mut f = faults(FaultSpec::default());
        let mut release = 1.0;
        assert_eq!(f.corrupt(&mut release, report()), vec![report()]);
        assert_eq!(release, 1.0);
    }

    #[test]
    fn certain_corruptions_always_happen() {
        let mut f = faults(FaultSpec { non_finite: 1.0, future: 1.0, duplicate: 1.0, ..FaultSpec::default() });
        for _ in 0..20 {
            let mut release = 1.0;
            let out = f.corrupt(&mut release, report());
            assert_eq!(out.len(), 2, "duplicated");
            let e = &out[0];
            assert!(!e.az_deg.is_finite() || e.el_deg.is_some_and(|el| !el.is_finite()), "{e:?}");
            assert!(e.latency_secs < 0.0, "stamped in the future: {e:?}");
            assert_eq!(release, 1.0);
        }
    }

    #[test]
    fn disorder_delivers_late_and_keeps_the_detection_time() {
        let mut f = faults(FaultSpec { disorder: 1.0, ..FaultSpec::default() });
        let mut late = 0;
        for _ in 0..50 {
            let mut release = 1.0;
            let out = f.corrupt(&mut release, report());
            let extra = release - 1.0;
            assert!(extra >= 0.0);
            // Posted later by `extra` with its latency grown as much: the same detection time.
            assert!((out[0].latency_secs - (0.1 + extra)).abs() < 1e-12);
            late += usize::from(extra > 0.0);
        }
        assert!(late > 40, "{late} of 50 late");
    }

    #[test]
    fn a_storm_adds_false_alarms_in_the_field_of_view_only_while_it_lasts() {
        let mut f =
            faults(FaultSpec { storm: vec![Storm { from: 1.0, to: 2.0, rate: 1000.0 }], ..FaultSpec::default() });
        let pose = Isometry3::translation(0.0, 0.0, 1.0);
        assert!(f.storm(0.5, 10.0, 60.0, 5.0, &pose).is_empty());
        let points = f.storm(1.5, 10.0, 60.0, 5.0, &pose);
        // 1,000 a second sampled at 10 Hz: about 100 a sample.
        assert!((60..140).contains(&points.len()), "{}", points.len());
        for p in points {
            let d = p - Vector3::new(0.0, 0.0, 1.0);
            assert!((d.norm() - 3.0).abs() < 1e-9, "at the nominal range");
            let off_axis = (d.x / 3.0).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(off_axis <= 30.0 * 2f64.sqrt() + 1e-6, "inside the field of view: {off_axis}");
        }
    }
}
