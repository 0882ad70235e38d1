//! The attention network's behaviour against the spec's equations (section 5).

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use ses_core::{
    BindingOptions, Decay, EventInput, InhibitionOptions, Metric, NodeId, OneD, SalienceForm, Ses, SesOptions,
    SpmAttention, TemporalBinder,
};

fn ses(options: SesOptions) -> Ses {
    Ses::new(options, BindingOptions::default()).expect("valid options")
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-300)
}

#[test]
fn a_single_event_spreads_incidence_by_the_radial_basis_function() {
    let mut ses = ses(SesOptions::default());
    let id = ses.post(EventInput::new("ir_motion", "ir", 0.0, Some(0.0)), 1.0).unwrap();
    let node = ses.event(id).unwrap().node;
    assert!(close(ses.node_salience(node), 1.0, 1e-12));
    for ring in ses.dome().ring_neighbourhood(node, 3) {
        let s = ses.node_salience(ring.node);
        if ring.hops == 0 {
            continue;
        }
        if ring.hops > 2 {
            assert_eq!(s, 0.0, "max_edges = 2 stops the spread");
            continue;
        }
        let d = ses.dome().distance_deg(node, ring.node, ses_core::Metric::Sphere);
        let expected = (-d * d / 200.0).exp() / f64::from(ring.hops);
        assert!(close(s, expected, 1e-12), "hops {} d {d}: {s} vs {expected}", ring.hops);
    }
}

#[test]
fn without_the_edge_factor_incidence_is_not_divided_by_hops() {
    let mut ses = ses(SesOptions { edge_factor: false, ..SesOptions::default() });
    let id = ses.post(EventInput::new("ir_motion", "ir", 0.0, Some(0.0)), 1.0).unwrap();
    let node = ses.event(id).unwrap().node;
    let far = ses.dome().ring_neighbourhood(node, 2).into_iter().find(|r| r.hops == 2).unwrap();
    let d = ses.dome().distance_deg(node, far.node, ses_core::Metric::Sphere);
    assert!(close(ses.node_salience(far.node), (-d * d / 200.0).exp(), 1e-12));
}

#[test]
fn incidence_decays_linearly_or_exponentially_with_age() {
    for (decay, expected) in [(Decay::Linear, 0.5), (Decay::Exponential, (-0.5_f64).exp())] {
        let mut ses = ses(SesOptions { decay, ..SesOptions::default() });
        let input = EventInput::new("ir_motion", "ir", 40.0, Some(10.0)).with_latency(0.2).with_age_limit(30.0);
        let id = ses.post(input, 10.2).unwrap();
        let node = ses.event(id).unwrap().node;
        assert_eq!(ses.event(id).unwrap().t_detect, 10.0);
        ses.advance(25.0).unwrap();
        assert!(close(ses.node_salience(node), expected, 1e-12), "{decay:?}");
        ses.advance(40.0).unwrap();
        assert!(ses.event(id).is_none(), "purged at Age = 1");
        assert_eq!(ses.node_salience(node), 0.0);
        assert_eq!(ses.take_purged(), vec![id]);
    }
}

#[test]
fn task_relevance_follows_the_task_table_at_once_and_does_not_decay() {
    let mut ses = ses(SesOptions::default());
    ses.define_task("look at person", &["person"]);
    let id = ses.post(EventInput::new("face", "visual", 10.0, Some(0.0)).with_tags(["person"]), 1.0).unwrap();
    let node = ses.event(id).unwrap().node;
    assert!(close(ses.node_salience(node), 1.0, 1e-12));
    ses.set_task_value("look at person", 3.0, 2.0).unwrap();
    let decay = 1.0 - 1.0 / 30.0;
    assert!(close(ses.node_salience(node), decay + 3.0, 1e-12));
    ses.advance(16.0).unwrap();
    assert!(close(ses.node_salience(node), 0.5 + 3.0, 1e-12));
    ses.set_task_value("look at person", 0.0, 17.0).unwrap();
    assert!(close(ses.node_salience(node), 1.0 - 16.0 / 30.0, 1e-12));
    let unknown = ses.set_task_value("no such task", 1.0, 18.0).unwrap_err();
    assert_eq!(unknown, ses_core::UsageError::UnknownTask { name: "no such task".into() });
    assert_eq!(unknown.to_string(), "unknown task `no such task`");
    assert!(ses.set_task_value("look at person", f64::NAN, 18.0).is_err());
    // Wrong calls are the caller's mistakes, not refused inputs: they are not counted.
    assert_eq!(ses.rejected().total(), 0);
}

