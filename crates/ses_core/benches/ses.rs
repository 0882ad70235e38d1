//! The SES's hot operations at N = 14 and N = 128 with 10,000 live events (issue 2's targets),
//! each beside a brute-force reference measured in the same run, and the nearest-node search
//! alone as a gauge of the machine's speed in that run; and purge at 1,000, 10,000 and
//! 100,000 live events, whose per-event cost should not grow with the store.
//!
//! `cargo bench -p ses_core --bench ses`; medians are what the closing notes report.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::collections::HashSet;
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BatchSize, Bencher, BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use ses_core::{BindingOptions, EventInput, Metric, Ses, SesOptions};

const LIVE_EVENTS: u32 = 10_000;
/// Posts per step of the separate registration and purge benchmarks.
const STEP: usize = 64;

fn random_input(rng: &mut StdRng, age_limit_secs: f64) -> EventInput {
    let spm = ["ir_motion", "sound_localization", "face_detection", "colour_segmentation"][rng.random_range(0..4)];
    EventInput::new(spm, "visual", rng.random_range(-180.0..180.0), Some(rng.random_range(-60.0..60.0)))
        .with_latency(0.2)
        .with_age_limit(age_limit_secs)
        .with_tags(["person"])
}

/// An SES holding `LIVE_EVENTS` events that will not expire during the benchmark; the
/// fraction `one_d` of them have an azimuth only (band spreads, stored explicitly).
fn filled(frequency: u32, one_d: f64) -> (Ses, f64, StdRng) {
    let mut rng = StdRng::seed_from_u64(1);
    let options = SesOptions { frequency: frequency.try_into().expect("a frequency"), ..SesOptions::default() };
    let mut ses = Ses::new(options, BindingOptions::default()).expect("valid options");
    let mut t = 1.0;
    for _ in 0..LIVE_EVENTS {
        t += 1e-4;
        let mut input = random_input(&mut rng, 1e6);
        if one_d > 0.0 && rng.random_bool(one_d) {
            input.el_deg = None;
        }
        ses.post(input, t).expect("valid event");
    }
    (ses, t, rng)
}

/// An SES after `count` posts, one every `dt` seconds, each with `age_limit_secs` (events
/// live for that less their 0.2 s latency), with 4,096 more inputs like them to post; the
/// clock at the last post.
fn steady_state(frequency: u32, count: u32, dt: f64, age_limit_secs: f64, seed: u64) -> (Ses, f64, Vec<EventInput>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut ses = Ses::new(
        SesOptions { frequency: frequency.try_into().expect("a frequency"), ..SesOptions::default() },
        BindingOptions::default(),
    )
    .expect("valid options");
    let mut t = 0.0;
    for _ in 0..count {
        t += dt;
        ses.post(random_input(&mut rng, age_limit_secs), t).expect("valid event");
    }
    let inputs = (0..4096).map(|_| random_input(&mut rng, age_limit_secs)).collect();
    (ses, t, inputs)
}

/// Posts `inputs` in turn (the `i`th next), the clock moving `dt` before each; the clone of an
/// input is not timed.
fn post_in_turn(b: &mut Bencher<'_>, ses: &mut Ses, t: &mut f64, dt: f64, inputs: &[EventInput], i: &mut usize) {
    b.iter_batched(
        || {
            *i = (*i + 1) % inputs.len();
            inputs[*i].clone()
        },
        |input| {
            *t += dt;
            black_box(ses.post(input, *t).expect("valid event"))
        },
        BatchSize::SmallInput,
    );
}

/// `iters` operations at a steady state, in steps of `STEP` posts: the clock moves `STEP`
/// milliseconds (purging about `STEP` events), then `STEP` events are posted at that time;
/// the posts are timed when `time_posts`, the purge otherwise. Returns the time for `iters`.
fn steps(iters: u64, ses: &mut Ses, t: &mut f64, inputs: &[EventInput], i: &mut usize, time_posts: bool) -> Duration {
    let steps = iters.div_ceil(STEP as u64);
    let mut total = Duration::ZERO;
    for _ in 0..steps {
        let batch: Vec<EventInput> = (0..STEP)
            .map(|_| {
                *i = (*i + 1) % inputs.len();
                inputs[*i].clone()
            })
            .collect();
        *t += STEP as f64 * 1e-3;
        let start = Instant::now();
        ses.advance(*t).expect("time moves forward");
        let purge = start.elapsed();
        let start = Instant::now();
        for input in batch {
            black_box(ses.post(input, *t).expect("valid event"));
        }
        total += if time_posts { start.elapsed() } else { purge };
    }
    // Per operation: `STEP` of them a step.
    total.mul_f64(iters as f64 / (steps * STEP as u64) as f64)
}

