//! `report.md`'s binding sections: Table 5 (spatial) and Table 6 (temporal).

use std::fmt::Write;

use super::{diff_pp, pct};
use crate::experiments::{spatial, temporal};
use crate::stats::Rate;

/// Which of Table 5's rates a table shows.
#[derive(Clone, Copy, PartialEq)]
enum Cells {
    /// Group A hits, only the trials within the modules' resolution (the seed's selection).
    HitsWithin,
    /// Group A hits, every trial.
    Hits,
    /// Group B false alarms.
    FalseAlarms,
}

fn spatial_table(out: &mut String, rows: &[spatial::Row], cells: Cells) {
    out.push_str("| max_edges |");
    for p in spatial::PAIRS {
        let _ = write!(out, " {p}: ours | seed | Δ |");
    }
    out.push_str("\n|---|");
    out.push_str(&"---|---|---|".repeat(3));
    out.push('\n');
    for (m, row) in rows.iter().enumerate() {
        let _ = write!(out, "| {} |", row.max_edges);
        for c in 0..3 {
            let (ours, seed) = match cells {
                Cells::HitsWithin => (&row.hits_within_resolution[c], spatial::SEED_HITS[m][c]),
                Cells::Hits => (&row.hits[c], spatial::SEED_HITS[m][c]),
                Cells::FalseAlarms => (&row.false_alarms[c], spatial::SEED_FALSE_ALARMS[m][c]),
            };
            let _ = write!(out, " {} | {seed}% | {} |", pct(ours), diff_pp(ours, seed));
        }
        out.push('\n');
    }
    out.push('\n');
}

