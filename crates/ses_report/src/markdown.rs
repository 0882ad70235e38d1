//! `report.md`: our numbers beside the seed's, with the difference and why.

use std::fmt::Write;

use crate::experiments::{Report, attention, habituation, lang, robonaut, spatial, task_relevance, temporal};
use crate::stats::{Boundary, Rate};

fn pct(r: &Rate) -> String {
    r.percent()
}

fn diff_pp(ours: &Rate, seed_percent: f64) -> String {
    if ours.n == 0 {
        return "n/a".into();
    }
    format!("{:+.1}", 100.0 * ours.p - seed_percent)
}

fn opt_secs(x: Option<f64>) -> String {
    x.map_or_else(|| "never".into(), |s| format!("{s:.1} s"))
}

fn boundary(b: &Boundary) -> String {
    match b {
        Boundary::AtOrBelow(x) => format!("<= {x:.2}"),
        Boundary::At(x) => format!("{x:.2}"),
        Boundary::Above(x) => format!("> {x:.2}"),
    }
}

fn verdicts_section(out: &mut String, r: &Report) {
    out.push_str(
        "## Summary\n\n\
         Reproduced: the seed's trend and, where our protocol matches the seed's and it published numbers, ours \
         inside the 95% interval of its own trials (for a single demonstration: the file's run shows it). Trend \
         only: the trend, not the numbers. Not reproduced: the reason says what failed. Decided from the figures \
         below by the rules in `crates/ses_report/src/experiments/verdict.rs`.\n\n\
         | experiment | seed | ours | verdict | why |\n|---|---|---|---|---|\n",
    );
    for v in &r.verdicts {
        let _ =
            writeln!(out, "| {} | {} | {} | **{}** | {} |", v.experiment, v.seed, v.ours, v.status.label(), v.reason);
    }
    out.push('\n');
}

/// The report as Markdown.
pub(crate) fn render(r: &Report) -> String {
    let mut out = String::new();
    header(&mut out, r);
    verdicts_section(&mut out, r);
    spatial_section(&mut out, &r.spatial);
    temporal_section(&mut out, &r.temporal);
    task_relevance_section(&mut out, &r.task_relevance);
    habituation_section(&mut out, &r.habituation);
    attention_section(&mut out, &r.attention);
    lang_section(&mut out, &r.lang);
    deniz_section(&mut out, &r.deniz);
    robonaut_section(&mut out, &r.robonaut);
    scores_section(&mut out, r);
    caveats(&mut out);
    out
}

fn header(out: &mut String, r: &Report) {
    let t = &r.options.trials;
    let total: f64 = r.timings_secs.iter().map(|(_, s)| s).sum();
    let _ = write!(
        out,
        "# The seed's chapter V, reproduced\n\n\
         Made by `ses report` (seed {seed}; trials: spatial binding {sp} per group, temporal binding {te} per \
         separation, task relevance {tr} per row, {va} randomised variants of each attention experiment) in \
         {total:.1} s. The same seed gives the same numbers.\n\n\
         Every trial goes through `ses_sim::runner::run`: where the seed used ISAC, a simulated ISAC (Rapier, \
         `robots/isac.urdf`) with the seed's sensor resolutions, latencies, age limits and azimuth errors makes the \
         events; where the seed replayed recorded data (Lang et al., Robonaut), replayed `[[event]]`s do. The \
         scenario files are in `scenarios/experiments/`; the trials vary them in code. Every event carries the \
         name of the source that caused it, which attention and binding never read, so each outcome is scored \
         against ground truth. Rates are given with their 95% Wilson interval in brackets; \"Δ\" is ours minus \
         the seed's, in percentage points for rates.\n\n",
        seed = r.options.seed,
        sp = t.spatial,
        te = t.temporal,
        tr = t.task_relevance,
        va = t.variants,
    );
    out.push_str("| experiment | took |\n|---|---|\n");
    for (name, secs) in &r.timings_secs {
        let _ = writeln!(out, "| {name} | {secs:.1} s |");
    }
    out.push('\n');
}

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

