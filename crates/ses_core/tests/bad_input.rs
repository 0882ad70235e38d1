//! Bad input never panics and never corrupts what is stored (spec 3): arbitrary numbers
//! (NaN, infinities, huge values) and arbitrary strings through every public entry point.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use proptest::prelude::*;
use ses_core::{BindingOptions, Cone, EventInput, NodeId, PostError, Query, Ses, SesOptions, UsageError};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(-f64::MAX),
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        Just(180.0),
        Just(-180.0),
        Just(90.0),
        Just(-90.0),
        -1e6..1e6_f64,
        -400.0..400.0_f64,
        any::<f64>(),
    ]
}

fn any_input() -> impl Strategy<Value = EventInput> {
    (
        ".{0,8}",
        ".{0,8}",
        proptest::option::of(".{0,6}"),
        proptest::collection::vec(".{0,6}", 0..4),
        any_f64(),
        proptest::option::of(any_f64()),
        any_f64(),
        any_f64(),
        any_f64(),
        proptest::option::of(any_f64()),
    )
        .prop_map(|(spm, sensor, identifier, tags, az, el, confidence, latency, age_limit, range)| {
            let mut e = EventInput::new(spm, sensor, az, el);
            e.identifier = identifier;
            e.tags = tags;
            e.confidence = confidence;
            e.latency_secs = latency;
            e.age_limit_secs = age_limit;
            e.range_m = range;
            e
        })
}

#[derive(Debug, Clone)]
enum Op {
    Post(EventInput, f64),
    Advance(f64),
    Scan(f64),
    Task(String, f64, f64),
    AgeLimit(u64, f64),
    Query(String, f64, f64, u32),
}

fn any_op() -> impl Strategy<Value = Op> {
    prop_oneof![
        6 => (any_input(), any_f64()).prop_map(|(e, t)| Op::Post(e, t)),
        1 => any_f64().prop_map(Op::Advance),
        2 => any_f64().prop_map(Op::Scan),
        1 => (prop_oneof![Just("look".to_string()), ".{0,5}"], any_f64(), any_f64()).prop_map(|(n, v, t)| Op::Task(n, v, t)),
        1 => (0..40_u64, any_f64()).prop_map(|(id, l)| Op::AgeLimit(id, l)),
        1 => (".{0,4}", any_f64(), any_f64(), 0..5_u32).prop_map(|(s, az, el, k)| Op::Query(s, az, el, k)),
    ]
}

/// What must not change when an input is refused.
fn snapshot(ses: &Ses) -> (usize, Vec<u64>, Vec<u64>, f64) {
    let ids = ses.events().map(|e| e.id.get()).collect();
    let salience = ses.salience().iter().map(|s| s.to_bits()).collect();
    (ses.live_count(), ids, salience, ses.now())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_operations_never_panic_and_refusals_change_nothing(ops in proptest::collection::vec(any_op(), 1..40)) {
        let options = SesOptions { frequency: ses_core::Frequency::try_from(4).unwrap(), ..SesOptions::default() };
        let mut ses = Ses::new(options, BindingOptions::default()).unwrap();
        ses.define_task("look", &["person", "ir"]);
        let mut refused = 0_u64;
        for op in ops {
            let before = snapshot(&ses);
            // Refused inputs are counted; wrong calls (a clock going backwards, an unknown
            // task or event, a value out of range) are not. Neither changes the store.
            let result: Result<(), PostError> = match op {
                Op::Post(e, t) => ses.post(e, t).map(|_| ()),
                Op::Advance(t) => ses.advance(t).map_err(PostError::from),
                Op::Scan(t) => ses.scan(t).map_err(PostError::from).map(|scan| {
                    if let Some(f) = scan.focus {
                        assert!(f.node.index() < ses.dome().node_count());
                        assert!(f.salience.is_finite() && f.salience > 0.0);
                    }
                }),
                Op::Task(name, value, t) => ses.set_task_value(&name, value, t).map_err(PostError::from),
                Op::AgeLimit(id, l) => match ses_core::EventId::try_from(id) {
                    Ok(id) => ses.set_age_limit(id, l).map_err(PostError::from),
                    Err(_) => Ok(()), // u64::MAX is not an id: nothing to call
                },
                Op::Query(s, az, el, k) => {
                    let _ = ses.query(&Query::default().near(az, el, k).spm(&s));
                    let _ = ses.query(&Query::default().cone(Cone { az_deg: az, el_deg: el, half_angle_deg: el }));
                    if let Ok(node) = NodeId::try_from(k.saturating_mul(7)) {
                        let _ = ses.query(&Query::default().node(node).between(az, el));
                    }
                    let mut out = Vec::new();
                    ses.events_near(az, el, k, &mut out);
                    Ok(())
                }
            };
            if let Err(error) = result {
                refused += u64::from(matches!(error, PostError::Rejected(_)));
                prop_assert_eq!(snapshot(&ses), before, "a refusal changed the store");
            }
            for s in ses.salience() {
                prop_assert!(s.is_finite() && s >= 0.0);
            }
            let now = ses.now();
            for e in ses.events() {
                prop_assert!(e.age(now) < 1.0);
                prop_assert!(e.az_deg > -180.0 && e.az_deg <= 180.0);
            }
        }
        let counted: u64 = ses.rejected().total();
        prop_assert_eq!(counted, refused, "every refusal is counted");
    }
}