pub(super) fn spatial_section(out: &mut String, s: &spatial::SpatialResult) {
    let _ = write!(
        out,
        "## 1. Spatial binding (Table 5, Fig. 10-12)\n\n\
         Group A: one rattle makes an IR, a sound and an orange colour event ({a} trials); group B: three \
         presentations 15-30 deg apart pairwise (spread in elevation too: three points that far apart cannot lie \
         on one azimuth line), one event each \
         ({b} trials; {inc} trials dropped because a module saw nothing). Each trial's first event per modality \
         is registered in a fresh SES (a_I = 200) with max_edges 1, 2 and 3; every event reaching the winning \
         node is bound. The seed had 16 trials per group.\n\n\
         Our azimuth errors against the visual event (group A): IR {ir_m:.2} ± {ir_s:.2} deg, sound {so_m:.2} \
         ± {so_s:.2} deg; the seed measured {sir_m} ± {sir_s} and {sso_m} ± {sso_s}.\n\n\
         **Hits (group A), as the seed selected them**: the seed kept for group A only trials whose IR and sound \
         events lay within their 15 deg resolution (8 of its 57, plus 8 it corrected by 15 deg); ours are the \
         {within_n} such trials of {a}. One-dimensional events on the horizon:\n\n",
        a = s.trials_a,
        b = s.trials_b,
        inc = s.incomplete,
        ir_m = s.ir_error.0,
        ir_s = s.ir_error.1,
        so_m = s.sound_error.0,
        so_s = s.sound_error.1,
        sir_m = spatial::SEED_IR_ERROR.0,
        sir_s = spatial::SEED_IR_ERROR.1,
        sso_m = spatial::SEED_SOUND_ERROR.0,
        sso_s = spatial::SEED_SOUND_ERROR.1,
        within_n = s.rows.first().map_or(0, |r| r.hits_within_resolution[0].n),
    );
    spatial_table(out, &s.rows, Cells::HitsWithin);
    out.push_str("**False alarms (group B):**\n\n");
    spatial_table(out, &s.rows, Cells::FalseAlarms);
    out.push_str("**Hits over every group A trial** (no selection):\n\n");
    spatial_table(out, &s.rows, Cells::Hits);
    let e2 = s.rows.get(1);
    // How many of our 18 cells lie inside the seed's own 95% interval (k of 16).
    let mut inside = 0;
    for (m, row) in s.rows.iter().enumerate() {
        for c in 0..3 {
            for (ours, seed) in [
                (&row.hits_within_resolution[c], spatial::SEED_HITS[m][c]),
                (&row.false_alarms[c], spatial::SEED_FALSE_ALARMS[m][c]),
            ] {
                let (lo, hi) = crate::stats::wilson((seed / 100.0 * 16.0).round() as usize, 16);
                if lo <= ours.p && ours.p <= hi {
                    inside += 1;
                }
            }
        }
    }
    let rising = (0..3).all(|c| s.rows.windows(2).all(|w| w[1].false_alarms[c].p >= w[0].false_alarms[c].p));
    let _ = write!(
        out,
        "\n**Why the numbers differ.** The seed's rates rest on 16 trials per group, so each of its cells has \
         a 95% interval some 40 points wide (15 of 16 is 72-99%); {inside} of our 18 cells lie inside the \
         seed's own interval for that cell (hits as the seed selected them). At max_edges 2, the default, IR + \
         vision is bound in {h2} of group A and falsely in {f2} of group B. {three} \
         The seed's anomaly (fewer false alarms at max_edges 3 than at 2) {anomaly}.\n\n\
         **With the seed's first design for one-dimensional events** (`one_d = \"band\"`: incidence spread from \
         every node along el -45..10 with a_I halved), and that band normalised to peak 1, on the same events:\n\n",
        h2 = e2.map_or_else(String::new, |r| pct(&r.hits_within_resolution[0])),
        f2 = e2.map_or_else(String::new, |r| pct(&r.false_alarms[0])),
        three = match e2 {
            Some(r) if r.false_alarms[2].hi < spatial::SEED_FALSE_ALARMS[1][2] / 100.0 => format!(
                "Our false alarms for all three events together ({}) are below the seed's {}%: binding all three needs \
                 both the IR and the sound reading to reach the node the colour event's incidence wins, and each \
                 presentation is 15-30 deg from the colour one on the sphere (less in azimuth, which is all the IR \
                 and sound modules report).",
                pct(&r.false_alarms[2]),
                spatial::SEED_FALSE_ALARMS[1][2]
            ),
            Some(r) => format!(
                "Our false alarms for all three events together are {} (the seed's {}%).",
                pct(&r.false_alarms[2]),
                spatial::SEED_FALSE_ALARMS[1][2]
            ),
            None => String::new(),
        },
        anomaly = if rising {
            "does not appear: with many trials the false-alarm rate grows with the spread, as it must"
        } else {
            "appears in our numbers too, in at least one column"
        },
    );
    out.push_str(
        "| one_d | max_edges | hits (as selected): IR + vision | sound + vision | all three | false alarms: IR + vision | sound + vision | all three |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for (name, rows) in [("band", &s.rows_band), ("normalised band", &s.rows_normalised_band)] {
        for row in rows {
            let _ = writeln!(
                out,
                "| {name} | {} | {} | {} | {} | {} | {} | {} |",
                row.max_edges,
                pct(&row.hits_within_resolution[0]),
                pct(&row.hits_within_resolution[1]),
                pct(&row.hits_within_resolution[2]),
                pct(&row.false_alarms[0]),
                pct(&row.false_alarms[1]),
                pct(&row.false_alarms[2]),
            );
        }
    }
    let at2 = |rows: &[spatial::Row]| rows.get(1).map_or(f64::NAN, |r| r.hits_within_resolution[0].p);
    let (band2, normalised2, horizon2) = (at2(&s.rows_band), at2(&s.rows_normalised_band), at2(&s.rows));
    let _ = write!(
        out,
        "\nThe seed ran Table 5 with the band (spec 5). The plain band binds {} than the horizon (IR + vision at \
         max_edges 2: {:.1}% against {:.1}%){} Normalised to peak 1 (`one_d = \"normalised_band\"`: no node gets \
         more from an azimuth-only event than a seen event gives its own), the band binds IR + vision in {:.1}%, \
         {}. Our main table uses the horizon, which the seed switched to during its attention experiment.\n\n",
        if band2 < horizon2 { "less" } else { "no less" },
        100.0 * band2,
        100.0 * horizon2,
        if band2 < horizon2 {
            ": `ses_core` sums the kernels of all band nodes at each node, so a single one-dimensional event peaks \
             at several times a point event's 1 somewhere along the band (where the dome's nodes pack most band \
             nodes), and the winner is decided by the band's shape, not by the visual event."
        } else {
            "."
        },
        100.0 * normalised2,
        if (normalised2 - horizon2).abs() < 0.05 {
            "close to the horizon"
        } else if normalised2 > horizon2 {
            "more than the horizon"
        } else if normalised2 > band2 {
            "between the plain band and the horizon"
        } else {
            "no more than the plain band"
        },
    );
    let _ = write!(
        out,
        "**The probabilistic baseline** (eq 5.1-5.2): for each trial, the probability that the IR (sound) event \
         actually lay within e of the visual one, given its detected offset, with the error modelled as normal \
         with the mean and sd of the error magnitude measured on our group A (as the seed took its from its data) \
         and either sign equally likely; the product for all three (eq 5.2). Averaged over group A it gives the \
         hit probability, over group B the false-alarm probability; e runs over 0..62 deg. Areas under the curves: \
         {a0:.3}, {a1:.3}, {a2:.3}. At our false-alarm rate the baseline's hit rate would be:\n\n\
         | max_edges | IR + vision: ours / baseline | sound + vision | all three |\n|---|---|---|---|\n",
        a0 = s.roc_auc[0],
        a1 = s.roc_auc[1],
        a2 = s.roc_auc[2],
    );
    for row in &s.rows {
        let _ = writeln!(
            out,
            "| {} | {:.1}% / {:.1}% | {:.1}% / {:.1}% | {:.1}% / {:.1}% |",
            row.max_edges,
            100.0 * row.hits[0].p,
            100.0 * row.baseline_hit_at_our_false_alarm[0],
            100.0 * row.hits[1].p,
            100.0 * row.baseline_hit_at_our_false_alarm[1],
            100.0 * row.hits[2].p,
            100.0 * row.baseline_hit_at_our_false_alarm[2],
        );
    }
    let above = s
        .rows
        .iter()
        .map(|row| (0..3).filter(|&c| row.hits[c].p >= row.baseline_hit_at_our_false_alarm[c] - 1e-9).count())
        .sum::<usize>();
    let _ = write!(
        out,
        "\n{above} of our 9 points lie on or above the baseline's curve (the seed found its points \"almost \
         exactly on the ROC curve\", one below it): binding by the dome's neighbourhood does at least as well as \
         thresholding the error model at the same false-alarm rate, and needs no error model at run time.\n\n\
         ![ROC](spatial_roc.png)\n\n",
    );
}