fn spatial_section(out: &mut String, s: &spatial::SpatialResult) {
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

fn temporal_section(out: &mut String, t: &temporal::TemporalResult) {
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

fn task_relevance_section(out: &mut String, t: &task_relevance::TaskRelevanceResult) {
    let n = t.rows.first().map_or(0, |r| r.boundaries.len() + r.incomplete);
    let _ = write!(
        out,
        "## 3. Task relevance vs incidence (Table 7)\n\n\
         Two sources at least 15 deg apart in front of the simulated ISAC ({n} random placements per row); the \
         task matches the task-relevant source's events. The boundary is the smallest a_TR at which that source \
         becomes the focus after all events are registered (bisection to 0.005, up to {max}). The seed's text \
         does not say how a_TR enters salience, so each trial is bisected twice: additive (the spec's reading, \
         `task_relevance = \"additive\"`: TR = a_TR g(E) exp(-D²/a_I) added to the incidence) and multiplicative \
         (`\"multiplicative\"`: the matching event's incidence times a_TR); the last column is the additive \
         reading with one-dimensional events on the normalised band, as the seed ran Table 7 on a band.\n\n\
         | row | task-relevant | other | seed a_TR | additive: median | mean ± sd | Δ | won with no task | additive + 1 | multiplicative: median | Δ | additive, normalised band |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        max = task_relevance::MAX_A_TR,
    );
    for (i, row) in t.rows.iter().enumerate() {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {:.2} | {:.2} ± {:.2} | {:+.2} | {} of {} | {:.2} | {:.2} | {:+.2} | {:.2} |",
            i + 1,
            row.spec.task_relevant,
            row.spec.other,
            row.spec.seed_a_tr,
            row.median,
            row.mean,
            row.sd,
            row.median - row.spec.seed_a_tr,
            row.won_without_task,
            row.boundaries.len(),
            row.median + 1.0,
            row.median_multiplicative,
            row.median_multiplicative - row.spec.seed_a_tr,
            row.median_normalised_band,
        );
    }
    let additive: Vec<f64> = t.rows.iter().map(|r| r.spec.seed_a_tr - r.median).collect();
    let multiplicative: Vec<f64> = t.rows.iter().map(|r| r.spec.seed_a_tr - r.median_multiplicative).collect();
    let abs_mean = |v: &[f64]| v.iter().map(|d| d.abs()).sum::<f64>() / v.len().max(1) as f64;
    let closer: Vec<String> = t
        .rows
        .iter()
        .enumerate()
        .filter(|(_, r)| (r.median_multiplicative - r.spec.seed_a_tr).abs() < (r.median - r.spec.seed_a_tr).abs())
        .map(|(i, _)| format!("{}", i + 1))
        .collect();
    let grows = |m: &dyn Fn(&task_relevance::Row) -> f64| {
        t.rows.len() == 5
            && m(&t.rows[0]) < m(&t.rows[1])
            && m(&t.rows[1]) < m(&t.rows[2])
            && m(&t.rows[3]) < m(&t.rows[4])
    };
    let _ = write!(
        out,
        "\nThe seed's boundaries lie {:+.2} from the additive ones on average (mean |Δ| {:.2}) and {:+.2} from the \
         multiplicative ones (mean |Δ| {:.2}); the multiplicative reading is the closer in rows {}. The seed's \
         trend (the boundary grows with the number of other events: rows 1 < 2 < 3, one task-relevant event \
         against 1, 2, 3 others; rows 4 < 5, two against 2 and 3) {} with the additive reading and {} with the \
         multiplicative one.\n\n\
         **Why.** Additive: one task-relevant event overtakes one other event as soon as a_TR > 0 (row 1), and k \
         other events need roughly a_TR = k − 1 less what spatial spread and decay take from them. Multiplicative: \
         the task-relevant events must carry k times the incidence, so the boundary sits near the additive one plus \
         1 (compare the two columns), and where the task-relevant events are older than the others, their decay \
         raises it further.\n\n\
         ![task relevance](task_relevance.png)\n\n",
        crate::stats::mean(&additive),
        abs_mean(&additive),
        crate::stats::mean(&multiplicative),
        abs_mean(&multiplicative),
        if closer.is_empty() { "none".to_owned() } else { closer.join(", ") },
        if grows(&|r| r.median) { "holds" } else { "does not hold" },
        if grows(&|r| r.median_multiplicative) { "holds" } else { "does not hold" },
    );
}

fn habituation_section(out: &mut String, h: &habituation::HabituationResult) {
    let _ = write!(
        out,
        "## 4. Habituation (Fig. 13)\n\n\
         A hand waving in front of the simulated ISAC's IR sensors for 10 s (10 samples a second), {} trials \
         (each its own seed, so its own sensor bias for the hand), one run per b_H with the same events. The seed's \
         figure shows one habitual IR event's salience, I * H with H = exp(-b_H S), falling over time, faster as \
         b_H grows, and gone by the next pass above b_H = 1. Ours is measured at the hand's newest event: the \
         pre-filter in the loop counts S, and a reading that moves to another node resets it.\n\n\
         | b_H | newest event's H after 0.5 s | after 1 s | over the last 5 s | below {} after | mean H after 1 s | \
         pre-filter resets | trials without a reset |\n\
         |---|---|---|---|---|---|---|---|\n",
        h.trials,
        habituation::HABITUATED
    );
    let at = |s: &habituation::Series, t: f64| format!("{:.3}", s.at(t));
    for s in &h.series {
        let rated = s.b_h.is_some();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3} | {} | {:.3} | {} | {} |",
            s.b_h.map_or_else(|| "off".into(), |b| format!("{b}")),
            at(s, 0.5),
            at(s, 1.0),
            s.late_h,
            s.habituated_after.map_or_else(|| "never".into(), |t| format!("{t:.1} s")),
            s.mean_h,
            if rated { format!("{} of {} events", s.resets, s.events) } else { "-".into() },
            if rated { format!("{} of {}", s.trials_without_reset, h.trials) } else { "-".into() },
        );
    }
    let rated: Vec<&habituation::Series> = h.rated().collect();
    let fresh = rated.first().map_or(0.0, |s| s.resets as f64 / s.events.max(1) as f64);
    let clean = rated.first().map_or(0, |s| s.trials_without_reset);
    let fast: Vec<String> = rated
        .iter()
        .filter(|s| s.habituated_after.is_some_and(|t| t <= 0.25))
        .map(|s| format!("{}", s.b_h.unwrap_or(0.0)))
        .collect();
    let _ = write!(
        out,
        "\n**{}** {} With b_H {} the newest event is below {} of a fresh one's salience within two repeats \
         (0.2 s at 10 samples a second), which is the seed's \"completely habituated by the next pass\". \
         {:.0}% of the events came in fresh (H = 1) because the hand's 15-deg reading moved to a neighbouring node \
         (the hand waves ±5 deg, a third of the IR module's 15-deg bin, so unless its bias puts it near a bin's \
         centre some readings fall in the next bin); {} of {} trials had no such reset. Each reset starts the \
         count again, which is why the curves for small b_H climb back{} and why the seed's clean decay to zero is not what we see at every rate: the seed's hand \
         was read at one node. The right panel, which sums every live event as the focus does, shows what the \
         resets add. The seed ran this experiment with one-dimensional events on a band; that changes none of \
         the H values (the pre-filter compares registration nodes, which lie at el 0 with or without the band), \
         only each event's peak salience: times 1 on the normalised band, times the band's summed peak on the \
         plain one, so the curves keep their shape.\n\n\
         ![habituation](habituation.png)\n\n",
        if h.trend_holds() { "Reproduced (trend)." } else { "Not reproduced." },
        if h.trend_holds() {
            "With every rate the habitual event's salience falls over time, and the larger b_H, the faster; with \
             habituation off it stays at 1."
        } else {
            "The habitual event's salience does not fall with every rate, or not faster with a larger b_H (table)."
        },
        if fast.is_empty() { "none".to_owned() } else { fast.join(", ") },
        habituation::HABITUATED,
        100.0 * fresh,
        clean,
        h.trials,
        match rated.first() {
            Some(s) if s.habituated_after.is_none() => {
                format!(" (at {} the median never falls below the threshold)", s.b_h.unwrap_or(0.0))
            }
            _ => String::new(),
        },
    );
}