#[test]
fn each_kind_of_bad_event_is_refused_with_its_reason() {
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
    let ok = || EventInput::new("ir", "ir", 10.0, Some(0.0));
    let cases: Vec<(EventInput, &str)> = vec![
        (EventInput { az_deg: f64::NAN, ..ok() }, "not_finite"),
        (EventInput { el_deg: Some(f64::INFINITY), ..ok() }, "not_finite"),
        (EventInput { el_deg: Some(91.0), ..ok() }, "out_of_range"),
        (EventInput { age_limit_secs: 0.0, ..ok() }, "out_of_range"),
        (EventInput { age_limit_secs: -3.0, ..ok() }, "out_of_range"),
        (EventInput { latency_secs: -1.0, ..ok() }, "future"),
        (EventInput { latency_secs: 40.0, ..ok() }, "expired_on_arrival"),
        (EventInput { confidence: 1.5, ..ok() }, "out_of_range"),
        (EventInput { spm: String::new(), ..ok() }, "empty_field"),
    ];
    for (input, kind) in cases {
        let err = ses.post(input, 5.0).unwrap_err();
        assert_eq!(err.kind(), kind, "{err}");
    }
    ses.post(ok(), 5.0).unwrap();
    let backwards = ses.post(ok(), 4.0).unwrap_err();
    assert!(matches!(backwards, PostError::Usage(UsageError::ClockBackwards { .. })), "{backwards}");
    assert_eq!(ses.live_count(), 1);
    // Azimuth is wrapped, not refused.
    let id = ses.post(EventInput { az_deg: 370.0, ..ok() }, 5.0).unwrap();
    assert!((ses.event(id).unwrap().az_deg - 10.0).abs() < 1e-9);
    let id = ses.post(EventInput { az_deg: -180.0, ..ok() }, 5.0).unwrap();
    assert_eq!(ses.event(id).unwrap().az_deg, 180.0);
    // The nine refused inputs are counted; the wrong clock was the caller's mistake.
    assert_eq!(ses.rejected().total(), 9);
}

/// The age rules applied to an event are kept in a 64-bit mask: a 65th rule is refused when
/// the SES is built, naming the option, instead of being silently ignored (issue 21).
#[test]
fn more_age_rules_than_the_mask_holds_are_refused_by_name() {
    use ses_core::{AgeRule, MAX_AGE_RULES};
    let rule = AgeRule { when: vec!["face".into()], factor: 2.0 };
    let mut binding = BindingOptions { age_rules: vec![rule; MAX_AGE_RULES], ..BindingOptions::default() };
    assert!(Ses::new(SesOptions::default(), binding.clone()).is_ok());
    binding.age_rules.push(AgeRule { when: vec!["sound".into()], factor: 2.0 });
    let error = Ses::new(SesOptions::default(), binding).unwrap_err();
    assert_eq!(error.field, "binding.age_rules");
    assert!(error.to_string().contains("65 rules"), "{error}");
}
