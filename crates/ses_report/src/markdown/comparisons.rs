//! `report.md`'s comparisons with other systems and robots: Lang et al., Deniz et al., Robonaut.

use std::fmt::Write;

use super::{boundary, opt_secs, pct};
use crate::experiments::{lang, robonaut};
use crate::stats::Boundary;

pub(super) fn lang_section(out: &mut String, l: &lang::LangResult) {
    out.push_str(
        "## 6. Against Lang et al. (Fig. 15)\n\n\
         Four people at az 45, 0, -30, -60, each speaking 10 s in turn (sound located twice a second), faces seen \
         first; max_edges 1; the seed's binder with T_B = 180 min (replayed, as the seed replayed).\n\n\
         | interval | speaker | focus on the speaker | reached after | face and sound bound (seed's binder) | (our binder) |\n\
         |---|---|---|---|---|---|\n",
    );
    for (k, &(who, az, from, to)) in lang::INTERVALS.iter().enumerate() {
        let _ = writeln!(
            out,
            "| {from:.0}-{to:.0} s | {who} ({az:.0}°) | {:.0}% | {} | {} | {} |",
            100.0 * l.intervals.dwell[k],
            opt_secs(l.intervals.to_focus_secs[k]),
            if l.intervals.face_and_sound_bound[k] { "yes" } else { "no" },
            if l.intervals_gated.face_and_sound_bound[k] { "yes" } else { "no" },
        );
    }
    let e = &l.variants_exact;
    let s = &l.variants_sound_error;
    let _ = write!(
        out,
        "\nSeed: the focus was on the speaker in every interval, and face and sound were bound. Ours, on the \
         file: {file}. Over {n} variants with jittered \
         timing: {e_ok} as expected, mean share of interval time on the speaker {e_d:.0}%, face and sound bound \
         in {e_b} of intervals. With every sound drawn from the sound module's error model (15 deg, ISAC's error), \
         which the seed's replay did not have: {s_ok} as expected, {s_d:.0}% of the time on the speaker, reached \
         after {s_t:.1} s on average, face and sound bound in {s_b} of intervals (with max_edges 1, about 4.5 deg, \
         a sound read 15 deg off does not reach the face).\n\n\
         {gated}\n\n\
         ![Lang](lang.png)\n\n",
        file = {
            let on = l.intervals.dwell.iter().all(|&d| d > 0.5);
            let bound = l.intervals.face_and_sound_bound.iter().all(|&b| b);
            let slowest = l.intervals.to_focus_secs.iter().map(|t| t.unwrap_or(f64::INFINITY)).fold(0.0, f64::max);
            match (on, bound) {
                (true, true) => format!(
                    "the same (the focus reaches each new speaker within {})",
                    if slowest.is_finite() { format!("{slowest:.1} s") } else { "the interval".to_owned() }
                ),
                (true, false) => {
                    "the focus is on each speaker, but face and sound are not bound in every interval".into()
                }
                (false, _) => "the focus is not on the speaker for most of at least one interval".into(),
            }
        },
        gated = if l.intervals_gated.face_and_sound_bound.iter().any(|&b| b) {
            format!(
                "Our binder binds face and sound in {} of 4 intervals.",
                l.intervals_gated.face_and_sound_bound.iter().filter(|&&b| b).count()
            )
        } else {
            "Our binder binds face and sound in no interval: they are detected many seconds apart, which is the \
             seed's own complaint about temporal binding (\"cannot bind two events as co-occurring that were \
             detected far apart temporally\"); the seed's binder binds them only because T_B is 180 min."
                .to_owned()
        },
        n = e.as_expected.n,
        e_ok = pct(&e.as_expected),
        e_d = 100.0 * e.mean_dwell,
        e_b = pct(&e.bound_intervals),
        s_ok = pct(&s.as_expected),
        s_d = 100.0 * s.mean_dwell,
        s_t = s.mean_to_focus_secs,
        s_b = pct(&s.bound_intervals),
    );
}