#[test]
fn a_normalised_band_never_outweighs_a_two_dimensional_event() {
    let peak = |one_d: OneD| {
        let mut ses = ses(SesOptions { one_d, ..SesOptions::default() });
        ses.post(EventInput::new("sound", "sound", 20.0, None), 1.0).unwrap();
        let field = ses.layers().salience;
        field.iter().copied().fold(0.0, f64::max)
    };
    let summed = peak(OneD::Band);
    assert!(summed > 2.0, "the plain band sums its nodes' kernels: {summed}");
    let normalised = peak(OneD::NormalisedBand);
    assert!(close(normalised, 1.0, 1e-12), "{normalised}");
    // Its shape is the band's: the same nodes, in the same proportions.
    let shape = |one_d: OneD| {
        let mut ses = ses(SesOptions { one_d, ..SesOptions::default() });
        ses.post(EventInput::new("sound", "sound", 20.0, None), 1.0).unwrap();
        ses.layers().salience
    };
    let (a, b) = (shape(OneD::Band), shape(OneD::NormalisedBand));
    for (x, y) in a.iter().zip(&b) {
        assert!((x == &0.0) == (y == &0.0) && (x * normalised / summed - y).abs() < 1e-12);
    }
}

#[test]
fn habituation_of_one_dimensional_events_does_not_depend_on_the_band() {
    let counts = |one_d: OneD| -> Vec<f64> {
        let mut ses = ses(SesOptions { one_d, ..SesOptions::default() });
        (0..12)
            .map(|i| {
                let az = if i % 5 == 4 { 40.0 } else { 10.0 };
                let id = ses.post(EventInput::new("ir", "ir", az, None), 1.0 + 0.1 * f64::from(i)).unwrap();
                ses.event(id).unwrap().habituation
            })
            .collect()
    };
    let horizon = counts(OneD::Horizon);
    assert!(horizon.iter().any(|&h| h < 0.1) && horizon.iter().filter(|&&h| h == 1.0).count() > 1, "{horizon:?}");
    assert_eq!(counts(OneD::Band), horizon);
    assert_eq!(counts(OneD::NormalisedBand), horizon);
}

#[test]
fn multiplicative_task_relevance_scales_the_decaying_incidence() {
    let mut ses =
        ses(SesOptions { task_relevance: ses_core::TaskRelevanceForm::Multiplicative, ..SesOptions::default() });
    ses.define_task("look at person", &["person"]);
    let id = ses.post(EventInput::new("face", "visual", 10.0, Some(0.0)).with_tags(["person"]), 1.0).unwrap();
    let node = ses.event(id).unwrap().node;
    let other = ses.post(EventInput::new("ir", "ir", 10.0, Some(0.0)), 1.0).unwrap();
    assert_eq!(ses.event(other).unwrap().node, node);
    assert!(close(ses.node_salience(node), 2.0, 1e-12), "no current task: incidence only");
    ses.set_task_value("look at person", 3.0, 2.0).unwrap();
    let decay = 1.0 - 1.0 / 30.0;
    // S = a_TR * I for the matching event, I for the other (the additive reading: 3 + 2 I).
    assert!(close(ses.node_salience(node), 3.0 * decay + decay, 1e-12), "{}", ses.node_salience(node));
    ses.advance(16.0).unwrap();
    assert!(close(ses.node_salience(node), 4.0 * 0.5, 1e-12), "it decays with the incidence");
    ses.set_task_value("look at person", 0.0, 17.0).unwrap();
    assert!(close(ses.node_salience(node), 2.0 * (1.0 - 16.0 / 30.0), 1e-12));
}

