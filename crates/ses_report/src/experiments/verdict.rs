//! One line per experiment: reproduced or not, decided from the figures by rules stated
//! here, so that the report's summary changes when the numbers do.
//!
//! - **Reproduced**: the seed's trend holds and, where the seed published numbers from a
//!   protocol ours matches, every one of ours lies inside the 95% Wilson interval of the seed's
//!   own trials (16 per group in Table 5, 4 per separation in Table 6), or, for a single
//!   demonstration (Lang, Deniz, Robonaut's checks), the file's run shows it.
//! - **Trend only**: the trend holds, the numbers do not.
//! - **Not reproduced**: the trend does not hold; the reason names what failed.

use serde::Serialize;

use super::{Report, spatial, task_relevance, temporal};
use crate::stats::{Rate, wilson};

/// How far an experiment is reproduced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The trend, and the numbers where there are any to compare.
    Reproduced,
    /// The trend, not the numbers.
    TrendOnly,
    /// Not the trend.
    NotReproduced,
}

impl Status {
    /// Reproduced with the trend and the numbers, trend only with the trend alone, else not.
    #[must_use]
    pub fn of(trend: bool, numbers: bool) -> Self {
        match (trend, numbers) {
            (true, true) => Self::Reproduced,
            (true, false) => Self::TrendOnly,
            (false, _) => Self::NotReproduced,
        }
    }

    /// As the report prints it.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Reproduced => "reproduced",
            Self::TrendOnly => "trend only",
            Self::NotReproduced => "not reproduced",
        }
    }
}

/// One experiment's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The experiment, as the report's section names it.
    pub experiment: &'static str,
    /// How far it is reproduced.
    pub status: Status,
    /// The seed's figures, in short.
    pub seed: String,
    /// Ours, in short.
    pub ours: String,
    /// Why this status, in the figures' terms.
    pub reason: String,
}

/// Whether `ours` lies inside the 95% Wilson interval of the seed's `seed_pct` of `n` trials.
fn inside(ours: &Rate, seed_pct: f64, n: usize) -> bool {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss)]
    let k = (seed_pct / 100.0 * n as f64).round() as usize;
    let (lo, hi) = wilson(k, n);
    (lo - 1e-9..=hi + 1e-9).contains(&ours.p)
}

fn pcts(rates: impl IntoIterator<Item = f64>) -> String {
    rates.into_iter().map(|p| format!("{:.0}", 100.0 * p)).collect::<Vec<_>>().join(" / ") + "%"
}

fn seed_pcts(values: &[f64]) -> String {
    values.iter().map(|v| format!("{v:.0}")).collect::<Vec<_>>().join(" / ") + "%"
}

/// Every experiment's verdict, in the report's order.
#[must_use]
pub fn all(r: &Report) -> Vec<Verdict> {
    vec![
        spatial(&r.spatial),
        temporal(&r.temporal),
        task_relevance(&r.task_relevance),
        habituation(r),
        attention(r),
        lang(r),
        deniz(r),
        robonaut(r),
    ]
}

/// Table 5 at max_edges 2 on one set of rows: how many of the six rates lie inside the seed's
/// 16-trial intervals, and whether hits and false alarms rise with max_edges.
fn table5(rows: &[spatial::Row]) -> Option<(usize, bool, &spatial::Row)> {
    const SEED_TRIALS: usize = 16;
    let row = rows.iter().find(|r| r.max_edges == 2)?;
    let hits_in = (0..3).filter(|&c| inside(&row.hits_within_resolution[c], spatial::SEED_HITS[1][c], SEED_TRIALS));
    let fa_in = (0..3).filter(|&c| inside(&row.false_alarms[c], spatial::SEED_FALSE_ALARMS[1][c], SEED_TRIALS));
    let rises = |f: &dyn Fn(&spatial::Row) -> [Rate; 3]| {
        (0..3).all(|c| {
            rows.windows(2).all(|w| f(&w[1])[c].p >= f(&w[0])[c].p)
                && rows.last().map(|r| f(r)[c].p) > rows.first().map(|r| f(r)[c].p)
        })
    };
    let trend = rises(&|r| r.hits_within_resolution) && rises(&|r| r.false_alarms);
    Some((hits_in.count() + fa_in.count(), trend, row))
}

