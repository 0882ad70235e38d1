//! Retrieval (the SES Manager, spec 4) against brute-force filters over every live event,
//! and event binding through the SES (spec 6).

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::collections::HashSet;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use ses_core::{
    AgeRule, BindingOptions, Cone, ContextRule, EventInput, Metric, Query, Ses, SesOptions, TemporalBinder,
};
use ses_dome::unit_from_az_el;

fn filled(seed: u64, count: usize) -> Ses {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
    let mut t = 0.0;
    for _ in 0..count {
        t += 0.01;
        let spm = ["ir_motion", "sound_localization", "face_detection"][rng.random_range(0..3)];
        let sensor = ["ir", "sound", "visual"][rng.random_range(0..3)];
        let el = if rng.random_bool(0.2) { None } else { Some(rng.random_range(-80.0..80.0)) };
        let mut e = EventInput::new(spm, sensor, rng.random_range(-180.0..180.0), el).with_age_limit(100.0);
        if rng.random_bool(0.5) {
            e = e.with_identifier(["kim", "lee"][rng.random_range(0..2)]);
        }
        if rng.random_bool(0.5) {
            e = e.with_tags(["person", "face"]);
        }
        ses.post(e, t).unwrap();
    }
    ses
}

fn ids(events: &[&ses_core::Event]) -> Vec<u64> {
    events.iter().map(|e| e.id.get()).collect()
}

#[test]
fn every_kind_of_query_equals_a_brute_force_filter() {
    let ses = filled(3, 3000);
    let all: Vec<&ses_core::Event> = ses.events().collect();
    let check = |q: Query<'_>, keep: &dyn Fn(&ses_core::Event) -> bool| {
        let expected: Vec<u64> = all.iter().filter(|e| keep(e)).map(|e| e.id.get()).collect();
        assert_eq!(ids(&ses.query(&q)), expected, "{q:?}");
    };
    check(Query::default().spm("face_detection"), &|e| e.spm == "face_detection");
    check(Query::default().sensor("ir"), &|e| e.sensor == "ir");
    check(Query::default().sensors(&["ir", "sound"]), &|e| e.sensor == "ir" || e.sensor == "sound");
    check(Query::default().identifier("kim"), &|e| e.identifier.as_deref() == Some("kim"));
    check(Query::default().tag("person"), &|e| e.tags.iter().any(|t| t == "person"));
    check(Query::default().tag("nothing"), &|_| false);
    let node = all[17].node;
    check(Query::default().node(node), &|e| e.node == node);
    check(Query::default().between(5.0, 10.0), &|e| (5.0..=10.0).contains(&e.t_detect));
    let now = ses.now();
    check(Query::default().within_last(2.0), &|e| now - e.t_detect <= 2.0);
    check(Query::default().max_age(0.1), &|e| e.age(now) <= 0.1);
    for (az, el, rings) in [(0.0, 0.0, 0), (30.0, 10.0, 1), (179.0, -5.0, 2), (-90.0, 89.0, 3), (10.0, -89.0, 5)] {
        let centre = ses.dome().nearest_az_el(az, el, Metric::Sphere).unwrap();
        let ring: HashSet<_> = ses.dome().ring_neighbourhood(centre, rings).iter().map(|r| r.node).collect();
        check(Query::default().near(az, el, rings), &|e| ring.contains(&e.node));
        check(Query::default().near(az, el, rings).sensor("visual"), &|e| {
            ring.contains(&e.node) && e.sensor == "visual"
        });
        let mut near = Vec::new();
        ses.events_near(az, el, rings, &mut near);
        // The same events, nearest ring first: ordered by (ring, node, id).
        let hops: std::collections::HashMap<_, _> =
            ses.dome().ring_neighbourhood(centre, rings).iter().map(|r| (r.node, r.hops)).collect();
        let mut expected: Vec<_> = all.iter().filter(|e| ring.contains(&e.node)).collect();
        expected.sort_by_key(|e| (hops[&e.node], e.node, e.id));
        assert_eq!(near, expected.iter().map(|e| e.id).collect::<Vec<_>>());
    }
    for (az, el, half) in
        [(20.0, 0.0, 10.0), (180.0, 0.0, 5.0), (0.0, 90.0, 15.0), (-45.0, -30.0, 30.0), (0.0, 0.0, 120.0)]
    {
        let axis = unit_from_az_el(az, el);
        let cos_half = f64::to_radians(half).cos();
        let cone = Cone { az_deg: az, el_deg: el, half_angle_deg: half };
        let inside = |e: &ses_core::Event| unit_from_az_el(e.az_deg, e.el_deg.unwrap_or(0.0)).dot(&axis) >= cos_half;
        check(Query::default().cone(cone), &inside);
        // "Events within 10 deg of this direction in the last 2 s, from these sensors."
        check(Query::default().cone(cone).within_last(2.0).sensors(&["sound", "visual"]), &|e| {
            inside(e) && now - e.t_detect <= 2.0 && (e.sensor == "sound" || e.sensor == "visual")
        });
    }
}