#[test]
fn a_task_at_its_forms_neutral_weight_leaves_the_salience_as_without_it() {
    for form in [ses_core::TaskRelevanceForm::Additive, ses_core::TaskRelevanceForm::Multiplicative] {
        let mut ses = ses(SesOptions { task_relevance: form, ..SesOptions::default() });
        ses.define_task("look at person", &["person"]);
        let id = ses.post(EventInput::new("face", "visual", 10.0, Some(0.0)).with_tags(["person"]), 1.0).unwrap();
        let node = ses.event(id).unwrap().node;
        ses.advance(2.0).unwrap();
        let without = ses.node_salience(node);
        ses.set_task_value("look at person", form.neutral_weight(), 2.0).unwrap();
        assert!(close(ses.node_salience(node), without, 1e-12), "{form:?}: {} vs {without}", ses.node_salience(node));
        ses.set_task_value("look at person", form.neutral_weight() + 0.5, 2.0).unwrap();
        assert!(ses.node_salience(node) > without + 1e-6, "{form:?}: a larger weight raises it");
    }
}

#[test]
fn habituation_counts_repeats_and_resets_by_the_rules() {
    let mut ses = ses(SesOptions::default());
    let post = |ses: &mut Ses, t: f64, az: f64, id: Option<&str>| {
        let mut e = EventInput::new("ir_motion", "ir", az, Some(0.0));
        if let Some(i) = id {
            e = e.with_identifier(i);
        }
        let id = ses.post(e, t).unwrap();
        ses.event(id).unwrap().habituation_count
    };
    assert_eq!(post(&mut ses, 1.0, 0.0, None), 0, "novel");
    assert_eq!(post(&mut ses, 2.0, 0.0, None), 1);
    assert_eq!(post(&mut ses, 3.0, 0.0, None), 2);
    assert_eq!(post(&mut ses, 4.0, 30.0, None), 0, "new location");
    assert_eq!(post(&mut ses, 5.0, 30.0, None), 1);
    assert_eq!(post(&mut ses, 6.0, 30.0, Some("kim")), 0, "new identifier");
    assert_eq!(post(&mut ses, 9.0, 30.0, Some("kim")), 0, "window passed");
    assert_eq!(post(&mut ses, 10.0, 30.0, Some("kim")), 1);
    ses.define_task("kim", &["kim"]);
    ses.set_task_value("kim", 2.0, 10.5).unwrap();
    assert_eq!(post(&mut ses, 11.0, 30.0, Some("kim")), 0, "task just became current");
    assert_eq!(post(&mut ses, 12.0, 30.0, Some("kim")), 1);
    let id = ses.post(EventInput::new("ir_motion", "ir", 30.0, Some(0.0)).with_identifier("kim"), 13.0).unwrap();
    let e = ses.event(id).unwrap();
    assert_eq!(e.habituation_count, 2);
    assert!(close(e.habituation, (-2.0_f64).exp(), 1e-15));
    // A change of confidence band resets.
    let id = ses
        .post(EventInput::new("ir_motion", "ir", 30.0, Some(0.0)).with_identifier("kim").with_confidence(0.1), 14.0)
        .unwrap();
    assert_eq!(ses.event(id).unwrap().habituation_count, 0);
}

#[test]
fn habituation_options_off_and_min_repeats() {
    let mut off = ses(SesOptions {
        habituation: ses_core::HabituationOptions { on: false, ..Default::default() },
        ..SesOptions::default()
    });
    let mut late = ses(SesOptions {
        habituation: ses_core::HabituationOptions { min_repeats: 2, ..Default::default() },
        ..SesOptions::default()
    });
    let mut hs = Vec::new();
    for t in 1..=4 {
        let a = off.post(EventInput::new("ir", "ir", 0.0, Some(0.0)), f64::from(t)).unwrap();
        let b = late.post(EventInput::new("ir", "ir", 0.0, Some(0.0)), f64::from(t)).unwrap();
        hs.push((off.event(a).unwrap().habituation, late.event(b).unwrap().habituation));
    }
    assert!(hs.iter().all(|(a, _)| *a == 1.0));
    assert_eq!(hs[0].1, 1.0);
    assert_eq!(hs[1].1, 1.0);
    assert_eq!(hs[2].1, 1.0);
    assert!(close(hs[3].1, (-1.0_f64).exp(), 1e-15));
}