fn seq(s: &[String]) -> String {
    s.join(" → ")
}

fn attention_section(out: &mut String, a: &attention::AttentionResult) {
    let net = a.network.sequence();
    let db = a.database.sequence();
    let _ = write!(
        out,
        "## 5. Attention network vs database search (Table 8, Fig. 14)\n\n\
         Eight sources every 4 s (grasp at 37 s), tasks \"look at person\" (a_TR 3), \"look at green block\" \
         (a_TR 2) at 28 s, \"look at red block\" (a_TR 2) at 34 s, T_B 3 s; replayed events \
         (`scenarios/experiments/attention-vs-database.toml`).\n\n\
         - Seed, attention network: {seed}\n\
         - Ours, attention network: {net}\n\
         - Seed, database search: {sdb}\n\
         - Ours, database search: {db}\n\n\
         Over {n} randomised variants (each source moved up to 5 deg and 0.5 s, every event's error redrawn from \
         its sensor's model): the seed's sequence without the rattle's brief capture {exp}; exactly the seed's, \
         with the rattle taking the focus and giving it back, {seedseq}; the door took the focus in {door}; the \
         database search gave the seed's sequence in {dbx}.\n\n\
         | current task | target | share of time on it: network | database search |\n|---|---|---|---|\n",
        seed = attention::EXPECTED_SEED.join(" → "),
        net = seq(&net),
        sdb = attention::EXPECTED_DATABASE.join(" → "),
        db = seq(&db),
        n = a.variants_expected.n,
        exp = pct(&a.variants_expected),
        seedseq = pct(&a.variants_seed_sequence),
        door = pct(&a.variants_door_took_focus),
        dbx = pct(&a.variants_database_expected),
    );
    for (task, target, network, database) in &a.dwell {
        let _ = writeln!(out, "| {task} | {target} | {:.0}% | {:.0}% |", 100.0 * network, 100.0 * database);
    }
    out.push_str(
        "\n(The red block's period ends when the grasp is presented; the network then attends to the grasp, as \
         the seed's did, while the database search stays on the red block.)\n\n",
    );
    let rest_holds = net.iter().map(String::as_str).eq(attention::EXPECTED);
    let (person, rattle) = a.ceiling_person_rattle;
    let _ = write!(
        out,
        "**{}** ",
        if a.reproduced() {
            "Reproduced: the seed's sequence, the rattle's brief capture included."
        } else if rest_holds {
            "Not reproduced: the rattle's brief capture. The rest of the seed's sequence is reproduced (the person \
             holds the focus, the door does not take it, the tasks move it to the green and red blocks, the grasp \
             takes it)."
        } else {
            "Not reproduced: the file's run does not give the seed's sequence."
        }
    );
    let _ = write!(
        out,
        "When the rattle's last event arrives, person B's live events could give one node at most {person:.1} (each \
         event's incidence 1 plus its task relevance, times its habituation), the rattle's at most {rattle:.1}. {} \
         Over the variants the rattle took the focus in {}, and took it from person B and gave it back, as the \
         seed's did, in {}; the door took it in {}.",
        match (rattle < person, a.variants_rattle_gave_back.k == 0) {
            (true, true) => {
                "With every event on one node the rattle cannot win; it can only where B's readings are spread over \
                 nodes and the rattle's are not, and nothing then gives the focus back before the tasks change (our \
                 decay is linear over 30-60 s; the seed's \"until the next pass\" suggests its rattle events faded \
                 at once)."
            }
            (true, false) => {
                "With every event on one node the rattle cannot win; it can only where B's readings are spread over \
                 nodes and the rattle's are not."
            }
            (false, _) => "The rattle can outweigh the person when its readings fall together.",
        },
        pct(&a.variants_rattle_took_focus),
        pct(&a.variants_rattle_gave_back),
        pct(&a.variants_door_took_focus),
    );
    let [band, normalised] = &a.sequence_band;
    let rattle_after_b = |seq: &[String]| seq.windows(2).any(|w| w[0] == "person B" && w[1] == "rattle");
    let _ = write!(
        out,
        "\n\nThe seed began this experiment with one-dimensional events on the band and switched to the horizon \
         during it (spec 5). With the plain band the file's run gives {}{}; with the normalised band, {}.",
        seq(band),
        match (rattle_after_b(band), band.last().map(String::as_str)) {
            (true, Some("rattle")) => {
                ": the rattle's band-spread IR and sound (task-relevant, as the person task matches IR and sound) \
                 take the focus from person B and keep it, the blocks' tasks and the grasp included. A switch to the \
                 horizon while the rattle held the focus would hand it back to person B, which is the seed's \
                 sequence; the seed does not say when it switched, so this is a reading, not a reproduction"
            }
            (true, _) => ": the rattle takes the focus from person B",
            (false, _) => ": the rattle does not take the focus",
        },
        seq(normalised),
    );
    out.push('\n');
    if !a.unexpected.is_empty() {
        out.push_str("\nSome unexpected sequences:\n\n");
        for s in a.unexpected.iter().take(5) {
            let _ = writeln!(out, "- {}", seq(s));
        }
    }
    out.push_str("\n![attention vs database](attention_vs_database.png)\n\n");
}