#[test]
fn a_location_query_does_not_depend_on_events_elsewhere() {
    // The same neighbourhood, with 100 or 20,000 events elsewhere on the sphere.
    for count in [100, 20_000] {
        let mut ses = filled(4, 0);
        let mut t = 0.0;
        for i in 0..count {
            t += 0.001;
            let az = 90.0 + f64::from(i % 180);
            ses.post(EventInput::new("ir", "ir", az, Some(0.0)).with_age_limit(1000.0), t).unwrap();
        }
        ses.post(EventInput::new("ir", "ir", -60.0, Some(0.0)).with_age_limit(1000.0), t).unwrap();
        assert_eq!(ses.query(&Query::default().near(-60.0, 0.0, 1)).len(), 1);
    }
}

#[test]
fn binding_through_the_ses_uses_the_configured_binder_and_context_rules() {
    let binding = BindingOptions {
        temporal: TemporalBinder::Gated,
        context: vec![ContextRule { a: "table".into(), b: "motion".into() }],
        ..BindingOptions::default()
    };
    let mut ses = Ses::new(SesOptions::default(), binding).unwrap();
    // An earlier, separate source at the same place: another group in time.
    let old = ses.post(EventInput::new("face", "visual", 20.0, Some(1.0)), 5.0).unwrap();
    let a = ses.post(EventInput::new("ir_motion", "ir", 20.0, Some(0.0)).with_tags(["motion"]), 10.0).unwrap();
    let b = ses.post(EventInput::new("sound", "sound", 21.0, Some(0.0)), 10.05).unwrap();
    let table = ses.post(EventInput::new("colour", "visual", 28.0, Some(0.0)).with_tags(["table"]), 10.1).unwrap();
    let scan = ses.scan(10.2).unwrap();
    let focus = scan.focus.expect("a focus");
    assert!(focus.contributors.iter().any(|c| c.event == table), "the table reaches the focus spatially");
    let bound = scan.binding.expect("a bound group").events;
    assert!(bound.contains(&a) && bound.contains(&b), "{bound:?}");
    assert!(!bound.contains(&old), "five seconds earlier: another source");
    assert!(!bound.contains(&table), "a table and motion cannot share a source: {bound:?}");
}

#[test]
fn age_limits_change_with_what_was_bound() {
    let binding = BindingOptions {
        temporal: TemporalBinder::None,
        age_rules: vec![
            AgeRule { when: vec!["green".into(), "motion".into()], factor: 0.5 },
            AgeRule { when: vec!["task".into()], factor: 2.0 },
        ],
        ..BindingOptions::default()
    };
    let mut ses = Ses::new(SesOptions::default(), binding).unwrap();
    let ball = ses
        .post(EventInput::new("colour", "visual", 0.0, Some(0.0)).with_identifier("green").with_age_limit(60.0), 1.0)
        .unwrap();
    let motion = ses
        .post(EventInput::new("vmotion", "visual", 0.5, Some(0.0)).with_tags(["motion"]).with_age_limit(30.0), 1.0)
        .unwrap();
    ses.scan(1.0).unwrap();
    assert_eq!(ses.event(ball).unwrap().age_limit_secs, 30.0);
    assert_eq!(ses.event(motion).unwrap().age_limit_secs, 15.0);
    ses.scan(1.1).unwrap();
    assert_eq!(ses.event(ball).unwrap().age_limit_secs, 30.0, "each rule applies once per event");
    // The shorter limit takes effect: the motion event expires at t = 16.
    ses.advance(16.0).unwrap();
    assert!(ses.event(motion).is_none());
    assert!(ses.event(ball).is_some());
    // A task-relevant event lives longer once bound.
    ses.define_task("look", &["person"]);
    ses.set_task_value("look", 2.0, 20.0).unwrap();
    let person = ses
        .post(EventInput::new("face", "visual", 90.0, Some(0.0)).with_tags(["person"]).with_age_limit(10.0), 20.0)
        .unwrap();
    ses.scan(20.0).unwrap();
    assert_eq!(ses.event(person).unwrap().age_limit_secs, 20.0);
    let s = ses.salience();
    let r = ses_core::reference::salience(&ses);
    assert!(s.iter().zip(&r).all(|(a, b)| (a - b).abs() <= 1e-12 * b.max(1.0)));
}

#[test]
fn a_long_lived_event_among_many_short_ones_stays_found_and_costs_no_memory_per_id() {
    // A landmark that lives for a day while an SPM posts at 1 kHz events that live 20 ms.
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
    let landmark =
        ses.post(EventInput::new("landmark", "visual", 30.0, Some(0.0)).with_age_limit(86_400.0), 0.0).unwrap();
    let mut t = 0.0;
    for i in 0..60_000 {
        t += 1e-3;
        let az = f64::from(i % 360) - 180.0;
        ses.post(EventInput::new("ir_motion", "ir", az, Some(10.0)).with_age_limit(0.02), t).unwrap();
    }
    assert!(ses.live_count() <= 25, "{}", ses.live_count());
    assert_eq!(ses.event(landmark).map(|e| e.id), Some(landmark));
    assert_eq!(ses.events().next().map(|e| e.id), Some(landmark), "id order: the landmark first");
    let found = ses.query(&Query::default().spm("landmark"));
    assert_eq!(ids(&found), vec![landmark.get()]);
    // The slot index holds live events, not every id posted since the landmark.
    let bytes = ses.memory_per_event_bytes();
    assert!(bytes < 2_000.0, "{bytes:.0} bytes per live event");
    // Purged when its age reaches 1, in the very advance that gets there.
    ses.advance(86_400.0).unwrap();
    assert_eq!(ses.event(landmark), None);
    assert_eq!(ses.live_count(), 0);
}