/// `same_place_deg`: a still source whose readings straddle a node boundary keeps habituating
/// when the readings lie within the radius of the streak's first reading; without it (the
/// spec's same node) every hop resets. A source drifting in small steps leaves the anchor and
/// is novel again, and one-dimensional events compare azimuths across the seam.
#[test]
fn same_place_within_the_spm_radius_keeps_a_jittering_source_habituating() {
    let with_radius = |deg: Option<f64>| {
        let mut options = SesOptions::default();
        options.spm.insert("ir".into(), SpmAttention { same_place_deg: deg, ..SpmAttention::default() });
        ses(options)
    };
    let counts = |ses: &mut Ses, readings: &[(f64, Option<f64>)]| -> Vec<u32> {
        readings
            .iter()
            .enumerate()
            .map(|(i, &(az, el))| {
                let id = ses.post(EventInput::new("ir", "ir", az, el), 1.0 + 0.5 * i as f64).unwrap();
                ses.event(id).unwrap().habituation_count
            })
            .collect()
    };
    // Find two azimuths 1 degree apart on either side of a node boundary at el = 0.
    let probe = with_radius(None);
    let dome = probe.dome();
    let node_at = |az: f64| dome.nearest_az_el(az, 0.0, Metric::Sphere).unwrap();
    let boundary = (0..3600).map(|k| f64::from(k) / 10.0 - 179.9).find(|&az| node_at(az) != node_at(az + 1.0)).unwrap();
    let (a, b) = (boundary, boundary + 1.0);
    let hops = [(a, Some(0.0)), (b, Some(0.0)), (a, Some(0.0)), (b, Some(0.0))];
    assert_eq!(counts(&mut with_radius(None), &hops), vec![0, 0, 0, 0], "same node only: every hop resets");
    assert_eq!(counts(&mut with_radius(Some(2.0)), &hops), vec![0, 1, 2, 3], "within 2 degrees: one place");
    assert_eq!(counts(&mut with_radius(Some(0.5)), &hops), vec![0, 0, 0, 0], "a radius below the hop");

    // Drifting 1.5 degrees a reading, within 2 degrees of the last reading every time, but the
    // anchor is the streak's first reading: the third step is 3 degrees from it.
    let drift: Vec<(f64, Option<f64>)> = (0..5).map(|k| (10.0 + 1.5 * f64::from(k), Some(40.0))).collect();
    let drifting = counts(&mut with_radius(Some(2.0)), &drift);
    assert!(drifting.contains(&0) && drifting[1..].contains(&0), "the drift leaves the place: {drifting:?}");

    // One-dimensional: two azimuths 2 degrees apart across the seam, at different nodes.
    let p = (0..40).map(|k| 176.0 + 0.1 * f64::from(k)).find(|&p| node_at(p) != node_at(p + 2.0 - 360.0)).unwrap();
    let seam = [(p, None), (p + 2.0 - 360.0, None), (p, None)];
    assert_eq!(counts(&mut with_radius(None), &seam), vec![0, 0, 0]);
    assert_eq!(counts(&mut with_radius(Some(2.5)), &seam), vec![0, 1, 2], "wrapped, not 358 degrees apart");

    let mut bad = SesOptions::default();
    bad.spm.insert("ir".into(), SpmAttention { same_place_deg: Some(f64::NAN), ..SpmAttention::default() });
    let err = Ses::new(bad, BindingOptions::default()).err().unwrap().to_string();
    assert!(err.contains("ses.spm.ir.same_place_deg"), "{err}");
}

#[test]
fn the_three_salience_forms() {
    // One habitual (S = 1) task-relevant event: paper (I + TR) H, tr_immune I H + TR,
    // habit_boost I / H + TR once binding found it co-occurring.
    let forms = [SalienceForm::Paper, SalienceForm::TrImmune, SalienceForm::HabitBoost];
    let h = (-1.0_f64).exp();
    let mut results = Vec::new();
    for salience in forms {
        let mut ses = Ses::new(
            SesOptions { salience, ..SesOptions::default() },
            BindingOptions { temporal: TemporalBinder::None, ..BindingOptions::default() },
        )
        .unwrap();
        ses.define_task("t", &["wave"]);
        ses.set_task_value("t", 2.0, 0.0).unwrap();
        ses.post(EventInput::new("ir", "ir", 0.0, Some(0.0)).with_tags(["wave"]), 1.0).unwrap();
        let id = ses.post(EventInput::new("ir", "ir", 0.0, Some(0.0)).with_tags(["wave"]), 1.0).unwrap();
        assert_eq!(ses.event(id).unwrap().habituation_count, 1);
        let node = ses.event(id).unwrap().node;
        let before = ses.node_salience(node);
        ses.scan(1.0).unwrap();
        results.push((before, ses.node_salience(node)));
    }
    // Two events at the same node: the first novel (H = 1), the second habitual.
    assert!(close(results[0].0, (1.0 + 2.0) + (1.0 + 2.0) * h, 1e-12));
    assert!(close(results[1].0, (1.0 + 2.0) + (h + 2.0), 1e-12));
    assert!(close(results[2].0, results[1].0, 1e-12), "before binding, habit_boost is tr_immune");
    assert!(close(results[2].1, (1.0 + 2.0) + (1.0 / h + 2.0), 1e-12), "after binding: I / H + TR");
}