pub(super) fn deniz_section(out: &mut String, d: &crate::experiments::deniz::DenizResult) {
    let file = &d.outcome;
    let file_holds = file.moved_by_sound();
    let verdict = d.reproduced();
    let _ = write!(
        out,
        "## 7. Against Deniz et al. (Fig. 16)\n\n\
         A person and an object (a coat rack), both seen by the simulated ISAC (face detection, then colour \
         segmentation, taking turns with the cameras), then the person speaks. Seed: with the focus on the object, \
         the sound moves the focus to the person, the visual event closest to it.\n\n\
         - The file's run: before the sound the focus was on the {before}; {file_line}.\n\
         - {n} random placements (20-35 deg apart): the sound moved the focus from the object to the person's face \
         in {overall} of all of them. The condition (focus on the object before the sound) held in {ob}; of those, \
         the sound moved the focus to the person's face in {mv} (to the person's sound or face: {mva}), after \
         {t:.2} s on average where it did; with the sound read within {nd} deg (two edges) of the face {near}, \
         further {far}. The focus was on the object at some time before the sound in {ever}: {ever_note}. \
         The modules count a reading within one quantisation step of the one that began their habituation streak \
         as the same place (`same_place_deg`, beyond the spec's same node: 15 deg for the sound, 0.45 deg for the \
         cameras, whose 0.3-deg steps in azimuth and elevation at once are 0.42 deg apart); by the same-node rule alone the same \
         placements met the condition in {node_ob} and the sound moved the focus to the face in {node_overall} \
         of all of them.\n\n\
         **{verdict}**",
        before = file.before.as_deref().unwrap_or("nothing"),
        file_line = match file.to_person_secs {
            Some(t) => format!("it reached the person's face {t:.1} s after the sound's detection"),
            None => "it never reached the person's face".to_owned(),
        },
        n = d.variants_object_before.n,
        overall = pct(&d.variants_moved_overall),
        ever = pct(&d.variants_object_ever),
        ever_note = if d.variants_object_ever.k == d.variants_object_before.k {
            "where the condition fails, the object never took the focus, so no timing of the sound would meet it"
        } else {
            "in some placements the focus left the object before the sound; an earlier sound would meet the condition there"
        },
        ob = pct(&d.variants_object_before),
        node_ob = pct(&d.node_only_object_before),
        node_overall = pct(&d.node_only_moved_overall),
        mv = pct(&d.variants_moved_by_sound),
        mva = pct(&d.variants_moved_by_sound_any),
        t = d.mean_to_person_secs,
        near = pct(&d.variants_moved_when_near),
        far = pct(&d.variants_moved_when_far),
        nd = crate::experiments::deniz::NEAR_DEG,
        verdict = if verdict { "Reproduced." } else { "Not reproduced." },
    );
    let _ = write!(
        out,
        " {} {}",
        if verdict {
            "The file's run shows the seed's sequence, and in most placements where the condition held the sound \
             moved the focus to the person."
                .to_owned()
        } else {
            let mut why = Vec::new();
            if !file_holds {
                why.push("the file's run does not show the seed's sequence");
            }
            if d.variants_moved_by_sound.p <= 0.5 {
                why.push("the sound moved the focus in half or fewer of the placements where the condition held");
            }
            if d.variants_moved_when_near.n > 0
                && d.variants_moved_when_far.n > 0
                && d.variants_moved_when_near.p < d.variants_moved_when_far.p
            {
                why.push("a sound read near the face moved it less often than one read further away");
            }
            if why.is_empty() {
                why.push("the rule in DenizResult::reproduced does not hold");
            }
            let mut text = why.join("; ");
            if let Some(first) = text.get_mut(0..1) {
                first.make_ascii_uppercase();
            }
            format!("{text}.")
        },
        if d.variants_moved_when_near.n == 0 || d.variants_moved_when_far.n == 0 {
            "Too few placements read the sound near or far from the face to compare the two."
        } else if d.variants_moved_when_near.p >= d.variants_moved_when_far.p {
            "A sound read near the face moves it more often than one read further away, as it should: the sound's \
             incidence must reach the face's node."
        } else {
            "A sound read near the face moves it less often than one read further away, which binding by \
             neighbourhood does not explain."
        },
    );
    let before_person: Vec<&crate::experiments::deniz::Outcome> =
        d.variants.iter().filter(|o| !o.object_before()).collect();
    let others: Vec<&crate::experiments::deniz::Outcome> = d.variants.iter().filter(|o| o.object_before()).collect();
    let share = |v: &[&crate::experiments::deniz::Outcome], f: &dyn Fn(&crate::experiments::deniz::Outcome) -> f64| {
        100.0 * v.iter().map(|o| f(o)).sum::<f64>() / v.len().max(1) as f64
    };
    if !before_person.is_empty() {
        let _ = write!(
            out,
            " Where the focus was still on the person when the sound started ({} placements), {:.0}% of the \
             person's face events had come in fresh (H = 1: a new streak, because the reading left its place or the \
             module's turn with the cameras came after a pause longer than the habituation window), against {:.0}% where the condition held: an unhabituated face keeps its \
             area ahead of the newer object.",
            before_person.len(),
            share(&before_person, &|o| o.face_fresh_share),
            share(&others, &|o| o.face_fresh_share),
        );
    }
    let _ = write!(
        out,
        " Where at most a quarter of the object's events came in fresh, the sound moved the focus to the face in \
         {hab}; on average {fresh:.0}% of the object's colour events came in fresh.\n\n\
         ![Deniz](deniz.png)\n\n",
        hab = pct(&d.variants_moved_when_habituated),
        fresh = 100.0 * d.mean_object_fresh_share,
    );
}