fn spatial(s: &spatial::SpatialResult) -> Verdict {
    let status_of = |(inside, trend, _): (usize, bool, &spatial::Row)| Status::of(trend, inside == 6);
    let rank = |st: Status| match st {
        Status::Reproduced => 2,
        Status::TrendOnly => 1,
        Status::NotReproduced => 0,
    };
    // The horizon (our main table) and the normalised band (the seed ran Table 5 with a band).
    let candidates: Vec<(&str, (usize, bool, &spatial::Row))> =
        [("horizon", table5(&s.rows)), ("normalised band", table5(&s.rows_normalised_band))]
            .into_iter()
            .filter_map(|(name, t)| t.map(|t| (name, t)))
            .collect();
    let Some(&(name, best)) = candidates.iter().max_by_key(|(_, t)| (rank(status_of(*t)), t.0)) else {
        return Verdict {
            experiment: "1. Spatial binding (Table 5)",
            status: Status::NotReproduced,
            seed: String::new(),
            ours: String::new(),
            reason: "no max_edges 2 row".into(),
        };
    };
    let (inside_n, trend, row) = best;
    let others: Vec<String> =
        candidates.iter().filter(|(n, _)| *n != name).map(|(n, t)| format!("{n}: {} of 6 inside", t.0)).collect();
    Verdict {
        experiment: "1. Spatial binding (Table 5)",
        status: status_of(best),
        seed: format!(
            "max_edges 2: hits {}, false alarms {}",
            seed_pcts(&spatial::SEED_HITS[1]),
            seed_pcts(&spatial::SEED_FALSE_ALARMS[1])
        ),
        ours: format!(
            "{name}: hits {} (within resolution), false alarms {}",
            pcts(row.hits_within_resolution.iter().map(|r| r.p)),
            pcts(row.false_alarms.iter().map(|r| r.p))
        ),
        reason: format!(
            "{inside_n} of 6 rates inside the seed's 16-trial intervals with the {name} ({}); hits and false alarms \
             {} with max_edges",
            others.join("; "),
            if trend { "rise" } else { "do not all rise" }
        ),
    }
}

fn temporal(t: &temporal::TemporalResult) -> Verdict {
    const SEED_TRIALS: usize = 4;
    let success_in = t
        .rows
        .iter()
        .enumerate()
        .filter(|(i, r)| inside(&r.success[0], temporal::SEED_SUCCESS[*i], SEED_TRIALS))
        .count();
    let mixed_in = t
        .rows
        .iter()
        .enumerate()
        .filter(|(i, r)| inside(&r.mixed[0], temporal::SEED_FALSELY_BOUND[*i], SEED_TRIALS))
        .count();
    let trend = t.trend_holds();
    let status = Status::of(trend, success_in + mixed_in == 2 * t.rows.len());
    let focus_a = pcts(t.rows.iter().map(|r| r.focus_on_a.p));
    Verdict {
        experiment: "2. Temporal binding (Table 6)",
        status,
        seed: format!(
            "success {}, mixed {}",
            seed_pcts(&temporal::SEED_SUCCESS),
            seed_pcts(&temporal::SEED_FALSELY_BOUND)
        ),
        ours: format!(
            "success {}, mixed {} (seed's binder)",
            pcts(t.rows.iter().map(|r| r.success[0].p)),
            pcts(t.rows.iter().map(|r| r.mixed[0].p))
        ),
        reason: format!(
            "{} of {} rates inside the seed's 4-trial intervals; success {} and mixing {} with the separation; the \
             focus is on A (the seed's premise) in {focus_a}",
            success_in + mixed_in,
            2 * t.rows.len(),
            if t.success_rises() { "rises" } else { "does not rise at every step" },
            if t.mixing_falls() { "falls" } else { "does not fall at every step" },
        ),
    }
}

fn task_relevance(t: &task_relevance::TaskRelevanceResult) -> Verdict {
    // The seed's rows: one task-relevant event against 1, 2, 3 others (rows 1-3), two
    // against 2, then 3 (rows 4-5).
    let grows = |m: &[f64]| m.len() == 5 && m[0] < m[1] && m[1] < m[2] && m[3] < m[4];
    let additive: Vec<f64> = t.rows.iter().map(|r| r.median).collect();
    let multiplicative: Vec<f64> = t.rows.iter().map(|r| r.median_multiplicative).collect();
    // The seed gives single values: within 0.25 of each counts as the same.
    let close = |m: &[f64]| t.rows.iter().zip(m).all(|(r, v)| (r.spec.seed_a_tr - v).abs() <= 0.25);
    let mean_abs = |m: &[f64]| {
        t.rows.iter().zip(m).map(|(r, v)| (r.spec.seed_a_tr - v).abs()).sum::<f64>() / m.len().max(1) as f64
    };
    let status = if (grows(&additive) && close(&additive)) || (grows(&multiplicative) && close(&multiplicative)) {
        Status::Reproduced
    } else if grows(&additive) || grows(&multiplicative) {
        Status::TrendOnly
    } else {
        Status::NotReproduced
    };
    let list = |m: &[f64]| m.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(" / ");
    Verdict {
        experiment: "3. Task relevance (Table 7)",
        status,
        seed: t.rows.iter().map(|r| format!("{}", r.spec.seed_a_tr)).collect::<Vec<_>>().join(" / "),
        ours: format!("additive {}; multiplicative {} (medians)", list(&additive), list(&multiplicative)),
        reason: format!(
            "the boundary {} with the number of other events (additive), {} (multiplicative); mean |Δ| from the \
             seed's {:.2} additive, {:.2} multiplicative (single values: within 0.25 of every row counts as the same)",
            if grows(&additive) { "grows" } else { "does not grow" },
            if grows(&multiplicative) { "grows" } else { "does not grow" },
            mean_abs(&additive),
            mean_abs(&multiplicative),
        ),
    }
}