fn lang_section(out: &mut String, l: &lang::LangResult) {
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

fn deniz_section(out: &mut String, d: &crate::experiments::deniz::DenizResult) {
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
         further {far}. The focus was on the object at some time before the sound in {ever}: {ever_note}.\n\n\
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
             person's face events had come in fresh (H = 1: a reading that moved to a neighbouring node resets the \
             pre-filter's count, spec 5), against {:.0}% where the condition held: an unhabituated face keeps its \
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

fn robonaut_section(out: &mut String, r: &robonaut::RobonautResult) {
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

fn scores_section(out: &mut String, r: &Report) {
    out.push_str(
        "## Ground-truth scores\n\n\
         Binding: over every distinct bound group of a run, a bound pair is right when both events came from one \
         source; recall counts the same-source pairs among the live events of the sources in the group. Onset: \
         detection of a source's first event to the first scan with the focus on it.\n\n\
         | run | bound pairs right / wrong | precision | recall | F1 |\n|---|---|---|---|---|\n",
    );
    let rows = [
        ("attention vs database (file)", &r.attention.binding),
        ("attention vs database (variants)", &r.attention.variants_binding),
        ("Lang (file), seed's binder", &r.lang.binding[0]),
        ("Lang (file), our binder", &r.lang.binding[1]),
        ("Deniz (file), our binder", &r.deniz.binding),
        ("Robonaut wrench, seed's binder", &r.robonaut.binding[0]),
        ("Robonaut wrench, our binder", &r.robonaut.binding[1]),
    ];
    for (name, b) in rows {
        let _ = writeln!(
            out,
            "| {name} | {} / {} | {:.3} | {:.3} | {:.3} |",
            b.true_pairs, b.false_pairs, b.precision, b.recall, b.f1
        );
    }
    out.push_str("\nOnset to focus, attention vs database search (file):\n\n| source | onset | focus reached after |\n|---|---|---|\n");
    for o in &r.attention.onsets {
        let _ = writeln!(out, "| {} | {:.1} s | {} |", o.source, o.onset_secs, opt_secs(o.to_focus_secs));
    }
    out.push('\n');
}

fn caveats(out: &mut String) {
    out.push_str(
        "## What this does not reproduce\n\n\
         - The seed's own recorded data: every event here is simulated or replayed from a scenario file, with the \
         seed's sensor numbers; where the seed's text leaves a protocol open (group B's spacing, the order of \
         Table 8's grasp, the Robonaut replay's timing, the sound module's rate) the scenario files say what we \
         chose.\n\
         - Lang's and Deniz's own systems (their halves of Fig. 15 and 16) are not simulated; only the seed's \
         claims about them are checked.\n\
         - The Robonaut trials are replayed events (as the seed's were); `ses_sim` has no object-recognition, \
         arm-force or hand-state module, and Table 8's grasp (hand proximity, arm velocity, hand closed) is \
         replayed for the same reason.\n",
    );
}