pub(super) fn robonaut_section(out: &mut String, r: &robonaut::RobonautResult) {
    let yes = |b: bool| if b { "yes" } else { "no" };
    let values: Vec<f64> = r.variant_boundaries.iter().map(Boundary::value).collect();
    let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let _ = write!(
        out,
        "## 8. Robonaut\n\n\
         Replayed events, as the seed replayed its recorded data through RoboImitate: object recognition of a \
         wrench, the expected force on the arm, the hand opening; then the same with a drill inserted more than \
         15 deg away. Habituation off, as in the seed.\n\n\
         | check | seed | ours, seed's binder (T_B 10 s) | ours, our binder |\n|---|---|---|---|\n\
         | focus on the wrench throughout | yes | {f0} | {f1} |\n\
         | visual bound with force | yes | {v0} | {v1} |\n\
         | visual bound with hand | yes | {h0} | {h1} |\n\
         | all three, over {n} variants | | {c0} | {c1} |\n\n\
         Boundary a_TR at which the drill becomes the focus (within {w} s of its report): seed {seed}; ours, \
         additive (the spec's reading), {b} on the file, {m:.2} ± {s:.2} over the variants (range {lo:.2}-{hi:.2}), \
         Δ {d:+.2}; multiplicative (incidence times a_TR), {bm} on the file, {mm:.2} ± {sm:.2} over the variants, \
         Δ {dm:+.2}. {closer}\n\n\
         **Why.** Additive: the drill's single event, weighted by 1 + a_TR, must outweigh the wrench's area, which \
         holds the wrench's report, the force and the opening (three events, slightly decayed and spread over \
         nearby nodes): that takes about {m:.1}. Multiplicative: the drill's event alone must carry the whole \
         area's incidence, about {mm:.1}. The seed's 1.4 lies {side}; its replay's timing is not given. Our binder does not bind the wrench's report with the force: \
         they are seconds apart, beyond its latency gate, while the seed's binder with T_B 10 s binds them. (The \
         wrench is reported once: a tracker's report of a still object stands; repeated reports with habituation \
         off would pile up salience and raise the boundary without limit.)\n\n\
         ![Robonaut](robonaut.png)\n\n",
        f0 = yes(r.checks[0].focus_on_wrench),
        f1 = yes(r.checks[1].focus_on_wrench),
        v0 = yes(r.checks[0].visual_with_force),
        v1 = yes(r.checks[1].visual_with_force),
        h0 = yes(r.checks[0].visual_with_hand),
        h1 = yes(r.checks[1].visual_with_hand),
        n = r.variants_checks[0].n,
        c0 = pct(&r.variants_checks[0]),
        c1 = pct(&r.variants_checks[1]),
        w = robonaut::WINDOW_SECS,
        seed = robonaut::SEED_A_TR,
        b = boundary(&r.boundary),
        m = r.mean,
        s = r.sd,
        d = r.mean - robonaut::SEED_A_TR,
        bm = boundary(&r.boundary_multiplicative),
        mm = r.mean_multiplicative,
        sm = r.sd_multiplicative,
        dm = r.mean_multiplicative - robonaut::SEED_A_TR,
        closer = if (r.mean_multiplicative - robonaut::SEED_A_TR).abs() < (r.mean - robonaut::SEED_A_TR).abs() {
            "The multiplicative reading is the closer here."
        } else {
            "The additive reading is the closer here."
        },
        side = match (robonaut::SEED_A_TR < r.mean, robonaut::SEED_A_TR < r.mean_multiplicative) {
            (true, true) =>
                "below both readings: the wrench's area held less than ours, for instance if its force \
                             and hand events had decayed more or been registered further from the wrench",
            (false, false) => "above both readings: the wrench's area held more than ours",
            _ => "between the two readings",
        },
    );
}