#[test]
fn focus_is_the_most_salient_node_with_contributor_shares() {
    let mut ses = ses(SesOptions::default());
    assert_eq!(
        {
            ses.advance(0.5).unwrap();
            ses.focus()
        },
        None,
        "nothing salient: no winner"
    );
    let a = ses.post(EventInput::new("ir", "ir", 30.0, Some(0.0)), 1.0).unwrap();
    let b = ses.post(EventInput::new("sound", "sound", 31.0, Some(0.0)), 1.0).unwrap();
    ses.post(EventInput::new("colour", "visual", -60.0, Some(0.0)), 1.0).unwrap();
    let focus = {
        ses.advance(1.5).unwrap();
        ses.focus()
    }
    .expect("a winner");
    let salience = ses.salience();
    let (best, best_s) =
        salience.iter().enumerate().fold((0, f64::MIN), |acc, (k, &s)| if s > acc.1 { (k, s) } else { acc });
    assert_eq!(focus.node, NodeId::try_from(best as u32).unwrap());
    assert!(close(focus.salience, best_s, 1e-12));
    let ids: Vec<_> = focus.contributors.iter().map(|c| c.event).collect();
    assert!(ids.contains(&a) && ids.contains(&b) && ids.len() == 2);
    let total: f64 = focus.contributors.iter().map(|c| c.share).sum();
    assert!(close(total, 1.0, 1e-12));
}

#[test]
fn a_lone_contributor_has_the_whole_share() {
    // Shares are parts over their sum: exactly 1 for one event, at any age, under both decays.
    for decay in [Decay::Linear, Decay::Exponential] {
        let mut ses = ses(SesOptions { decay, ..SesOptions::default() });
        let id = ses.post(EventInput::new("ir", "ir", 12.3, Some(4.5)).with_age_limit(7.0), 1.0).unwrap();
        for t in [1.0, 2.7, 6.9] {
            let focus = {
                ses.advance(t).unwrap();
                ses.focus()
            }
            .expect("a winner");
            assert_eq!(focus.contributors, [ses_core::Contributor { event: id, share: 1.0 }], "{decay:?} at {t}");
        }
    }
}

#[test]
fn contributors_come_nearest_first_and_sort_by_share() {
    let mut ses = ses(SesOptions::default());
    let centre = ses.post(EventInput::new("ir", "ir", 30.0, Some(0.0)), 1.0).unwrap();
    let node = ses.event(centre).unwrap().node;
    // Events on the winner's first and second rings, and a band through it, posted in an
    // order unlike the gathering order: second ring first, the band, then the first ring.
    let rings = ses.dome().ring_neighbourhood(node, 2);
    let at = |ses: &Ses, hops: u32| {
        let n = ses.dome().node(rings.iter().find(|r| r.hops == hops).unwrap().node);
        (n.az_deg, n.el_deg)
    };
    let (az2, el2) = at(&ses, 2);
    let far = ses.post(EventInput::new("ir", "ir", az2, Some(el2)), 1.0).unwrap();
    let band = ses.post(EventInput::new("sound", "sound", 30.0, None), 1.0).unwrap();
    let (az1, el1) = at(&ses, 1);
    let near = ses.post(EventInput::new("ir", "ir", az1, Some(el1)), 1.0).unwrap();
    // A second event at the centre with a larger share than the first (less decayed).
    let late = ses.post(EventInput::new("colour", "visual", 30.0, Some(0.0)), 2.0).unwrap();
    let mut focus = {
        ses.advance(2.0).unwrap();
        ses.focus()
    }
    .expect("a winner");
    assert_eq!(focus.node, node);
    let gathered: Vec<_> = focus.contributors.iter().map(|c| c.event).collect();
    assert_eq!(gathered, [centre, late, near, far, band], "winner's events, then hop by hop, then bands");

    let strongest = focus.strongest().unwrap();
    let gathered_shares = focus.contributors.clone();
    focus.sort_by_share();
    assert_eq!(focus.contributors[0], strongest);
    assert!(
        focus
            .contributors
            .windows(2)
            .all(|w| w[0].share > w[1].share || (w[0].share == w[1].share && w[0].event < w[1].event)),
        "{:?}",
        focus.contributors
    );
    let mut a = gathered_shares.clone();
    let mut b = focus.contributors.clone();
    a.sort_by_key(|c| c.event);
    b.sort_by_key(|c| c.event);
    assert_eq!(a, b, "sorting keeps every contributor and its share bit for bit");
}

