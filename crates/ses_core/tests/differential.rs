//! Incremental salience against a from-scratch recomputation, over random event streams of
//! a simulated day, for both decay forms and every salience form (spec 5; issue 2).

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use ses_core::{
    BindingOptions, Decay, EventInput, OneD, SalienceForm, Ses, SesOptions, TaskRelevanceForm, TemporalBinder,
};

const SPMS: [(&str, &str, f64, f64); 5] = [
    ("ir_motion", "ir", 0.2, 30.0),
    ("sound_localization", "sound", 0.2, 30.0),
    ("face_detection", "visual", 0.8, 60.0),
    ("colour_segmentation", "visual", 0.5, 60.0),
    ("hand_proximity", "hand", 0.5, 7.3),
];

fn random_event(rng: &mut StdRng) -> EventInput {
    let (spm, sensor, latency, age_limit) = SPMS[rng.random_range(0..SPMS.len())];
    // A few fixed places so habituation and overlap happen, plus scatter.
    let az = [0.0, 30.0, -45.0, 120.0, 179.9][rng.random_range(0..5)] + rng.random_range(-6.0..6.0);
    let el = if sensor == "sound" && rng.random_bool(0.5) { None } else { Some(rng.random_range(-30.0..30.0)) };
    let mut e = EventInput::new(spm, sensor, az, el)
        .with_latency(latency + rng.random_range(0.0..0.05))
        .with_age_limit(age_limit * rng.random_range(0.5..1.5))
        .with_confidence(rng.random_range(0.5..1.0));
    if rng.random_bool(0.3) {
        e = e.with_identifier(["kim", "green", "red"][rng.random_range(0..3)]);
    }
    if rng.random_bool(0.4) {
        e = e.with_tags([["person", "face"], ["block", "green"], ["rattle", "toy"]][rng.random_range(0..3)]);
    }
    e
}

fn worst_relative_error(ses: &Ses) -> f64 {
    let incremental = ses.salience();
    let scratch = ses_core::reference::salience(ses);
    let scale = scratch.iter().copied().fold(0.0_f64, f64::max);
    // Relative error per node; values below a millionth of the map's peak (nodes whose every
    // event is about to expire, where the reference's own `1 - Age` has lost its digits) are
    // measured against that floor.
    let floor = (1e-6 * scale).max(1e-300);
    let mut worst = 0.0_f64;
    for (a, b) in incremental.iter().zip(&scratch) {
        assert!(a.is_finite() && *a >= 0.0, "salience must be finite and >= 0: {a}");
        worst = worst.max((a - b).abs() / b.max(floor));
    }
    worst
}

/// `long_lived`: also landmarks that outlive the expiry wheel's horizon and thousands of later
/// ids, and quiet spells in which the clock jumps ahead by up to an hour.
fn run_day(
    seed: u64,
    options: SesOptions,
    binding: BindingOptions,
    seconds: f64,
    rate_hz: f64,
    long_lived: bool,
) -> (f64, usize) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut ses = Ses::new(options, binding).unwrap();
    ses.define_task("look at person", &["person"]);
    ses.define_task("look at green", &["green"]);
    let mut t = 0.0;
    let mut worst = 0.0_f64;
    let mut checks = 0;
    let mut next_check = 0.0;
    let mut next_scan = 0.0;
    while t < seconds {
        t += -rng.random::<f64>().max(1e-12).ln() / rate_hz;
        if rng.random_bool(0.002) {
            let task = ["look at person", "look at green"][rng.random_range(0..2)];
            let value = [0.0, 1.5, 3.0][rng.random_range(0..3)];
            ses.set_task_value(task, value, t).unwrap();
        }
        if long_lived && rng.random_bool(0.000_3) {
            t += rng.random_range(60.0..4_000.0);
        }
        let _ = ses.post(random_event(&mut rng), t);
        if long_lived && rng.random_bool(0.02) {
            let landmark = EventInput::new("landmark", "visual", rng.random_range(-180.0..180.0), Some(0.0))
                .with_age_limit(rng.random_range(1_800.0..5_000.0));
            let _ = ses.post(landmark, t);
        }
        if t >= next_scan {
            ses.scan(t).unwrap();
            next_scan = t + 1.0;
        }
        if t >= next_check {
            // Check at a random time between events too, not only at posting times.
            let probe = t + rng.random_range(0.0..0.5);
            ses.advance(probe).unwrap();
            t = probe;
            worst = worst.max(worst_relative_error(&ses));
            // The pruned focus search finds the exact argmax (ties: lowest id) of the map.
            let map = ses.salience();
            let argmax = map.iter().enumerate().fold((0, 0.0), |best, (k, &s)| if s > best.1 { (k, s) } else { best });
            let found = {
                ses.advance(t).unwrap();
                ses.focus_node()
            };
            assert_eq!(found.map(|(node, _)| node.index()), (argmax.1 > 0.0).then_some(argmax.0), "focus at t = {t}");
            let mut live = 0;
            for e in ses.events() {
                assert!(e.age(t) < 1.0, "live event {} has age {}", e.id, e.age(t));
                assert_eq!(ses.event(e.id).map(|found| found.id), Some(e.id), "event {} found by id", e.id);
                live += 1;
            }
            assert_eq!(live, ses.live_count());
            // Every event that reaches the focus is among its contributors: their shares add
            // up to the node's salience.
            if let Some(focus) = {
                ses.advance(t).unwrap();
                ses.focus()
            } {
                let sum: f64 = focus.contributors.iter().map(|c| c.share).sum();
                assert!((sum - 1.0).abs() < 1e-6, "shares at the focus add up to {sum} at t = {t}");
            }
            checks += 1;
            next_check = t + rng.random_range(50.0..400.0);
        }
    }
    (worst, checks)
}

