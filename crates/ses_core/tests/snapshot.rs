//! Snapshots and restore: an SES rebuilt from a snapshot (through its JSON form) and the SES
//! it was taken from, continued with the same random inputs, give the same outputs bit for
//! bit, for both decay forms, the band and the horizon, habituation, habit boost, age rules
//! and inhibition of return (issue 19: a database restores an SES at any time).

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use ses_core::{
    AgeRule, BindingOptions, Decay, EventInput, OneD, RestoreError, SalienceForm, Ses, SesOptions, Snapshot,
    TemporalBinder,
};

const SPMS: [(&str, &str, f64, f64); 4] = [
    ("ir_motion", "ir", 0.2, 30.0),
    ("sound_localization", "sound", 0.2, 12.0),
    ("face_detection", "visual", 0.8, 20.0),
    ("hand_proximity", "hand", 0.5, 7.3),
];

fn random_event(rng: &mut StdRng) -> EventInput {
    let (spm, sensor, latency, age_limit) = SPMS[rng.random_range(0..SPMS.len())];
    let az = [0.0, 30.0, -45.0, 120.0][rng.random_range(0..4)] + rng.random_range(-4.0..4.0);
    let el = if sensor == "sound" && rng.random_bool(0.6) { None } else { Some(rng.random_range(-20.0..20.0)) };
    let mut e = EventInput::new(spm, sensor, az, el)
        .with_latency(latency)
        .with_age_limit(age_limit)
        .with_confidence([1.0, 0.9, 0.6][rng.random_range(0..3)]);
    if rng.random_bool(0.4) {
        e = e.with_identifier(["kim", "green"][rng.random_range(0..2)]);
    }
    if rng.random_bool(0.5) {
        e = e.with_tags([["person", "face"], ["block", "green"], ["rattle", "toy"]][rng.random_range(0..3)]);
    }
    e
}

#[derive(Debug, Clone)]
enum Op {
    Post(EventInput, f64),
    Task(&'static str, f64, f64),
    Scan(f64),
}

fn ops(seed: u64, seconds: f64) -> Vec<Op> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut ops = Vec::new();
    let mut t = 0.0;
    let mut next_scan = 0.1;
    while t < seconds {
        t += rng.random_range(0.0..0.15);
        while next_scan <= t {
            ops.push(Op::Scan(next_scan));
            next_scan += 0.1;
        }
        if rng.random_bool(0.04) {
            ops.push(Op::Task(
                ["look at person", "look at green"][rng.random_range(0..2)],
                [0.0, 1.5, 3.0][rng.random_range(0..3)],
                t,
            ));
        } else {
            ops.push(Op::Post(random_event(&mut rng), t));
        }
    }
    ops
}

/// Applies one op; what it returned, as text that holds every bit of every number.
fn apply(ses: &mut Ses, op: &Op) -> String {
    let out = match op {
        Op::Post(e, t) => format!("{:?}", ses.post(e.clone(), *t)),
        Op::Task(name, value, t) => format!("{:?}", ses.set_task_value(name, *value, *t)),
        Op::Scan(t) => format!("{:?}", ses.scan(*t)),
    };
    format!("{out} purged {:?}", ses.take_purged())
}

fn configurations() -> Vec<(SesOptions, BindingOptions)> {
    let mut out = Vec::new();
    for (decay, one_d, form, inhibition, rules) in [
        (Decay::Linear, OneD::Horizon, SalienceForm::Paper, false, false),
        (Decay::Exponential, OneD::Band, SalienceForm::HabitBoost, true, true),
        (Decay::Linear, OneD::Band, SalienceForm::TrImmune, true, true),
        (Decay::Exponential, OneD::Horizon, SalienceForm::Paper, false, true),
    ] {
        let mut options = SesOptions { decay, one_d, salience: form, ..SesOptions::default() };
        options.inhibition.on = inhibition;
        options.inhibition.dwell = 0.5;
        options.inhibition.duration = 1.5;
        if inhibition {
            // The pre-filter's anchors are part of what a snapshot must carry.
            for (spm, ..) in SPMS {
                let same_place = ses_core::SpmAttention { same_place_deg: Some(5.0), ..Default::default() };
                options.spm.insert((*spm).to_owned(), same_place);
            }
        }
        let mut binding = BindingOptions { temporal: TemporalBinder::Dissertation, ..BindingOptions::default() };
        if rules {
            binding.age_rules = vec![
                AgeRule { when: vec!["person".into()], factor: 2.0 },
                AgeRule { when: vec!["toy".into(), "ir".into()], factor: 0.5 },
            ];
        }
        out.push((options, binding));
    }
    out
}

#[test]
fn a_restored_ses_continues_exactly_as_the_original() {
    let mut compared = 0;
    for (c, (options, binding)) in configurations().into_iter().enumerate() {
        for seed in 0..6_u64 {
            let ops = ops(seed * 31 + c as u64, 40.0);
            let mut rng = StdRng::seed_from_u64(seed);
            let cut = rng.random_range(ops.len() / 4..ops.len() * 3 / 4);
            let mut original = Ses::new(options.clone(), binding.clone()).unwrap();
            for op in [("look at person", &["person"][..]), ("look at green", &["green"][..])] {
                original.define_task(op.0, op.1);
            }
            for op in &ops[..cut] {
                apply(&mut original, op);
            }
            let snapshot = original.snapshot();
            assert!(!snapshot.events.is_empty(), "a snapshot with live events");
            let json = serde_json::to_string(&snapshot).unwrap();
            let read: Snapshot = serde_json::from_str(&json).unwrap();
            assert_eq!(read, snapshot, "the JSON form holds every bit");
            let mut restored = Ses::restore(options.clone(), binding.clone(), read).unwrap();
            assert_eq!(restored.snapshot(), snapshot, "restore then snapshot gives the snapshot back");
            assert_eq!(restored.salience(), original.salience(), "configuration {c} seed {seed}: the map at the cut");
            for (i, op) in ops[cut..].iter().enumerate() {
                let (a, b) = (apply(&mut original, op), apply(&mut restored, op));
                assert_eq!(a, b, "configuration {c} seed {seed}: op {} after the cut ({op:?})", i);
                compared += 1;
            }
        }
    }
    assert!(compared > 1000, "{compared} ops compared");
}

#[test]
fn a_snapshot_with_a_node_off_the_dome_or_an_expired_event_is_refused_by_name() {
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
    let id = ses.post(EventInput::new("ir_motion", "ir", 30.0, Some(0.0)).with_age_limit(10.0), 1.0).unwrap();
    let snapshot = ses.snapshot();

    let mut expired = snapshot.clone();
    expired.t = 20.0;
    let err = Ses::restore(SesOptions::default(), BindingOptions::default(), expired).unwrap_err();
    assert!(matches!(err, RestoreError::Event { id: e, .. } if e == id), "{err}");
    assert!(err.to_string().contains("not live"), "{err}");

    let small = SesOptions { frequency: ses_core::Frequency::try_from(2).unwrap(), ..SesOptions::default() };
    let mut far = snapshot.clone();
    far.events[0].event.node = ses_core::NodeId::try_from(500).unwrap();
    let err = Ses::restore(small, BindingOptions::default(), far).unwrap_err();
    assert!(err.to_string().contains("is not on a dome"), "{err}");

    let mut reused = snapshot;
    reused.next_id = 0;
    let err = Ses::restore(SesOptions::default(), BindingOptions::default(), reused).unwrap_err();
    assert!(err.to_string().contains("next_id"), "{err}");
}
