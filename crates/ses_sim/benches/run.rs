//! A 60-s ISAC scenario (the demo's world plus a door, a ball and a doll: six sources; nine SPMs) run
//! headlessly in kinematic and in dynamic mode, against real time (issue 3's targets: at
//! least 50x real time kinematic, 5x dynamic at 240 Hz, on one core in release).
//!
//! And a crowd: 1 to 3,000 persons (moving, each speaking for 2 s) around ISAC, kinematic,
//! 20 s simulated, with the exponent of the wall time fitted from 100 to 3,000 (issue 23's
//! targets: 1,000 sources at least 30x real time, the exponent at most 1.1).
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

/// The demo's robot and SPMs with `persons` persons instead of its sources: each on a
/// straight path 1 to 4 m from the robot, speaking once for 2 s. Deterministic in `persons`.
fn crowd(persons: usize) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/demo.toml");
    let mut s = Scenario::load(&path).expect("the demo scenario loads");
    s.tasks.clear();
    let mut state = 0x9e37_79b9_7f4a_7c15_u64 ^ persons as u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut text = String::from("[scenario]\nname = \"crowd\"\nduration = 20.0\n");
    for k in 0..persons {
        let (r, a, turn, from) = (1.0 + 3.0 * next(), std::f64::consts::TAU * next(), next() - 0.5, 15.0 * next());
        let (x, y, x2, y2) = (r * a.cos(), r * a.sin(), r * (a + turn).cos(), r * (a + turn).sin());
        text.push_str(&format!(
            "[[source]]\nname = \"p{k}\"\nkind = \"person\"\nface = \"p{k}\"\n\
             shape = {{ type = \"sphere\", radius = 0.12 }}\n\
             path = [{{ at = 0.0, position = [{x}, {y}, 0.3] }}, {{ at = 20.0, position = [{x2}, {y2}, 0.3] }}]\n\
             sound = [{{ from = {from}, to = {} }}]\n",
            from + 2.0
        ));
    }
    s.sources = Scenario::parse(&text, &path).expect("the crowd parses").sources;
    s.scenario.duration = 20.0;
    s
}

fn crowds(c: &mut Criterion) {
    // A sweep timed by hand first (median of three runs each), for the fitted exponent.
    let sizes = [1_usize, 10, 100, 1_000, 3_000];
    let mut medians = Vec::new();
    for &persons in &sizes {
        let s = crowd(persons);
        let mut walls: Vec<f64> = (0..3)
            .map(|_| {
                let started = std::time::Instant::now();
                black_box(runner::run(&s, 7, None, std::io::sink(), &mut NoObserver).expect("the run succeeds"));
                started.elapsed().as_secs_f64()
            })
            .collect();
        walls.sort_by(f64::total_cmp);
        eprintln!("crowd of {persons}: 20 s simulated in {:.3} s wall ({:.0}x real time)", walls[1], 20.0 / walls[1]);
        medians.push((persons as f64, walls[1]));
    }
    // Least squares of log(wall) on log(persons), from 100 to 3,000.
    let points: Vec<(f64, f64)> = medians.iter().filter(|(n, _)| *n >= 100.0).map(|(n, w)| (n.ln(), w.ln())).collect();
    let count = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / count, points.iter().map(|p| p.1).sum::<f64>() / count);
    let slope = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum::<f64>()
        / points.iter().map(|(x, _)| (x - mx) * (x - mx)).sum::<f64>();
    eprintln!("crowd: wall time grows as persons^{slope:.2} from 100 to 3,000 (target <= 1.1)");
    let mut group = c.benchmark_group("crowd_20s");
    group.sample_size(10);
    for persons in [10_usize, 1_000] {
        let s = crowd(persons);
        group.bench_function(format!("persons_{persons}"), |b| {
            b.iter(|| black_box(runner::run(&s, 7, None, std::io::sink(), &mut NoObserver).expect("the run succeeds")));
        });
    }
    group.finish();
}

criterion_group!(run, benches, crowds);
criterion_main!(run);