#[test]
fn incremental_salience_matches_recomputation_over_a_simulated_day() {
    for (i, (decay, salience, one_d, task_relevance)) in [
        (Decay::Linear, SalienceForm::Paper, OneD::Band, TaskRelevanceForm::Additive),
        (Decay::Exponential, SalienceForm::Paper, OneD::Horizon, TaskRelevanceForm::Additive),
        (Decay::Linear, SalienceForm::HabitBoost, OneD::Horizon, TaskRelevanceForm::Additive),
        (Decay::Exponential, SalienceForm::TrImmune, OneD::Band, TaskRelevanceForm::Additive),
        (Decay::Linear, SalienceForm::Paper, OneD::Horizon, TaskRelevanceForm::Multiplicative),
        (Decay::Exponential, SalienceForm::HabitBoost, OneD::Band, TaskRelevanceForm::Multiplicative),
        (Decay::Linear, SalienceForm::Paper, OneD::NormalisedBand, TaskRelevanceForm::Additive),
    ]
    .into_iter()
    .enumerate()
    {
        let options = SesOptions {
            frequency: ses_core::Frequency::try_from(8).unwrap(),
            decay,
            salience,
            one_d,
            task_relevance,
            ..SesOptions::default()
        };
        let binding = BindingOptions {
            temporal: TemporalBinder::Gated,
            age_rules: vec![ses_core::AgeRule { when: vec!["green".into(), "ir".into()], factor: 0.5 }],
            ..BindingOptions::default()
        };
        let (worst, checks) = run_day(7 + i as u64, options, binding, 86_400.0, 1.0, false);
        eprintln!("{decay:?} {salience:?} {one_d:?}: {checks} checks, worst relative error {worst:e}");
        assert!(checks > 300, "{checks}");
        assert!(worst <= 1e-9, "{decay:?} {salience:?}: worst relative error {worst:e}");
    }
}

#[test]
fn incremental_salience_matches_recomputation_under_dense_streams() {
    // Higher rate at the default dome: many events per node, many purges between checks.
    let options = SesOptions::default();
    let (worst, checks) = run_day(99, options, BindingOptions::default(), 3_600.0, 40.0, false);
    assert!(checks >= 10);
    assert!(worst <= 1e-9, "worst relative error {worst:e}");
}

#[test]
fn long_lived_events_and_quiet_spells_keep_salience_and_purges_exact() {
    for decay in [Decay::Linear, Decay::Exponential] {
        let options =
            SesOptions { frequency: ses_core::Frequency::try_from(8).unwrap(), decay, ..SesOptions::default() };
        let (worst, checks) = run_day(31, options, BindingOptions::default(), 86_400.0, 2.0, true);
        eprintln!("{decay:?}: {checks} checks, worst relative error {worst:e}");
        assert!(checks > 100, "{checks}");
        assert!(worst <= 1e-9, "{decay:?}: worst relative error {worst:e}");
    }
}

#[test]
fn the_same_stream_gives_the_same_state_bit_for_bit() {
    let run = || {
        let mut rng = StdRng::seed_from_u64(5);
        let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
        let mut out = Vec::new();
        let mut t = 0.0;
        for _ in 0..3000 {
            t += rng.random_range(0.0..0.1);
            let _ = ses.post(random_event(&mut rng), t);
            if let Some(f) = ses.scan(t).unwrap().focus {
                out.push((f.node, f.salience.to_bits(), f.contributors.len()));
            }
        }
        out
    };
    assert_eq!(run(), run());
}
