//! What an SPM's error model ([`NoiseSpec`]) draws at each reading: jitter from the SPM's own
//! stream, and a bias per source (a constant and a Gauss-Markov drift) from a stream of that
//! SPM and source, so that adding a source or an SPM leaves the others' errors alone.

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal, StandardNormal};

use crate::scenario::{Detects, NoiseSpec};

/// The error model of one SPM in a run.
pub(super) struct ErrorModel {
    jitter: Option<Normal<f64>>,
    bias_mean: f64,
    bias_stddev: f64,
    drift_stddev: f64,
    drift_tau: f64,
    /// The run's seed and the SPM's name, from which each source's stream is seeded.
    seed: u64,
    spm: String,
    /// By source index, made at the source's first reading.
    sources: Vec<Option<SourceBias>>,
}

/// One source's bias as one SPM sees it: azimuth and elevation.
struct SourceBias {
    rng: StdRng,
    fixed: (f64, f64),
    /// The drift's value and the time it was last drawn.
    drift: (f64, f64),
    drift_at: f64,
}

impl ErrorModel {
    pub(super) fn new(spec: &NoiseSpec, kind: Detects, seed: u64, spm: &str) -> Self {
        let (stddev, bias_stddev) = kind.noise_defaults();
        let stddev = spec.stddev.unwrap_or(stddev);
        Self {
            jitter: (stddev > 0.0).then(|| Normal::new(0.0, stddev).ok()).flatten(),
            bias_mean: spec.bias_mean,
            bias_stddev: spec.bias_stddev.unwrap_or(bias_stddev),
            drift_stddev: spec.dynamic_bias_stddev,
            drift_tau: spec.dynamic_bias_correlation_time,
            seed,
            spm: spm.to_owned(),
            sources: Vec::new(),
        }
    }

    /// The error of one reading at time `t`, (azimuth, elevation) in degrees: the jitter
    /// drawn from `rng` (azimuth first), plus the bias mean, plus, for a reading of a source,
    /// that source's bias. A reading of no source (a false alarm) has no per-source bias.
    pub(super) fn sample(&mut self, rng: &mut StdRng, source: Option<(usize, &str)>, t: f64) -> (f64, f64) {
        let az = self.jitter.map_or(0.0, |n| n.sample(rng));
        let el = self.jitter.map_or(0.0, |n| n.sample(rng));
        let (bias_az, bias_el) = match source {
            Some((k, name)) if self.bias_stddev > 0.0 || self.drift_stddev > 0.0 => self.source_bias(k, name, t),
            _ => (0.0, 0.0),
        };
        (az + self.bias_mean + bias_az, el + self.bias_mean + bias_el)
    }

    fn source_bias(&mut self, k: usize, name: &str, t: f64) -> (f64, f64) {
        if self.sources.len() <= k {
            self.sources.resize_with(k + 1, || None);
        }
        let (sd, drift_sd, tau) = (self.bias_stddev, self.drift_stddev, self.drift_tau);
        let slot = &mut self.sources[k];
        let b = slot.get_or_insert_with(|| {
            let mut rng = StdRng::seed_from_u64(super::stream_seed(self.seed, &format!("{}/bias/{name}", self.spm)));
            let mut draw =
                |s: f64| if s > 0.0 { s * Distribution::<f64>::sample(&StandardNormal, &mut rng) } else { 0.0 };
            let fixed = (draw(sd), draw(sd));
            // The drift starts from its stationary distribution.
            let drift = (draw(drift_sd), draw(drift_sd));
            SourceBias { rng, fixed, drift, drift_at: t }
        });
        if drift_sd > 0.0 && tau > 0.0 && t > b.drift_at {
            // First-order Gauss-Markov (Ornstein-Uhlenbeck) step, exact for any interval: the
            // stationary standard deviation stays `drift_sd`.
            let a = (-(t - b.drift_at) / tau).exp();
            let s = drift_sd * (1.0 - a * a).sqrt();
            let (n_az, n_el): (f64, f64) = (StandardNormal.sample(&mut b.rng), StandardNormal.sample(&mut b.rng));
            b.drift = (a * b.drift.0 + s * n_az, a * b.drift.1 + s * n_el);
            b.drift_at = t;
        }
        (b.fixed.0 + b.drift.0, b.fixed.1 + b.drift.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(spec: NoiseSpec) -> ErrorModel {
        ErrorModel::new(&spec, Detects::Motion, 7, "ir")
    }

    #[test]
    fn the_bias_holds_for_a_source_within_a_run_and_varies_across_runs_and_sources() {
        let spec = NoiseSpec { stddev: Some(0.0), bias_stddev: Some(5.0), ..NoiseSpec::default() };
        let mut m = model(spec);
        let mut rng = StdRng::seed_from_u64(1);
        let first = m.sample(&mut rng, Some((0, "hand")), 0.0);
        for i in 1..20 {
            assert_eq!(m.sample(&mut rng, Some((0, "hand")), f64::from(i)), first, "no jitter: the same error");
        }
        let other = m.sample(&mut rng, Some((1, "ball")), 0.0);
        assert_ne!(other, first);
        assert_eq!(m.sample(&mut rng, None, 0.0), (0.0, 0.0), "a false alarm has no source bias");
        let mut errors = Vec::new();
        for seed in 0..2000 {
            let mut m = ErrorModel::new(&spec, Detects::Motion, seed, "ir");
            errors.push(m.sample(&mut rng, Some((0, "hand")), 0.0).0);
        }
        let mean = errors.iter().sum::<f64>() / 2000.0;
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / 1999.0).sqrt();
        assert!(mean.abs() < 0.4 && (sd - 5.0).abs() < 0.3, "across runs: mean {mean}, sd {sd}");
    }

    #[test]
    fn the_drift_is_correlated_over_its_time_and_keeps_its_stationary_spread() {
        let spec = NoiseSpec {
            stddev: Some(0.0),
            bias_stddev: Some(0.0),
            dynamic_bias_stddev: 2.0,
            dynamic_bias_correlation_time: 10.0,
            ..NoiseSpec::default()
        };
        let mut m = model(spec);
        let mut rng = StdRng::seed_from_u64(1);
        let series: Vec<f64> =
            (0..20_000).map(|i| m.sample(&mut rng, Some((0, "hand")), f64::from(i) * 0.1).0).collect();
        let mean = series.iter().sum::<f64>() / series.len() as f64;
        let var = series.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / series.len() as f64;
        assert!((var.sqrt() - 2.0).abs() < 0.5, "stationary sd {}", var.sqrt());
        // Steps of 0.1 s against a 10-s correlation time: neighbouring readings nearly agree.
        let step = series.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (series.len() - 1) as f64;
        assert!(step < 0.4, "mean step {step}");
    }

    #[test]
    fn the_first_releases_number_draws_the_same_jitter_as_before_and_no_bias() {
        let mut m = model(NoiseSpec::per_reading(3.0));
        let mut a = StdRng::seed_from_u64(5);
        let mut b = StdRng::seed_from_u64(5);
        let n = Normal::new(0.0, 3.0).unwrap();
        for i in 0..10 {
            let (az, el) = m.sample(&mut a, Some((0, "hand")), f64::from(i));
            assert_eq!((az, el), (n.sample(&mut b), n.sample(&mut b)));
        }
    }
}