#[test]
fn one_dimensional_events_are_contributors_wherever_their_band_reaches() {
    // Band spreads (explicit lists) among point events, several reaching the focus.
    let mut ses = ses(SesOptions::default());
    let mut one_d = Vec::new();
    for i in 0..6 {
        one_d.push(ses.post(EventInput::new("sound", "sound", 40.0 + f64::from(i) * 0.5, None), 1.0).unwrap());
        ses.post(EventInput::new("ir", "ir", -100.0 + f64::from(i) * 20.0, Some(5.0)), 1.0).unwrap();
    }
    // The focus sits on the bands, where they overlap a point event.
    let point = ses.post(EventInput::new("colour", "visual", 41.0, Some(-20.0)), 1.0).unwrap();
    let focus = {
        ses.advance(1.5).unwrap();
        ses.focus()
    }
    .expect("a winner");
    let ids: Vec<_> = focus.contributors.iter().map(|c| c.event).collect();
    assert!(ids.contains(&point), "{ids:?}");
    assert!(one_d.iter().all(|id| ids.contains(id)), "every band reaches the focus: {ids:?}");
    let total: f64 = focus.contributors.iter().map(|c| c.share).sum();
    assert!(close(total, 1.0, 1e-12), "{total}");
    // Purged band events leave the list.
    ses.advance(100.0).unwrap();
    let late = ses.post(EventInput::new("sound", "sound", 41.0, None), 100.0).unwrap();
    let focus = {
        ses.advance(100.0).unwrap();
        ses.focus()
    }
    .expect("a winner");
    assert_eq!(focus.contributors.iter().map(|c| c.event).collect::<Vec<_>>(), [late]);
}

#[test]
fn ties_go_to_the_lowest_node_id() {
    let mut ses = ses(SesOptions::default());
    // The same event at two nodes far apart: equal salience.
    let n1 = ses.dome().node(NodeId::try_from(100).unwrap()).clone();
    let n2 = ses.dome().node(NodeId::try_from(900).unwrap()).clone();
    ses.post(EventInput::new("a", "ir", n2.az_deg, Some(n2.el_deg)), 1.0).unwrap();
    ses.post(EventInput::new("b", "ir", n1.az_deg, Some(n1.el_deg)), 1.0).unwrap();
    let focus = {
        ses.advance(1.0).unwrap();
        ses.focus()
    }
    .unwrap();
    assert_eq!(focus.node, NodeId::try_from(100).unwrap());
}

#[test]
fn one_dimensional_events_spread_along_the_band_or_the_horizon() {
    let mut band = ses(SesOptions::default());
    let mut horizon = ses(SesOptions { one_d: OneD::Horizon, ..SesOptions::default() });
    let a = band.post(EventInput::new("sound", "sound", 45.0, None), 1.0).unwrap();
    let b = horizon.post(EventInput::new("sound", "sound", 45.0, None), 1.0).unwrap();
    let node = band.event(a).unwrap().node;
    assert_eq!(node, horizon.event(b).unwrap().node, "registered once at el = 0");
    assert!(band.dome().node(node).el_deg.abs() < 3.0);
    let low = band.dome().nearest_az_el(45.0, -40.0, ses_core::Metric::Sphere).unwrap();
    assert!(band.node_salience(low) > 0.5, "the band reaches el = -40");
    assert_eq!(horizon.node_salience(low), 0.0, "the horizon spread does not");
    assert_eq!(band.event(a).unwrap().el_deg, None);
}

