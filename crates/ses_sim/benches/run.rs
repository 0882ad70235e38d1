//! A 60-s ISAC scenario (the demo's world: a person, a rattle, a block; nine SPMs) run
//! headlessly in kinematic and in dynamic mode, against real time (issue 3's targets: at
//! least 50x real time kinematic, 5x dynamic at 240 Hz, on one core in release).
//!
//! `cargo bench -p ses_sim --bench run`; the closing notes report the medians.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use ses_sim::runner::{self, NoObserver};
use ses_sim::scenario::{RobotModeSpec, Scenario};

fn scenario(mode: RobotModeSpec) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/demo.toml");
    let mut s = Scenario::load(&path).expect("the demo scenario loads");
    s.scenario.duration = 60.0;
    if let Some(robot) = &mut s.robot {
        robot.mode = mode;
    }
    s
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("isac_60s");
    group.sample_size(10);
    for (name, mode) in [("kinematic", RobotModeSpec::Kinematic), ("dynamic", RobotModeSpec::Dynamic)] {
        let s = scenario(mode);
        let summary = runner::run(&s, 7, None, std::io::sink(), &mut NoObserver).expect("the run succeeds");
        eprintln!(
            "{name}: 60 s simulated in {:.3} s wall: {:.0}x real time ({} events, {} scans)",
            summary.wall_clock_secs,
            60.0 / summary.wall_clock_secs,
            summary.counts.events,
            summary.counts.scans
        );
        group.bench_function(name, |b| {
            b.iter(|| black_box(runner::run(&s, 7, None, std::io::sink(), &mut NoObserver).expect("the run succeeds")));
        });
    }
    group.finish();
}

criterion_group!(run, benches);
criterion_main!(run);
