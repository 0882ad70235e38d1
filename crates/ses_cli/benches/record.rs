//! What `--rrd` costs (issue 4: at most twice the run without it): the 60-s demo run
//! headlessly, without and with its Rerun recording, in the same process, so the ratio of
//! the medians is the figure to report.
//!
//! `cargo bench -p ses_cli --bench record`

#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use ses_cli::recording::Recording;
use ses_sim::runner::{self, NoObserver};
use ses_sim::scenario::Scenario;

fn demo_60s() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/demo.toml");
    let mut s = Scenario::load(&path).expect("the demo scenario loads");
    s.scenario.duration = 60.0;
    s
}

fn benches(c: &mut Criterion) {
    let s = demo_60s();
    let dir = std::env::temp_dir().join(format!("ses-bench-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let rrd = dir.join("demo60.rrd");
    let mut group = c.benchmark_group("demo_60s");
    group.sample_size(10);
    group.bench_function("without_rrd", |b| {
        b.iter(|| black_box(runner::run(&s, 7, None, std::io::sink(), &mut NoObserver).expect("the run succeeds")));
    });
    group.bench_function("with_rrd", |b| {
        b.iter(|| {
            let mut recording = Recording::create(&rrd).expect("a recording");
            let summary = runner::run(&s, 7, None, std::io::sink(), &mut recording).expect("the run succeeds");
            recording.finish().expect("the recording closes");
            black_box(summary)
        });
    });
    group.finish();
    let size = std::fs::metadata(&rrd).map_or(0, |m| m.len());
    eprintln!("demo_60s recording: {size} bytes ({:.2} MB per simulated minute)", size as f64 / 1e6);
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(record, benches);
criterion_main!(record);