pub(super) fn temporal_section(out: &mut String, t: &temporal::TemporalResult) {
    let n = t.rows.first().map_or(0, |r| r.success[0].n);
    let _ = write!(
        out,
        "## 2. Temporal binding (Table 6)\n\n\
         Persons A and B, each moving, speaking and seen (IR, sound, face), {n} trials per separation; B appears \
         first, A 1-4 s later (uniform); T_B is drawn between 0.5 and 0.9 of the gap, below it as in the seed. \
         Each person's first event per modality is replayed through the whole SES (max_edges 2) with the seed's \
         temporal binder (`dissertation`) and with ours (`gated`: latency-corrected detection times split where \
         consecutive ones differ by more than 3 sigma of the modules' latency jitter, the group with most of the \
         focus's salience wins). Habituation is off (the seed ran Table 6 before it had habituation), and the face \
         module, which must centre a person with the head before it detects it, reports each person {acq:.0} s after \
         the person appears (ISAC's head took about 2 s to shift). {inc} trials dropped.\n\n\
         **The seed's criterion** (A's three events bound and none of B's), all trials:\n\n\
         | separation | seed | seed's binder, our trials | Δ | our binder | Δ |\n|---|---|---|---|---|---|\n",
        inc = t.incomplete,
        acq = t.acquire_secs,
    );
    for (i, row) in t.rows.iter().enumerate() {
        let seed = temporal::SEED_SUCCESS[i];
        let _ = writeln!(
            out,
            "| {:.0}° | {seed}% | {} | {} | {} | {} |",
            row.separation_deg,
            pct(&row.success[0]),
            diff_pp(&row.success[0], seed),
            pct(&row.success[1]),
            diff_pp(&row.success[1], seed),
        );
    }
    out.push_str(
        "\n**The seed's premise** (\"Person A was always detected after Person B so that Person A always had the \
         highest salience\"): only the trials where the focus was on A:\n\n\
         | separation | focus on A | seed's binder | our binder | ours − seed's |\n|---|---|---|---|---|\n",
    );
    for row in &t.rows {
        let _ = writeln!(
            out,
            "| {:.0}° | {} | {} | {} | {:+.1} |",
            row.separation_deg,
            pct(&row.focus_on_a),
            pct(&row.success_focus_on_a[0]),
            pct(&row.success_focus_on_a[1]),
            100.0 * (row.success_focus_on_a[1].p - row.success_focus_on_a[0].p),
        );
    }
    out.push_str(
        "\n**Against ground truth**: the bound group is all of the focused person's events and nothing else \
         (whichever person the focus is on); and the seed's \"trials with falsely bound events\" (both persons \
         in one group):\n\n\
         | separation | whole focused person: seed's binder | our binder | ours − seed's | mixed: seed | seed's binder | our binder |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (i, row) in t.rows.iter().enumerate() {
        let _ = writeln!(
            out,
            "| {:.0}° | {} | {} | {:+.1} | {}% | {} | {} |",
            row.separation_deg,
            pct(&row.focused_person_whole[0]),
            pct(&row.focused_person_whole[1]),
            100.0 * (row.focused_person_whole[1].p - row.focused_person_whole[0].p),
            temporal::SEED_FALSELY_BOUND[i],
            pct(&row.mixed[0]),
            pct(&row.mixed[1]),
        );
    }
    let gaps: Vec<String> = t
        .by_gap
        .iter()
        .map(|(gap, rates)| format!("{gap}: seed's binder {}, ours {}", pct(&rates[0]), pct(&rates[1])))
        .collect();
    let _ = write!(out, "\nBy gap (all separations, the seed's criterion): {}.", gaps.join("; "));
    let beats = |f: &dyn Fn(&temporal::Row) -> [Rate; 2]| -> Vec<String> {
        t.rows
            .iter()
            .filter(|row| {
                let r = f(row);
                r[1].p > r[0].p
            })
            .map(|row| format!("{:.0}", row.separation_deg))
            .collect()
    };
    let overall = beats(&|r| r.success);
    let premise = beats(&|r| r.success_focus_on_a);
    let truth = beats(&|r| r.focused_person_whole);
    let list =
        |v: &[String]| if v.is_empty() { "at no separation".to_owned() } else { format!("at {} deg", v.join(", ")) };
    let _ = write!(
        out,
        "\n\nOur binder beats the seed's: on the seed's criterion over all trials {}; under the seed's premise {}; \
         against ground truth {}.",
        list(&overall),
        list(&premise),
        list(&truth)
    );
    let _ = write!(
        out,
        "\n\n**With the head already on each person** (the face module reports a person at once instead of \
         {:.0} s after it appears), the same placements:\n\n",
        t.acquire_secs
    );
    condition_table(out, &t.on_target);
    out.push_str(
        "\n**With one-dimensional events on the normalised band** (the seed ran Table 6 on a band; the head's wait \
         as in the main table):\n\n",
    );
    condition_table(out, &t.normalised_band);
    let rate = |rows: &[temporal::Row], f: &dyn Fn(&temporal::Row) -> f64| -> String {
        rows.iter().map(|r| format!("{:.0}%", 100.0 * f(r))).collect::<Vec<_>>().join(" / ")
    };
    let focus_a = rate(&t.rows, &|r| r.focus_on_a.p);
    let mixed = rate(&t.rows, &|r| r.mixed[0].p);
    let mixed_on_target = rate(&t.on_target, &|r| r.mixed[0].p);
    let success = rate(&t.rows, &|r| r.success[0].p);
    let premise = rate(&t.rows, &|r| r.success_focus_on_a[0].p);
    let max_on_target_mixed = t.on_target.iter().map(|r| r.mixed[0].p).fold(0.0, f64::max);
    let _ = write!(
        out,
        "\n**{}** With the seed's binder (the default) at 5 / 10 / 15 deg: success {success} (seed 50 / 75 / 100%), \
         mixed {mixed} (seed 50 / 25 / 0%). ",
        if t.trend_holds() {
            "Trend only: success rises and mixing falls with the separation; the rates are not the seed's (summary)."
        } else {
            "Not reproduced: success does not rise with the separation, or mixing does not fall."
        }
    );
    let _ = write!(
        out,
        "The seed assumed the focus was on A (\"Person A was always detected after Person B so that Person A \
         always had the highest salience\"); here it is on A in {focus_a} of the trials: A's events are newer by \
         only 1-4 s of a 30-s linear decay, and which person's node holds most salience depends on how close each \
         one's 15-deg IR and sound readings (ISAC's 7-8 deg errors) land to its face, not on the separation. \
         Under that premise the seed's binder succeeds in {premise}. "
    );
    let max_mixed = t.rows.iter().map(|r| r.mixed[0].p).fold(0.0, f64::max);
    let max_success = t.rows.iter().map(|r| r.success[0].p).fold(0.0, f64::max);
    if max_mixed > max_on_target_mixed {
        let _ = write!(
            out,
            "Mixing comes from the head: the face module reports each person {:.0} s after it appears, so B's face \
             can fall among A's events in time, and where B's events also reach A's node the seed's binder, which \
             looks only at time differences, binds them with A's ({mixed}); with the head already on each person {}.",
            t.acquire_secs,
            if max_on_target_mixed == 0.0 {
                "neither binder mixes the persons (0% at every separation)".to_owned()
            } else {
                format!("mixing is {mixed_on_target}")
            },
        );
    } else {
        let _ = write!(out, "The head's wait does not add mixing here: {mixed} with it, {mixed_on_target} without.");
    }
    if t.acquire_secs > 0.0 && max_success < 0.5 {
        let _ = write!(
            out,
            " A's own face, {:.0} s after A's IR and sound with T_B below the gap, is often left out, which keeps \
             success low.",
            t.acquire_secs
        );
    }
    out.push_str("\n\n![temporal binding](temporal_binding.png)\n\n");
}

/// Table 6 under another condition: both binders' success and mixing, and the focus on A.
fn condition_table(out: &mut String, rows: &[temporal::Row]) {
    out.push_str(
        "| separation | seed's criterion: seed's binder | our binder | mixed: seed's binder | our binder | focus on A |\n\
         |---|---|---|---|---|---|\n",
    );
    for row in rows {
        let _ = writeln!(
            out,
            "| {:.0}° | {} | {} | {} | {} | {} |",
            row.separation_deg,
            pct(&row.success[0]),
            pct(&row.success[1]),
            pct(&row.mixed[0]),
            pct(&row.mixed[1]),
            pct(&row.focus_on_a),
        );
    }
}
