//! What `--rrd` costs (issue 4: at most twice the run without it): the 60-s demo run
//! headlessly, without and with its Rerun recording, in the same process, so the ratio of
//! the medians is the figure to report; and the same for a mesh robot (JVRC-1, 43 visual
//! meshes, when `bash robots/third-party/install.sh` has installed it): its own scenario (two
//! SPMs, a speaker: a run three times cheaper than the demo's), and the demo's world (the
//! demo's sources, tasks and nine SPMs, mounted on JVRC-1's links) with JVRC-1 as the robot.
//!
//! `cargo bench -p ses_cli --bench record`

#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use ses_cli::recording::RerunObserver;
use ses_sim::runner::{self, NoObserver};
use ses_sim::scenario::Scenario;

/// Pairs (without, with) timed in turn after criterion's groups.
const PAIRS: usize = 21;

fn sixty_seconds(file: &str) -> Option<Scenario> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(file);
    let mut s = Scenario::load(&path).expect("the scenario loads");
    let urdf = s.resolve(&s.robot.as_ref()?.urdf);
    if !urdf.exists() {
        eprintln!("{file}: skipped, {} is missing (bash robots/third-party/install.sh)", urdf.display());
        return None;
    }
    s.scenario.duration = 60.0;
    for source in &mut s.sources {
        for interval in &mut source.sound {
            interval.to = interval.to.max(60.0);
        }
    }
    Some(s)
}

/// The demo's world with JVRC-1 in ISAC's place: the same SPMs, on JVRC-1's links (the IR
/// sensors on its pelvis, turned as ISAC's face; the cameras' modules on its optical frames).
fn demo_world_with_jvrc1() -> Option<Scenario> {
    let mut demo = sixty_seconds("demo.toml")?;
    let jvrc = sixty_seconds("robots/jvrc1.toml")?;
    let mut robot = jvrc.robot.clone()?;
    robot.urdf = jvrc.resolve(&robot.urdf);
    robot.search_path = robot.search_path.iter().map(|p| jvrc.resolve(p)).collect();
    robot.spm = demo.robot.as_ref()?.spm.clone();
    for spm in &mut robot.spm {
        let (link, rpy) = match spm.link.as_str() {
            "ir_left60_link" => ("base_link", [0.0, 0.0, 60.0]),
            "ir_left30_link" => ("base_link", [0.0, 0.0, 30.0]),
            "ir_center_link" => ("base_link", [0.0, 0.0, 0.0]),
            "ir_right30_link" => ("base_link", [0.0, 0.0, -30.0]),
            "ir_right60_link" => ("base_link", [0.0, 0.0, -60.0]),
            "l_camera_link" => ("lcamera", [0.0, -90.0, 0.0]),
            "r_camera_link" => ("rcamera", [0.0, -90.0, 0.0]),
            _ => ("base_link", spm.rpy),
        };
        spm.link = link.to_owned();
        spm.rpy = rpy;
    }
    demo.robot = Some(robot);
    Some(demo)
}

fn benches(c: &mut Criterion) {
    for (name, file) in [("demo_60s", "demo.toml"), ("jvrc1_meshes_60s", "robots/jvrc1.toml")] {
        if let Some(s) = sixty_seconds(file) {
            bench(c, name, &s);
        }
    }
    if let Some(s) = demo_world_with_jvrc1() {
        bench(c, "demo_world_jvrc1_meshes_60s", &s);
    }
}

fn bench(c: &mut Criterion, name: &str, s: &Scenario) {
    let s = s.clone();
    let dir = std::env::temp_dir().join(format!("ses-bench-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let rrd = dir.join(format!("{name}.rrd"));
    let seed = s.scenario.seed;
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    group.bench_function("without_rrd", |b| {
        b.iter(|| black_box(runner::run(&s, seed, None, std::io::sink(), &mut NoObserver).expect("the run succeeds")));
    });
    group.bench_function("with_rrd", |b| {
        b.iter(|| {
            let mut recording = RerunObserver::create(&rrd).expect("a recording");
            let summary = runner::run(&s, seed, None, std::io::sink(), &mut recording).expect("the run succeeds");
            recording.finish().expect("the recording closes");
            black_box(summary)
        });
    });
    group.finish();
    let size = std::fs::metadata(&rrd).map_or(0, |m| m.len());
    eprintln!("{name} recording: {size} bytes ({:.2} MB per simulated minute)", size as f64 / 1e6);
    // Criterion measures one function after the other, so a machine whose speed drifts moves
    // the ratio of its medians; pairs taken in turn do not: the figure to report.
    let mut ratios: Vec<f64> = (0..PAIRS)
        .map(|_| {
            let start = Instant::now();
            black_box(runner::run(&s, seed, None, std::io::sink(), &mut NoObserver).expect("the run succeeds"));
            let without = start.elapsed().as_secs_f64();
            let start = Instant::now();
            let mut recording = RerunObserver::create(&rrd).expect("a recording");
            black_box(runner::run(&s, seed, None, std::io::sink(), &mut recording).expect("the run succeeds"));
            recording.finish().expect("the recording closes");
            start.elapsed().as_secs_f64() / without
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "{name}: with/without --rrd over {PAIRS} pairs taken in turn: median {:.2} (min {:.2}, max {:.2})",
        ratios[PAIRS / 2],
        ratios[0],
        ratios[PAIRS - 1]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(record, benches);
criterion_main!(record);
