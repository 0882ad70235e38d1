//! `Dome::nearest` against brute force, both metrics, at the default frequency (N = 14) and a
//! fine one (N = 128), over a fixed set of random directions; and `Dome::nearest_from` with a
//! hint from a nearby direction.

// `criterion_group!` defines a public function that cannot carry a doc comment.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use ses_dome::{Dome, Metric};
use std::hint::black_box;

/// Uniformly distributed unit vectors, the same every run.
fn directions(count: usize) -> Vec<Vector3<f64>> {
    let mut rng = SmallRng::seed_from_u64(2024);
    (0..count)
        .map(|_| {
            let z: f64 = rng.random::<f64>() * 2.0 - 1.0;
            let az_rad = rng.random::<f64>() * std::f64::consts::TAU;
            let horizontal = (1.0 - z * z).sqrt();
            Vector3::new(horizontal * az_rad.cos(), horizontal * az_rad.sin(), z)
        })
        .collect()
}

/// The four (frequency, metric) groups, fast path beside brute force in each.
fn nearest(c: &mut Criterion) {
    // A power of two, so the index wraps with a mask rather than a division.
    let directions = directions(4096);
    let mask = directions.len() - 1;
    for frequency in [14, 128] {
        let dome = Dome::new(frequency).expect("valid frequency");
        for metric in [Metric::Sphere, Metric::AzEl] {
            let mut group = c.benchmark_group(format!("nearest/N={frequency}/{metric:?}"));
            // Each iteration takes the next direction, so the mean is over the whole set.
            group.bench_function("fast", |b| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) & mask;
                    dome.nearest(black_box(&directions[k]), metric)
                });
            });
            if metric == Metric::Sphere {
                // Searched from the node of a direction a tenth of a spacing away, as a sweep
                // along a band or a slowly moving source gives it.
                let hints: Vec<_> = directions
                    .iter()
                    .map(|d| {
                        let step = (63.43 / f64::from(frequency) / 10.0).to_radians();
                        dome.nearest(&(d + Vector3::new(step, 0.0, 0.0)), metric).expect("a direction")
                    })
                    .collect();
                group.bench_function("from_nearby_hint", |b| {
                    let mut k = 0;
                    b.iter(|| {
                        k = (k + 1) & mask;
                        dome.nearest_from(hints[k], black_box(&directions[k]), metric)
                    });
                });
            }
            group.bench_function("brute_force", |b| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) & mask;
                    dome.nearest_brute_force(black_box(&directions[k]), metric)
                });
            });
            group.finish();
        }
    }
}

criterion_group!(benches, nearest);
criterion_main!(benches);