#[test]
fn a_band_spreads_from_every_node_its_samples_are_nearest() {
    // The band (spec 5): every distinct nearest node at el = -45, -45 + step, ..., 10 (a step
    // of an eighth of the node spacing), each spreading a point kernel with a_I halved. Found
    // here with the dome's public nearest-node query at every sample.
    for (frequency, metric) in [(5, Metric::Sphere), (14, Metric::Sphere), (23, Metric::Sphere), (14, Metric::AzEl)] {
        let base = SesOptions {
            frequency: ses_core::Frequency::try_from(frequency).unwrap(),
            metric,
            ..SesOptions::default()
        };
        let half = SpmAttention { a_i: Some(base.a_i / 2.0), ..SpmAttention::default() };
        let options = SesOptions { spm: [("probe".to_string(), half)].into(), ..base };
        let mut band = ses(options.clone());
        let mut points = ses(options);
        let step = 63.434_948_822_922 / f64::from(frequency) / 8.0;
        let steps = (55.0 / step).ceil() as u32;
        let mut t = 0.0;
        for i in 0..97 {
            t += 10.0;
            let az = -180.0 + f64::from(i) * 3.71;
            band.post(EventInput::new("sound", "sound", az, None).with_age_limit(1.0), t).unwrap();
            let mut nodes: Vec<NodeId> = Vec::new();
            for s in 0..=steps {
                let node = band.dome().nearest_az_el(az, (-45.0 + f64::from(s) * step).min(10.0), metric).unwrap();
                if !nodes.contains(&node) {
                    nodes.push(node);
                }
            }
            for node in nodes {
                let n = band.dome().node(node).clone();
                let id =
                    points.post(EventInput::new("probe", "probe", n.az_deg, Some(n.el_deg)).with_age_limit(1.0), t);
                assert_eq!(points.event(id.unwrap()).unwrap().node, node);
            }
            let (expected, got) = (points.salience(), band.salience());
            let peak = expected.iter().copied().fold(0.0, f64::max);
            for (k, (e, g)) in expected.iter().zip(&got).enumerate() {
                assert!((e - g).abs() <= 1e-12 * peak, "N = {frequency} {metric:?} az {az}: node {k}: {g} vs {e}");
            }
        }
    }
}

#[test]
fn inhibition_of_return_moves_the_focus_on() {
    let options = SesOptions {
        inhibition: InhibitionOptions { on: true, dwell: 1.0, duration: 5.0, ..InhibitionOptions::default() },
        ..SesOptions::default()
    };
    let mut ses = ses(options);
    ses.post(EventInput::new("a", "ir", 0.0, Some(0.0)).with_age_limit(100.0), 1.0).unwrap();
    ses.post(EventInput::new("b", "ir", 90.0, Some(0.0)).with_age_limit(100.0).with_confidence(0.5), 1.0).unwrap();
    // Make b weaker: a is the focus first.
    ses.post(EventInput::new("a2", "ir", 0.0, Some(0.0)).with_age_limit(100.0), 1.0).unwrap();
    let first = ses.scan(1.0).unwrap().focus.unwrap();
    assert!(first.az_deg.abs() < 5.0);
    let mut moved = None;
    for i in 1..30 {
        let t = 1.0 + f64::from(i) * 0.1;
        let focus = ses.scan(t).unwrap().focus.unwrap();
        if (focus.az_deg - 90.0).abs() < 5.0 {
            moved = Some(t);
            break;
        }
    }
    let moved = moved.expect("inhibition of return moves the focus to the other source");
    assert!((2.0..2.3).contains(&moved), "after a dwell of 1 s: {moved}");
}

#[test]
fn expired_events_and_their_salience_are_purged() {
    let mut ses = ses(SesOptions::default());
    for i in 0..100 {
        let t = f64::from(i) * 0.5;
        ses.post(EventInput::new("ir", "ir", f64::from(i % 7) * 20.0, Some(0.0)).with_age_limit(5.0), t).unwrap();
        for e in ses.events() {
            assert!(e.age(t) < 1.0);
        }
    }
    assert_eq!(ses.live_count(), 10);
    ses.advance(1000.0).unwrap();
    assert_eq!(ses.live_count(), 0);
    assert!(ses.salience().iter().all(|&s| s == 0.0));
}

