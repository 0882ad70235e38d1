//! The qualitative outcome of each of the seed's experiments (spec section 9), asserted on a
//! fixed seed with reduced trial counts, and the whole report written into a temporary folder.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::sync::Arc;

use ses_core::Dome;
use ses_report::experiments::{attention, deniz, habituation, lang, robonaut, spatial, task_relevance, temporal};
use ses_report::{ReportOptions, Trials};

fn options(trials: Trials) -> ReportOptions {
    ReportOptions { trials, seed: 2004, jobs: 1 }
}

fn few() -> ReportOptions {
    options(Trials { spatial: 40, temporal: 30, task_relevance: 20, variants: 20 })
}

fn dome() -> Arc<Dome> {
    ses_report::dome(14).unwrap()
}

#[test]
fn every_experiment_scenario_parses() {
    for name in ses_report::scenario_names() {
        ses_report::load_scenario(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert!(ses_report::load_scenario("no-such.toml").is_err());
}

#[test]
fn spatial_hits_agree_with_the_seeds_and_stay_above_false_alarms() {
    let r = spatial::run(&few(), &dome()).unwrap();
    assert_eq!(r.trials_a + r.trials_b + r.incomplete, 80);
    assert!(
        r.trials_a >= 30 && r.trials_b >= 30,
        "most trials see all three modalities: {} {}",
        r.trials_a,
        r.trials_b
    );
    let e2 = &r.rows[1];
    for c in 0..3 {
        // Where our protocol is the seed's (group A as it selected it), our hit rate agrees
        // with the seed's 16 trials: the two 95% intervals overlap.
        let seed = spatial::SEED_HITS[1][c];
        let (lo, hi) = ses_report::stats::wilson((seed / 100.0 * 16.0).round() as usize, 16);
        let ours = &e2.hits_within_resolution[c];
        assert!(ours.hi >= lo && ours.lo <= hi, "{}: ours {} vs seed {seed}%", spatial::PAIRS[c], ours.percent());
        assert!(
            e2.hits[c].p > e2.false_alarms[c].p + 0.2,
            "{}: hits {} vs false alarms {}",
            spatial::PAIRS[c],
            e2.hits[c].percent(),
            e2.false_alarms[c].percent()
        );
        // More spread binds more: hits and false alarms grow from max_edges 1 to 3.
        assert!(r.rows[2].hits[c].p >= r.rows[0].hits[c].p, "{}", spatial::PAIRS[c]);
        assert!(r.rows[2].false_alarms[c].p >= r.rows[0].false_alarms[c].p, "{}", spatial::PAIRS[c]);
        // The baseline's ROC runs from (0, 0) towards (1, 1), monotonically.
        let curve = &r.roc[c];
        assert!(curve.windows(2).all(|w| w[1].1 >= w[0].1 - 1e-12 && w[1].2 >= w[0].2 - 1e-12));
        assert!(curve[0].1 < 0.01 && curve[0].2 < 0.01);
        assert!(curve.last().unwrap().2 > 0.99);
        // Our point is not below the baseline at its false-alarm rate by more than noise.
        assert!(e2.hits[c].p >= e2.baseline_hit_at_our_false_alarm[c] - 0.1, "{}", spatial::PAIRS[c]);
    }
    // The measured errors are of the seed's size (mean error magnitude 6.7 deg IR, 7.9 sound).
    assert!(
        (3.0..10.0).contains(&r.ir_error.0) && (3.0..11.0).contains(&r.sound_error.0),
        "{:?} {:?}",
        r.ir_error,
        r.sound_error
    );
}

#[test]
fn temporal_binding_mixes_persons_less_as_they_part_and_only_with_the_head_hand_over() {
    let r = temporal::run(&options(Trials { spatial: 40, temporal: 60, task_relevance: 20, variants: 20 }), &dome())
        .unwrap();
    let mixed: Vec<f64> = r.rows.iter().map(|row| row.mixed[0].p).collect();
    let success: Vec<f64> = r.rows.iter().map(|row| row.success[0].p).collect();
    // The seed's trend: the closer the persons, the more often the seed's binder mixes them
    // (seed: 50 / 25 / 0%), and the less often it binds A alone.
    assert!(mixed[0] > mixed[2] + 0.15, "mixed {mixed:?}");
    assert!(success[2] > success[0], "success {success:?}");
    assert_eq!(r.trend_holds(), mixed.windows(2).all(|w| w[1] <= w[0]) && success.windows(2).all(|w| w[1] >= w[0]));
    // The mixing comes from the face module's wait for the head: without it, none.
    assert!(r.acquire_secs > 0.0);
    assert!(r.on_target.iter().all(|row| row.mixed[0].k == 0 && row.mixed[1].k == 0), "{:?}", r.on_target);
    // Against ground truth on the head-on-target trials our binder binds the whole focused
    // person at least as often as the seed's at 5 and 10 deg, where both persons reach the
    // focus (its latency gate cannot know a 2-s wait for the head, so not on the main trials).
    for row in &r.on_target[..2] {
        let [seed, ours] = row.focused_person_whole;
        assert!(ours.p >= seed.p, "{} deg: ours {} vs seed's {}", row.separation_deg, ours.percent(), seed.percent());
    }
}

#[test]
fn the_task_relevance_boundary_grows_with_the_number_of_other_events() {
    let r = task_relevance::run(&few(), &dome()).unwrap();
    let median: Vec<f64> = r.rows.iter().map(|row| row.median).collect();
    assert!(r.rows.iter().all(|row| row.incomplete == 0 && !row.boundaries.is_empty()));
    // One task-relevant event against one, two, three others.
    assert!(median[0] < median[1] && median[1] < median[2], "{median:?}");
    // Two against two, then three.
    assert!(median[3] < median[4], "{median:?}");
    // Three others need a real weight, but nothing absurd.
    assert!((0.5..5.0).contains(&median[2]), "{median:?}");
    // The multiplicative reading shows the same trend, about one above the additive one.
    let times: Vec<f64> = r.rows.iter().map(|row| row.median_multiplicative).collect();
    assert!(times[0] < times[1] && times[1] < times[2] && times[3] < times[4], "{times:?}");
    for (add, mul) in median.iter().zip(&times) {
        assert!((mul - (add + 1.0)).abs() < 0.5, "additive {add} vs multiplicative {mul}");
    }
    // On the normalised band every row has a boundary, and row 1 (one IR event against one
    // visual) still needs almost no weight: a task-relevant event peaking at 1 beats a lone
    // other event as soon as a_TR > 0.
    let band: Vec<f64> = r.rows.iter().map(|row| row.median_normalised_band).collect();
    assert!(band.iter().all(|b| b.is_finite() && *b >= 0.0), "{band:?}");
    assert!((band[0] - median[0]).abs() < 0.1, "row 1 has an IR target: {band:?} vs {median:?}");
}

#[test]
fn a_habitual_events_salience_falls_with_time_and_faster_with_a_larger_rate() {
    let r = habituation::run(&few(), &dome()).unwrap();
    let rated: Vec<&habituation::Series> = r.rated().collect();
    assert_eq!(rated.len(), habituation::RATES.len());
    assert!(
        r.trend_holds(),
        "{:?}",
        r.series.iter().map(|s| (s.b_h, s.late_h, s.habituated_after)).collect::<Vec<_>>()
    );
    for s in &rated {
        // The first event is fresh; a second later the newest is below it.
        assert_eq!(s.newest[0].1, 1.0, "{:?}", s.b_h);
        assert!(s.at(1.0) < 0.7, "b_H {:?}: {}", s.b_h, s.at(1.0));
    }
    for w in rated.windows(2) {
        assert!(w[1].mean_h < w[0].mean_h, "b_H {:?} vs {:?}", w[1].b_h, w[0].b_h);
        assert!(w[1].at(0.5) < w[0].at(0.5), "b_H {:?} vs {:?}", w[1].b_h, w[0].b_h);
    }
    // The seed: above b_H = 1 the event is gone by the next pass; at 0.25 it is not.
    let after = |b: f64| rated.iter().find(|s| s.b_h == Some(b)).and_then(|s| s.habituated_after);
    // Samples come every 0.1 s, give or take the latency's jitter: two repeats, then one.
    assert!(after(2.0).is_some_and(|t| t <= 0.25), "{:?}", after(2.0));
    assert!(after(4.0).is_some_and(|t| t <= 0.15), "{:?}", after(4.0));
    assert!(after(0.25).is_none_or(|t| t > 0.5), "{:?}", after(0.25));
    let off = r.series.iter().find(|s| s.b_h.is_none()).unwrap();
    assert!(off.newest.iter().all(|p| p.1 == 1.0), "with habituation off every event is fresh");
    // The hand is read at one node most of the time: resets are a minority of the events.
    assert!(2 * rated[0].resets < rated[0].events, "{} of {}", rated[0].resets, rated[0].events);
    // The resolution rule only adds places that count as the same: an event it resets, the
    // node rule resets too. Here the hand's reading crosses node boundaries, so the node rule
    // resets more, and its curve climbs back above the resolution rule's.
    let one = rated.iter().find(|s| s.b_h == Some(1.0)).unwrap();
    let node = &r.node_only;
    assert_eq!(node.events, one.events, "the same events, counted two ways");
    assert!(one.resets < node.resets, "{} vs {} by node alone", one.resets, node.resets);
    assert!(node.late_h > one.late_h, "{} vs {}", node.late_h, one.late_h);
}

#[test]
fn attention_follows_the_newest_source_the_person_the_tasks_and_the_grasp() {
    let r = attention::run(&few(), &dome()).unwrap();
    let seq = r.network.sequence();
    let expected: Vec<String> = attention::EXPECTED.iter().map(|s| (*s).to_owned()).collect();
    // Everything of the seed's sequence but the rattle's brief capture, which the file's run
    // does not show; the report must then say "not reproduced", not count it a match.
    assert_eq!(seq, expected);
    assert!(!r.reproduced());
    assert_eq!(r.reproduced(), seq.iter().map(String::as_str).eq(attention::EXPECTED_SEED));
    let (person, rattle) = r.ceiling_person_rattle;
    assert!(rattle < person, "with everything on one node the rattle ({rattle}) cannot beat B ({person})");
    assert!(!seq.iter().any(|s| s == "door"), "the door never takes the focus");
    // On the plain band (the seed's design when it began this experiment) the rattle's IR and
    // sound take the focus from person B; normalised, the band gives the horizon's sequence.
    let [band, normalised] = &r.sequence_band;
    assert!(band.windows(2).any(|w| w[0] == "person B" && w[1] == "rattle"), "{band:?}");
    assert_eq!(normalised, &expected);
    let db = r.database.sequence();
    assert_eq!(db, attention::EXPECTED_DATABASE.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>());
    // The database search never attends to the grasp; the network does.
    assert_eq!(r.network.points.last().and_then(|p| p.1.as_deref()), Some("grasp"));
    assert_eq!(r.database.points.last().and_then(|p| p.1.as_deref()), Some("red block"));
    assert!(r.binding.precision > 0.99, "{:?}", r.binding);
    assert!(r.variants_expected.p > 0.5, "{}", r.variants_expected.percent());
}

#[test]
fn lang_focus_is_on_the_speaker_in_every_interval_with_face_and_sound_bound() {
    let r = lang::run(&few(), &dome()).unwrap();
    assert!(r.intervals.as_expected(), "{:?}", r.intervals);
    assert!(r.intervals.to_focus_secs.iter().all(|t| t.is_some_and(|t| t < 3.0)), "{:?}", r.intervals);
    assert!(r.variants_exact.as_expected.p > 0.9, "{}", r.variants_exact.as_expected.percent());
    // The seed's own complaint: a binder gated by latency cannot bind a face seen long before
    // the sound.
    assert!(r.intervals_gated.face_and_sound_bound.iter().all(|b| !b));
    // With the sound module's real error and max_edges 1, the sound often misses the face.
    assert!(r.variants_sound_error.mean_dwell < r.variants_exact.mean_dwell);
}

#[test]
fn deniz_a_sound_near_the_person_moves_the_focus_from_the_object_to_the_person() {
    let o = options(Trials { spatial: 1, temporal: 1, task_relevance: 1, variants: 40 });
    let r = deniz::run(&o, &dome()).unwrap();
    // The file's run is the seed's sequence: focus on the object, then on the person's face.
    assert_eq!(r.outcome.before.as_deref(), Some("coat rack"));
    assert!(r.outcome.to_person_secs.is_some_and(|t| t < 2.0), "{:?}", r.outcome.to_person_secs);
    // Over all placements, not a chosen subset: the condition holds and the sound moves the
    // focus in most of them.
    assert!(r.variants_object_before.p > 0.6, "condition held in {}", r.variants_object_before.percent());
    assert!(r.variants_moved_overall.p > 0.5, "moved in {} of all", r.variants_moved_overall.percent());
    assert_eq!(r.variants_moved_overall.n, 40);
    assert!(r.variants_object_ever.k >= r.variants_object_before.k, "the condition implies the object had the focus");
    // A sound read near the face moves the focus at least as often as one read further off.
    assert!(
        r.variants_moved_when_near.p >= r.variants_moved_when_far.p,
        "near {} vs far {}",
        r.variants_moved_when_near.percent(),
        r.variants_moved_when_far.percent()
    );
    assert!(r.reproduced());
    assert_eq!(r.node_only_object_before.n, 40, "the same placements by the node rule alone");
}

#[test]
fn robonaut_binds_the_wrench_and_the_drill_needs_a_task_weight_near_the_seeds() {
    let r = robonaut::run(&few(), &dome()).unwrap();
    assert!(r.checks[0].all(), "{:?}", r.checks[0]);
    assert!(r.variants_checks[0].p > 0.95);
    let b = r.boundary.value();
    assert!(matches!(r.boundary, ses_report::stats::Boundary::At(_)), "{:?}", r.boundary);
    assert!((0.8..2.5).contains(&b), "boundary {b} (seed 1.4)");
    assert!((0.8..2.5).contains(&r.mean), "variants' mean boundary {} (seed 1.4)", r.mean);
    // Multiplying the drill's incidence needs more than adding to it: it must carry the
    // wrench's whole area alone.
    assert!(r.boundary_multiplicative.value() > b && r.mean_multiplicative > r.mean);
}

#[test]
fn the_same_seed_gives_the_same_numbers() {
    let o = options(Trials { spatial: 4, temporal: 2, task_relevance: 2, variants: 2 });
    let d = dome();
    let a = spatial::run(&o, &d).unwrap();
    let b = spatial::run(&ReportOptions { jobs: 2, ..o.clone() }, &d).unwrap();
    assert_eq!(a, b, "thread count must not change the result");
    let other = spatial::run(&ReportOptions { seed: 7, ..o }, &d).unwrap();
    assert_ne!(a.trials, other.trials, "another seed gives other trials");
}

#[test]
fn the_whole_report_is_written_with_its_tables_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let report = ses_report::run(&ReportOptions { jobs: 0, ..ReportOptions::reduced(3) }).unwrap();
    ses_report::write(&report, &out).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for heading in ["## 1. Spatial binding", "## 2. Temporal binding", "## 3. Task relevance", "## 4. Habituation"] {
        assert!(md.contains(heading), "{heading}");
    }
    for heading in ["## 5. Attention network", "## 6. Against Lang", "## 7. Against Deniz", "## 8. Robonaut"] {
        assert!(md.contains(heading), "{heading}");
    }
    // Tables are filled: the seed's numbers beside ours, no empty cells.
    assert!(md.contains("| 2 | ") && md.contains("93.75%") && md.contains("| 5° | 50% |"));
    assert!(!md.contains("|  |") && !md.contains("NaN"), "an empty or NaN cell");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["spatial"]["rows"].as_array().unwrap().len(), 3);
    assert_eq!(json["task_relevance"]["rows"].as_array().unwrap().len(), 5);
    for png in ses_report::experiments::PLOTS {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert!(bytes.len() > 5000 && bytes.starts_with(b"\x89PNG"), "{png}");
        assert!(md.contains(png), "report.md shows {png}");
    }
}

