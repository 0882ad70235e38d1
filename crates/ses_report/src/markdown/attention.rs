//! `report.md`'s attention sections: Table 7 (task relevance), Fig. 13 (habituation) and Fig. 14
//! (attention vs database search).

use std::fmt::Write;

use super::{pct, seq};
use crate::experiments::{attention, habituation, task_relevance};

pub(super) fn task_relevance_section(out: &mut String, t: &task_relevance::TaskRelevanceResult) {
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

pub(super) fn habituation_section(out: &mut String, h: &habituation::HabituationResult) {
    let _ = write!(
        out,
        "## 4. Habituation (Fig. 13)\n\n\
         A hand waving in front of the simulated ISAC's IR sensors for 10 s (10 samples a second), {} trials \
         (each its own seed, so its own sensor bias for the hand), one run per b_H with the same events. The seed's \
         figure shows one habitual IR event's salience, I * H with H = exp(-b_H S), falling over time, faster as \
         b_H grows, and gone by the next pass above b_H = 1. Ours is measured at the hand's newest event: the \
         pre-filter in the loop counts S. The IR modules count a reading within their 15-deg resolution of the \
         streak's first reading as the same place (`same_place_deg` in the scenario file, beside the spec's same \
         node); the last row runs b_H = 1 by the spec's same-node rule alone.\n\n\
         | b_H | newest event's H after 0.5 s | after 1 s | over the last 5 s | below {} after | mean H after 1 s | \
         pre-filter resets | trials without a reset |\n\
         |---|---|---|---|---|---|---|---|\n",
        h.trials,
        habituation::HABITUATED
    );
    let at = |s: &habituation::Series, t: f64| format!("{:.3}", s.at(t));
    let row = |out: &mut String, label: String, s: &habituation::Series| {
        let rated = s.b_h.is_some();
        let _ = writeln!(
            out,
            "| {label} | {} | {} | {:.3} | {} | {:.3} | {} | {} |",
            at(s, 0.5),
            at(s, 1.0),
            s.late_h,
            s.habituated_after.map_or_else(|| "never".into(), |t| format!("{t:.1} s")),
            s.mean_h,
            if rated { format!("{} of {} events", s.resets, s.events) } else { "-".into() },
            if rated { format!("{} of {}", s.trials_without_reset, h.trials) } else { "-".into() },
        );
    };
    for s in &h.series {
        row(out, s.b_h.map_or_else(|| "off".into(), |b| format!("{b}")), s);
    }
    row(out, "1, same node only".into(), &h.node_only);
    let rated: Vec<&habituation::Series> = h.rated().collect();
    let resets = rated.first().map_or(0, |s| s.resets);
    let clean = rated.first().map_or(0, |s| s.trials_without_reset);
    let node = &h.node_only;
    let node_fresh = node.resets as f64 / node.events.max(1) as f64;
    let one = rated.iter().find(|s| s.b_h == Some(1.0));
    let fast: Vec<String> = rated
        .iter()
        .filter(|s| s.habituated_after.is_some_and(|t| t <= 0.25))
        .map(|s| format!("{}", s.b_h.unwrap_or(0.0)))
        .collect();
    let _ = write!(
        out,
        "\n**{}** {} With b_H {} the newest event is below {} of a fresh one's salience within two repeats \
         (0.2 s at 10 samples a second), which is the seed's \"completely habituated by the next pass\"{}. \
         With the same place taken as the module's resolution, {} events after the first came in fresh and {} of {} \
         trials had no reset. By the spec's same-node rule alone, {:.0}% of the events came in fresh ({} of {} \
         trials without a reset) because the hand's 15-deg reading moved to a neighbouring node (the hand waves \
         ±5 deg, a third of the IR module's bin, and the reading error moves it across a bin's edge now and then); \
         each reset starts the count again, so the curve climbs back: the newest event's median H over the last \
         5 s is {:.3} there against {} with the resolution rule. The seed's IR sensors each reported one fixed \
         direction, so its still hand was one place: the resolution rule is the closer model of them, and it is \
         this project's choice, not the spec's. The right panel, which sums every live event as the focus does, \
         shows the file's run. The seed ran this experiment with one-dimensional events on a band; that changes \
         none of the H values (the pre-filter compares places, which lie at el 0 with or without the band), \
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
        match rated.first() {
            Some(s) if s.habituated_after.is_none() => {
                format!(" (at {} the median never falls below the threshold)", s.b_h.unwrap_or(0.0))
            }
            _ => String::new(),
        },
        resets,
        clean,
        h.trials,
        100.0 * node_fresh,
        node.trials_without_reset,
        h.trials,
        node.late_h,
        one.map_or_else(|| "-".into(), |s| format!("{:.3}", s.late_h)),
    );
}

pub(super) fn attention_section(out: &mut String, a: &attention::AttentionResult) {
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
