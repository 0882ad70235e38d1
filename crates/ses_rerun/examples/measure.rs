//! Measures what a recording costs: 600 scans at 10 Hz with about 2000 live events that
//! change every scan (the worst case for `ses/events`, which is re-logged whole on change).
//!
//! `cargo run -p ses_rerun --release --example measure -- [OUT.rrd]`

use std::path::PathBuf;
use std::time::{Duration, Instant};

use ses_core::{BindingOptions, EventInput, Ses, SesOptions};
use ses_rerun::Recorder;

/// A small deterministic generator (no dependency, same numbers on every machine).
struct Lcg(u64);

impl Lcg {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

const SENSORS: [(&str, &str); 4] =
    [("ir_motion", "ir"), ("sound_localisation", "sound"), ("face_detection", "visual"), ("hand_proximity", "hand")];

fn input(rng: &mut Lcg, age_limit_secs: f64) -> EventInput {
    let (spm, sensor) = SENSORS[(rng.next_f64() * 4.0) as usize % 4];
    let az = rng.next_f64() * 360.0 - 180.0;
    let el = rng.next_f64() * 120.0 - 60.0;
    let one_d = sensor == "sound";
    let mut e = EventInput::new(spm, sensor, az, (!one_d).then_some(el)).with_age_limit(age_limit_secs);
    if sensor == "visual" {
        e = e.with_identifier(["kim", "lee", "sam"][(rng.next_f64() * 3.0) as usize % 3]);
    }
    e
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).map_or_else(|| std::env::temp_dir().join("ses_rerun_measure.rrd"), PathBuf::from);
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default())?;
    let mut rng = Lcg(7);
    let mut rec = Recorder::create(&out, "ses_rerun_measure")?;
    let mut in_ses = Duration::ZERO;
    let mut in_recorder = Duration::ZERO;

    let start = Instant::now();
    rec.log_dome(ses.dome())?;
    rec.set_time(0.0);
    for _ in 0..2000 {
        let s = Instant::now();
        let id = ses.post(input(&mut rng, 1e4), 0.0)?;
        in_ses += s.elapsed();
        let s = Instant::now();
        if let Some(e) = ses.event(id) {
            rec.log_event(e)?;
        }
        in_recorder += s.elapsed();
    }
    in_recorder += start.elapsed() - in_ses - in_recorder;

    let scans = 600;
    let mut max_live = 0;
    for step in 0..scans {
        let t = f64::from(step) * 0.1;
        let s = Instant::now();
        rec.set_time(t);
        in_recorder += s.elapsed();
        for _ in 0..3 {
            let s = Instant::now();
            let id = ses.post(input(&mut rng, 5.0), t)?;
            in_ses += s.elapsed();
            let s = Instant::now();
            if let Some(e) = ses.event(id) {
                rec.log_event(e)?;
            }
            in_recorder += s.elapsed();
        }
        let s = Instant::now();
        let scan = ses.scan(t)?;
        let purged = ses.take_purged();
        in_ses += s.elapsed();
        let s = Instant::now();
        rec.log_purge(&purged)?;
        rec.log_scan(&ses, &scan)?;
        let mut counts = [0u64; 4];
        for e in ses.events() {
            if let Some(i) = SENSORS.iter().position(|(_, m)| *m == e.sensor) {
                counts[i] += 1;
            }
        }
        let per_modality: Vec<(String, u64)> =
            SENSORS.iter().zip(counts).map(|((_, m), c)| ((*m).to_owned(), c)).collect();
        rec.log_counts(&per_modality)?;
        in_recorder += s.elapsed();
        max_live = max_live.max(ses.live_count());
    }
    // The part of `log_scan` that is the SES's work: `Ses::layers` recomputes every node.
    let s = Instant::now();
    for _ in 0..100 {
        std::hint::black_box(ses.layers());
    }
    let layers_ms = s.elapsed().as_secs_f64() * 10.0;
    let stats = rec.stats().clone();
    let s = Instant::now();
    let path = rec.finish()?.ok_or("a recording to a file has a path")?;
    let finish = s.elapsed();
    let bytes = std::fs::metadata(&path)?.len();

    println!("scans {scans}, live events {} at the end (max {max_live})", ses.live_count());
    println!(
        "SES (post + scan): {:.3} s, {:.3} ms per scan",
        in_ses.as_secs_f64(),
        in_ses.as_secs_f64() * 1e3 / f64::from(scans)
    );
    println!(
        "recorder (log_* calls): {:.3} s, {:.3} ms per scan",
        in_recorder.as_secs_f64(),
        in_recorder.as_secs_f64() * 1e3 / f64::from(scans)
    );
    println!("  of which Ses::layers (inside log_scan): {layers_ms:.3} ms per scan");
    println!("finish (flush, footer, rename): {:.3} s", finish.as_secs_f64());
    println!("file {} : {:.2} MB ({bytes} bytes)", path.display(), bytes as f64 / 1e6);
    println!("event points written {}, rows {:?}", stats.event_points, stats.rows);
    Ok(())
}
