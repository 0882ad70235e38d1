//! The nearest-node lookup beside a closed-form spherical hash in the same process: HEALPix
//! (`cdshealpix`, the CDS implementation), at the depth whose cell count is closest to the
//! dome's node count (N = 14: 1,962 nodes, depth 4: 3,072 cells; N = 128: 163,842 nodes,
//! depth 7: 196,608 cells). Each is given its direction in the form it takes (ours a unit
//! vector, HEALPix longitude and latitude in radians), computed before timing.
//!
//! Two sets of directions: 4,096 repeated ("warm": the dome's tables stay in the cache), and
//! 2^21 read in order ("cold": 48 MB of vectors and 32 MB of angles, far more than the
//! cache, so each lookup also waits for whatever its tables miss). The ratio of ours to the
//! hash in each pair is what to read (issue 21 aims at 1.5x or less).
//!
//! `cargo bench -p ses_dome --bench healpix`

// `criterion_group!` defines a public function that cannot carry a doc comment.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use ses_dome::{Dome, Metric};
use std::hint::black_box;

/// Uniformly distributed unit vectors, the same every run, with their (lon, lat) in radians.
fn directions(count: usize) -> (Vec<Vector3<f64>>, Vec<(f64, f64)>) {
    let mut rng = SmallRng::seed_from_u64(2026);
    (0..count)
        .map(|_| {
            let z: f64 = rng.random::<f64>() * 2.0 - 1.0;
            let lon = rng.random::<f64>() * std::f64::consts::TAU;
            let horizontal = (1.0 - z * z).sqrt();
            (Vector3::new(horizontal * lon.cos(), horizontal * lon.sin(), z), (lon, z.asin()))
        })
        .unzip()
}

fn healpix(c: &mut Criterion) {
    for (set, count) in [("warm", 4096), ("cold", 1 << 21)] {
        let (units, lon_lat) = directions(count);
        let mask = count - 1;
        for (frequency, depth) in [(14, 4_u8), (128, 7_u8)] {
            let dome = Dome::new(frequency).expect("valid frequency");
            let layer = cdshealpix::nested::get(depth);
            let mut group = c.benchmark_group(format!("healpix/{set}/N={frequency}"));
            group.bench_function("ses_dome_nearest", |b| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) & mask;
                    dome.nearest(black_box(&units[k]), Metric::Sphere)
                });
            });
            group.bench_function(format!("cdshealpix_hash_depth_{depth}"), |b| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) & mask;
                    let (lon, lat) = black_box(lon_lat[k]);
                    layer.hash(lon, lat)
                });
            });
            group.finish();
        }
    }
}

criterion_group!(benches, healpix);
criterion_main!(benches);
