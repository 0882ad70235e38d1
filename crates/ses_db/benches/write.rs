//! What writing the database costs: the same run with and without a [`DbWriter`], on the demo
//! scenario (the simulation in the loop) and on a replay of 1,000 events a second (the SES
//! alone), one group each so criterion reports the two side by side. Issue 19's target: at
//! most 1.5x the run without.

#![allow(missing_docs, clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use ses_db::{DbWriter, RunInfo};
use ses_sim::runner::{self, NoObserver};
use ses_sim::scenario::Scenario;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// A replay of `rate` events a second for `seconds`, spread over a few places and SPMs.
fn replay(rate: u32, seconds: u32) -> Scenario {
    let mut text = format!(
        "[scenario]\nname = \"replay-{rate}-per-s\"\nduration = {seconds}.0\nseed = 1\n\n[ses]\nfrequency = 14\n\n\
         [[task]]\nname = \"look\"\nwords = [\"person\"]\nvalue = 1.0\n"
    );
    let spms = [("ir_motion", "ir"), ("sound_localization", "sound"), ("face_detection", "visual")];
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..rate * seconds {
        let t = f64::from(i) / f64::from(rate);
        let (spm, sensor) = spms[i as usize % spms.len()];
        let az = [-60.0, 0.0, 45.0, 120.0][(next() * 4.0) as usize % 4] + next() * 8.0;
        let el = next() * 30.0 - 10.0;
        let tags = if i % 5 == 0 { "[\"person\"]" } else { "[]" };
        writeln!(
            text,
            "[[event]]\nt = {t}\nspm = \"{spm}\"\nsensor = \"{sensor}\"\naz = {az}\nel = {el}\ntags = {tags}\n\
             latency = 0.1\nage_limit = 10.0\n"
        )
        .unwrap();
    }
    Scenario::parse(&text, &root().join("scenarios/replay.toml")).unwrap()
}

/// Removes a database and its WAL files, if there.
fn remove(path: &Path) {
    for suffix in ["", "-wal", "-shm"] {
        std::fs::remove_file(format!("{}{suffix}", path.display())).ok();
    }
}

fn pair(c: &mut Criterion, name: &str, scenario: &Scenario) {
    let dir = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    group.bench_function("without", |b| {
        b.iter(|| runner::run(scenario, 1, None, std::io::sink(), &mut NoObserver).unwrap());
    });
    group.bench_function("with_db", |b| {
        let path = dir.path().join("bench.sqlite");
        b.iter_batched(
            || remove(&path),
            |()| {
                let mut writer = DbWriter::create(&path, false, RunInfo::of(scenario, 1)).unwrap();
                let summary = runner::run(scenario, 1, None, std::io::sink(), &mut writer).unwrap();
                writer.finish(&summary).unwrap();
            },
            BatchSize::PerIteration,
        );
    });
    group.finish();
    let path = dir.path().join("bench.sqlite");
    let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
    let minutes = scenario.scenario.duration / 60.0;
    println!("{name}: database {bytes} bytes, {:.0} kB per simulated minute", bytes as f64 / 1024.0 / minutes);
    // Criterion measures one function after the other, so a machine whose speed drifts moves
    // the ratio of its medians; pairs taken in turn do not: the figure to report.
    let mut ratios: Vec<f64> = (0..PAIRS)
        .map(|_| {
            let started = Instant::now();
            runner::run(scenario, 1, None, std::io::sink(), &mut NoObserver).unwrap();
            let without = started.elapsed().as_secs_f64();
            // Deleting the last pair's file is not part of writing this one.
            remove(&path);
            let started = Instant::now();
            let mut writer = DbWriter::create(&path, false, RunInfo::of(scenario, 1)).unwrap();
            let summary = runner::run(scenario, 1, None, std::io::sink(), &mut writer).unwrap();
            writer.finish(&summary).unwrap();
            started.elapsed().as_secs_f64() / without
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    println!(
        "{name}: with/without the database over {PAIRS} pairs taken in turn: median {:.2} (min {:.2}, max {:.2})",
        ratios[PAIRS / 2],
        ratios[0],
        ratios[PAIRS - 1]
    );
}

/// Pairs (without, with) timed in turn after criterion's groups.
const PAIRS: usize = 21;

fn benches(c: &mut Criterion) {
    let demo = Scenario::load(&root().join("scenarios/demo.toml")).unwrap();
    pair(c, "db_demo", &demo);
    pair(c, "db_replay_1000_per_s", &replay(1000, 10));
}

criterion_group!(db, benches);
criterion_main!(db);