#[test]
fn purge_notices_wait_a_minute_to_be_taken() {
    // Five minutes at 100 events a second, each living 0.5 s.
    let run = |take_every: Option<u32>| {
        let mut ses = ses(SesOptions::default());
        let (mut taken, mut t) = (0_usize, 0.0);
        for i in 1..=30_000_u32 {
            t = f64::from(i) * 0.01;
            ses.post(EventInput::new("ir", "ir", f64::from(i % 360) - 180.0, Some(0.0)).with_age_limit(0.5), t)
                .unwrap();
            if take_every.is_some_and(|n| i % n == 0) {
                taken += ses.take_purged().len();
            }
        }
        ses.advance(t + 1.0).unwrap();
        taken += ses.take_purged().len();
        (taken, ses.purge_notices_dropped())
    };
    // Taken every 30 s: every purge is seen.
    assert_eq!(run(Some(3_000)), (30_000, 0));
    // Never taken until the end: only the last minute's notices are left, the rest counted.
    let (kept, dropped) = run(None);
    let last_minute = ses_core::PURGE_NOTICE_SECS * 100.0;
    assert!((kept as f64 - last_minute).abs() <= 200.0, "{kept} kept, about {last_minute} expected");
    assert_eq!(kept as u64 + dropped, 30_000);
}

#[test]
fn an_event_whose_age_limit_was_shortened_is_purged_once() {
    // The expiry schedule holds such an event at its old and its new expiry time; a clock
    // step past both hands it over twice, and its salience must come out once.
    for decay in [Decay::Linear, Decay::Exponential] {
        let mut ses = ses(SesOptions { decay, ..SesOptions::default() });
        let short = ses.post(EventInput::new("ir_motion", "ir", 0.0, Some(0.0)).with_age_limit(10.0), 1.0).unwrap();
        let stays = ses.post(EventInput::new("ir_motion", "ir", 1.0, Some(0.0)).with_age_limit(100.0), 1.0).unwrap();
        ses.set_age_limit(short, 5.0).unwrap();
        ses.advance(20.0).unwrap();
        assert_eq!(ses.take_purged(), vec![short], "{decay:?}");
        assert!(ses.event(stays).is_some());
        let (incremental, scratch) = (ses.salience(), ses_core::reference::salience(&ses));
        for (k, (a, b)) in incremental.iter().zip(&scratch).enumerate() {
            assert!(close(*a, *b, 1e-9) || (a - b).abs() < 1e-12, "{decay:?}: node {k}: {a} vs {b}");
        }
        assert!(
            {
                ses.advance(20.0).unwrap();
                ses.focus_node()
            }
            .is_some(),
            "{decay:?}: the remaining event is salient"
        );
    }
}

proptest::proptest! {
    /// The same-place radius only adds places that count as the same: posting one stream to
    /// an SES with the radius and to one without, every event's habituation count is at least
    /// the count without (each repeat by node is a repeat by radius; the reset rules compare
    /// the same last event), and a reset with the radius is a reset without it.
    #[test]
    fn a_same_place_radius_never_resets_what_the_node_rule_keeps(
        readings in proptest::collection::vec(
            (-20.0f64..20.0, proptest::option::of(-10.0f64..10.0), 0.0f64..1.5, proptest::bool::weighted(0.1)),
            1..60,
        ),
        radius in 0.0f64..30.0,
    ) {
        let with = |deg: Option<f64>| {
            let mut options = SesOptions::default();
            options.spm.insert("ir".into(), SpmAttention { same_place_deg: deg, ..SpmAttention::default() });
            ses(options)
        };
        let (mut node_only, mut near) = (with(None), with(Some(radius)));
        let mut t = 1.0;
        for (az, el, dt, named) in readings {
            t += dt;
            let mut input = EventInput::new("ir", "ir", az, el);
            if named {
                input = input.with_identifier("kim");
            }
            let a = node_only.post(input.clone(), t).unwrap();
            let b = near.post(input, t).unwrap();
            let (a, b) = (node_only.event(a).unwrap().habituation_count, near.event(b).unwrap().habituation_count);
            proptest::prop_assert!(b >= a, "at {t} s: {b} with the radius, {a} by node");
        }
    }
}