fn habituation(r: &Report) -> Verdict {
    let h = &r.habituation;
    let at = |t: f64| pcts(h.rated().map(|s| s.at(t)));
    Verdict {
        experiment: "4. Habituation (Fig. 13)",
        status: if h.trend_holds() { Status::Reproduced } else { Status::NotReproduced },
        seed: "salience falls over time, faster with larger b_H (a figure, no numbers)".into(),
        ours: format!("newest event's H after 0.5 s for b_H 0.25..4: {}", at(0.5)),
        reason: if h.trend_holds() {
            "the habitual event's salience falls over time at every rate, faster as b_H grows, and stays at 1 with \
             habituation off"
                .into()
        } else {
            "the habitual event's salience does not fall at every rate, or not faster as b_H grows".into()
        },
    }
}

fn attention(r: &Report) -> Verdict {
    let a = &r.attention;
    let net = a.network.sequence();
    let rest = net.iter().map(String::as_str).eq(super::attention::EXPECTED);
    Verdict {
        experiment: "5. Attention vs database (Table 8, Fig. 14)",
        status: if a.reproduced() { Status::Reproduced } else { Status::NotReproduced },
        seed: "person B, briefly the rattle, person B, the blocks with the tasks, the grasp".into(),
        ours: net.join(" → "),
        reason: if a.reproduced() {
            "the file's run gives the seed's sequence".into()
        } else if rest {
            format!(
                "the rattle never takes the focus in the file's run (its events could give one node {:.1} against \
                 person B's {:.1}); it took it and gave it back in {} of the variants; the rest of the sequence and \
                 the database search are the seed's",
                a.ceiling_person_rattle.1,
                a.ceiling_person_rattle.0,
                a.variants_rattle_gave_back.percent()
            )
        } else {
            "the file's run does not give the seed's sequence".into()
        },
    }
}

fn lang(r: &Report) -> Verdict {
    let l = &r.lang;
    let on_speaker = l.intervals.dwell.iter().all(|&d| d > 0.5);
    let bound = l.intervals.face_and_sound_bound.iter().all(|&b| b);
    Verdict {
        experiment: "6. Lang et al. (Fig. 15)",
        status: if on_speaker && bound { Status::Reproduced } else { Status::NotReproduced },
        seed: "focus on the speaker in every interval, face and sound bound".into(),
        ours: format!(
            "focus on the speaker {} of each interval; bound in {} of 4",
            pcts(l.intervals.dwell.iter().copied()),
            l.intervals.face_and_sound_bound.iter().filter(|&&b| b).count()
        ),
        reason: format!(
            "the file's run {} (over variants with jittered timing: {} as expected)",
            if on_speaker && bound { "shows it" } else { "does not show it" },
            l.variants_exact.as_expected.percent()
        ),
    }
}

fn deniz(r: &Report) -> Verdict {
    let d = &r.deniz;
    Verdict {
        experiment: "7. Deniz et al. (Fig. 16)",
        status: if d.reproduced() { Status::Reproduced } else { Status::NotReproduced },
        seed: "with the focus on the object, a sound near the person moves it to the person".into(),
        ours: format!("moved from the object to the face in {} of all placements", d.variants_moved_overall.percent()),
        reason: format!(
            "the file's run {}; the condition held in {}, and given it the sound moved the focus in {}",
            if d.outcome.moved_by_sound() { "shows it" } else { "does not show it" },
            d.variants_object_before.percent(),
            d.variants_moved_by_sound.percent()
        ),
    }
}

fn robonaut(r: &Report) -> Verdict {
    let rb = &r.robonaut;
    let checks = rb.checks[0].all();
    let (lo, hi) = (rb.mean - 2.0 * rb.sd, rb.mean + 2.0 * rb.sd);
    let seed_boundary = 1.4;
    let boundary_in = (lo..=hi).contains(&seed_boundary);
    let status = Status::of(checks, boundary_in);
    Verdict {
        experiment: "8. Robonaut",
        status,
        seed: "focus on the wrench, bound with force and hand; drill boundary a_TR 1.4".into(),
        ours: format!(
            "checks {}; boundary {:.2} ± {:.2} over the variants",
            if checks { "all pass" } else { "fail" },
            rb.mean,
            rb.sd
        ),
        reason: format!(
            "the seed's binder (the default) {} the wrench's checks; the seed's 1.4 is {} our variants' mean ± 2 sd \
             ({lo:.2}-{hi:.2})",
            if checks { "passes" } else { "fails" },
            if boundary_in { "inside" } else { "outside" }
        ),
    }
}