/// Purge per event at N = 14 with 1,000, 10,000 and 100,000 events live (one post a
/// millisecond, the age limit set for that many): "amortised O(1)" is the same figure at
/// every size.
fn bench_purge_scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("purge_scaling_n14");
    for live in [1_000_u32, 10_000, 100_000] {
        let (mut ses, mut t, inputs) = steady_state(14, live, 1e-3, f64::from(live) * 1e-3 + 0.2, 4);
        let mut i = 0;
        group.bench_function(BenchmarkId::new("purge", live), |b| {
            b.iter_custom(|iters| steps(iters, &mut ses, &mut t, &inputs, &mut i, false));
        });
        let held = ses.live_count().abs_diff(live as usize);
        assert!(held < 50 + STEP, "steady state held at {live}: {}", ses.live_count());
    }
    group.finish();
}

fn bench_frequency(c: &mut Criterion, frequency: u32) {
    let mut group = c.benchmark_group(format!("ses_n{frequency}"));

    // Registration at a steady state of 10,000 live events: one post every 1 ms with a 10 s
    // age limit, so each post also pays for one purge on average (amortised purge included);
    // then the two apart.
    {
        let (mut ses, mut t, inputs) = steady_state(frequency, LIVE_EVENTS, 1e-3, 10.0, 2);
        let mut i = 0;
        group.bench_function("register_and_purge", |b| post_in_turn(b, &mut ses, &mut t, 1e-3, &inputs, &mut i));
        // Events live for their age limit less their latency: 9.8 s at one post a millisecond.
        assert!(ses.live_count().abs_diff(9_800) < 50, "steady state held: {}", ses.live_count());
        // Registration and purge apart, at the same steady state (see `step`).
        for (name, time_posts) in [("register", true), ("purge", false)] {
            group.bench_function(name, |b| {
                b.iter_custom(|iters| steps(iters, &mut ses, &mut t, &inputs, &mut i, time_posts));
            });
            assert!(ses.live_count().abs_diff(9_800) < 50 + STEP, "steady state held: {}", ses.live_count());
        }
        // What registration costs without incremental salience: recompute the map.
        group.bench_function("reference_recompute_map", |b| b.iter(|| black_box(ses_core::reference::salience(&ses))));
    }

    // A sparse stream, as from a robot at rest: one post every 10 ms, 980 live. Whatever the
    // SES does per second of its clock rather than per event (a sweep of every node, say) is
    // shared by a tenth as many posts as above, and shows here.
    {
        let (mut ses, mut t, inputs) = steady_state(frequency, 1_000, 1e-2, 10.0, 5);
        let mut i = 0;
        group.bench_function("register_and_purge_sparse", |b| post_in_turn(b, &mut ses, &mut t, 1e-2, &inputs, &mut i));
        assert!(ses.live_count().abs_diff(980) < 5, "steady state held: {}", ses.live_count());
        // The slowest posts of a minute of that stream, which a median hides: what a robot's
        // control loop would wait for now and then.
        let mut times: Vec<Duration> = (0..6_000)
            .map(|_| {
                i = (i + 1) % inputs.len();
                let input = inputs[i].clone();
                t += 1e-2;
                let start = Instant::now();
                black_box(ses.post(input, t).expect("valid event"));
                start.elapsed()
            })
            .collect();
        times.sort_unstable();
        let at = |q: f64| times[((times.len() - 1) as f64 * q) as usize];
        eprintln!(
            "N={frequency}: a minute at one post every 10 ms: median {:?}, 99th percentile {:?}, 99.9th {:?}, slowest {:?}",
            at(0.5),
            at(0.99),
            at(0.999),
            at(1.0)
        );
    }

    {
        // A third of the events heard, not seen (azimuth only): the focus finds the band
        // spreads that reach it through a per-node index, not a scan of them all.
        let (mut ses, mut t, _) = filled(frequency, 0.3);
        group.bench_function("focus_one_d_third", |b| {
            b.iter(|| {
                t += 1e-6;
                black_box({
                    ses.advance(t).expect("time moves forward");
                    ses.focus()
                })
            });
        });
        let contributors = {
            ses.advance(t).ok();
            ses.focus()
        }
        .map_or(0, |f| f.contributors.len());
        eprintln!("N={frequency}: with a third azimuth-only, the focus has {contributors} contributors");
        // Registering an azimuth-only event (its band: a nearest-node search at every eighth
        // of a node spacing from el -45 to 10 deg, and a kernel from each node found), each
        // post short-lived so that the next one purges it.
        let mut rng = StdRng::seed_from_u64(3);
        let inputs: Vec<EventInput> = (0..4096)
            .map(|_| {
                EventInput::new("sound_localization", "sound", rng.random_range(-180.0..180.0), None)
                    .with_age_limit(1e-3)
            })
            .collect();
        let mut i = 0;
        group.bench_function("register_one_d", |b| post_in_turn(b, &mut ses, &mut t, 1e-2, &inputs, &mut i));
    }
    let (mut ses, mut t, mut rng) = filled(frequency, 0.0);
    group.bench_function("focus", |b| {
        b.iter(|| {
            t += 1e-6;
            black_box({
                ses.advance(t).expect("time moves forward");
                ses.focus()
            })
        });
    });
    // With the contributors in order of share, as the results stream writes them.
    group.bench_function("focus_sorted", |b| {
        b.iter(|| {
            t += 1e-6;
            let mut focus = {
                ses.advance(t).expect("time moves forward");
                ses.focus()
            };
            if let Some(f) = &mut focus {
                f.sort_by_share();
            }
            black_box(focus)
        });
    });
    group.bench_function("focus_node", |b| {
        b.iter(|| {
            t += 1e-6;
            black_box({
                ses.advance(t).expect("time moves forward");
                ses.focus_node()
            })
        });
    });
    // Between scans a running robot registers events, each raising the bounds of the blocks
    // it reaches: one short-lived post before every search (the post's own cost is in
    // `register_and_purge`).
    let posts: Vec<EventInput> = (0..4096)
        .map(|_| {
            EventInput::new("ir_motion", "ir", rng.random_range(-180.0..180.0), Some(rng.random_range(-60.0..60.0)))
                .with_age_limit(1e-3)
        })
        .collect();
    let mut i = 0;
    // On a copy: the posts would otherwise stay in the id index behind the long-lived events
    // and slow the references below.
    let mut busy = ses.clone();
    group.bench_function("post_then_focus_node", |b| {
        b.iter_batched(
            || {
                i = (i + 1) % posts.len();
                posts[i].clone()
            },
            |input| {
                t += 1e-5;
                black_box(busy.post(input, t).expect("valid event"));
                black_box({
                    busy.advance(t).expect("time moves forward");
                    busy.focus_node()
                })
            },
            BatchSize::SmallInput,
        );
    });
    let contributors = {
        ses.advance(t).ok();
        ses.focus()
    }
    .map_or(0, |f| f.contributors.len());
    eprintln!("N={frequency}: the focus has {contributors} contributors");
    group.bench_function("reference_focus_from_scratch", |b| {
        b.iter(|| {
            let s = ses_core::reference::salience(&ses);
            black_box(s.iter().enumerate().fold((0, 0.0), |best, (k, &v)| if v > best.1 { (k, v) } else { best }))
        });
    });

    let directions: Vec<(f64, f64)> =
        (0..1024).map(|_| (rng.random_range(-180.0..180.0), rng.random_range(-60.0..60.0))).collect();
    let mut out = Vec::new();
    let mut i = 0;
    group.bench_function(BenchmarkId::new("location_query", "k1"), |b| {
        b.iter(|| {
            i = (i + 1) % directions.len();
            let (az, el) = directions[i];
            ses.events_near(az, el, 1, &mut out);
            black_box(out.len())
        });
    });
    group.bench_function(BenchmarkId::new("reference_location_scan", "k1"), |b| {
        b.iter(|| {
            i = (i + 1) % directions.len();
            let (az, el) = directions[i];
            let dome = ses.dome();
            let centre = dome.nearest_az_el(az, el, Metric::Sphere).expect("finite angles");
            let ring: HashSet<_> = dome.ring_neighbourhood(centre, 1).iter().map(|r| r.node).collect();
            black_box(ses.events().filter(|e| ring.contains(&e.node)).count())
        });
    });
    // The nearest-node search alone, on the same random directions: a figure that depends
    // on little but the processor, measured in this run, to read the others against when
    // the machine is shared (ses_dome's own bench has it beside brute force).
    group.bench_function("nearest_node", |b| {
        b.iter(|| {
            i = (i + 1) % directions.len();
            let (az, el) = directions[i];
            black_box(ses.dome().nearest_az_el(az, el, Metric::Sphere))
        });
    });
    group.finish();
    eprintln!("N={frequency}: {:.0} bytes per live event", ses.memory_per_event_bytes());
}

fn benches(c: &mut Criterion) {
    bench_frequency(c, 14);
    bench_frequency(c, 128);
    bench_purge_scaling(c);
}

criterion_group! {
    name = ses;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(ses);
