//! A 60-s ISAC scenario (the demo's world plus a door, a ball and a doll: six sources; nine SPMs) run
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
    // Six sources, as issue 3's target has it: the demo's three, a door on a hinge, a ball
    // rolling by and a talking doll.
    let extra = r#"
[scenario]
name = "extra"
duration = 60.0

[[source]]
name = "door"
kind = "door"
shape = { type = "box", size = [0.04, 0.8, 2.0] }
position = [2.5, -1.2, 0.0]
hinge = { origin = [2.5, -1.6, 0.0], angles = [{ at = 20.0, angle = 0.0 }, { at = 23.0, angle = 70.0 }] }
sound = [{ from = 20.0, to = 23.0 }]

[[source]]
name = "ball"
kind = "ball"
colour = "blue"
shape = { type = "sphere", radius = 0.05 }
path = [{ at = 30.0, position = [1.0, 1.0, -0.3] }, { at = 40.0, position = [1.0, -1.0, -0.3] }]

[[source]]
name = "doll"
kind = "doll"
colour = "pink"
shape = { type = "sphere", radius = 0.08 }
position = [1.2, -0.2, 0.0]
wave = { amplitude = [0.0, 0.03, 0.0], period = 1.0 }
sound = [{ from = 45.0, to = 55.0 }]
"#;
    let extra = Scenario::parse(extra, &path).expect("the extra sources parse");
    s.sources.extend(extra.sources);
    s
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("isac_60s");
    group.sample_size(10);
    for (name, mode) in [("kinematic", RobotModeSpec::Kinematic), ("dynamic", RobotModeSpec::Dynamic)] {
        let s = scenario(mode);
        let summary = runner::run(&s, 7, None, std::io::sink(), &mut NoObserver).expect("the run succeeds");
        let w = &summary.wall;
        let share = |x: f64| 100.0 * x / summary.wall_clock_secs;
        eprintln!(
            "{name}: 60 s simulated in {:.3} s wall: {:.0}x real time ({} events, {} scans); physics {:.0} %, SPMs {:.0} %, SES {:.0} %, output {:.0} %",
            summary.wall_clock_secs,
            60.0 / summary.wall_clock_secs,
            summary.counts.events,
            summary.counts.scans,
            share(w.physics_secs),
            share(w.spm_secs),
            share(w.ses_secs),
            share(w.output_secs)
        );
        group.bench_function(name, |b| {
            b.iter(|| black_box(runner::run(&s, 7, None, std::io::sink(), &mut NoObserver).expect("the run succeeds")));
        });
    }
    group.finish();
}

criterion_group!(run, benches);
criterion_main!(run);