#[test]
fn the_summary_has_a_verdict_per_experiment_that_follows_the_figures() {
    let o = options(Trials { spatial: 8, temporal: 4, task_relevance: 2, variants: 4 });
    let mut r = ses_report::experiments::run_all(&o, &mut |_, _, _| {}).unwrap();
    assert_eq!(r.verdicts.len(), ses_report::experiments::EXPERIMENTS);
    let status = |r: &ses_report::experiments::Report, i: usize| r.verdicts[i].status;
    use ses_report::experiments::verdict::{self, Status};
    assert_eq!(status(&r, 4) == Status::Reproduced, r.attention.reproduced());
    assert_eq!(status(&r, 3) == Status::Reproduced, r.habituation.trend_holds());
    assert_eq!(status(&r, 1) == Status::NotReproduced, !r.temporal.trend_holds());
    // The verdict moves with the numbers: break habituation's trend and the summary says so.
    for s in &mut r.habituation.series {
        for p in &mut s.newest {
            p.1 = 1.0;
        }
    }
    assert_eq!(verdict::all(&r)[3].status, Status::NotReproduced);
    // And the rendered report carries the summary table.
    let dir = tempfile::tempdir().unwrap();
    ses_report::write(&r, dir.path()).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("## Summary") && md.contains("**not reproduced**"), "{}", &md[..md.len().min(2000)]);
}
