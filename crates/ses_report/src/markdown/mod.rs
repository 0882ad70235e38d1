//! `report.md`: our numbers beside the seed's, with the difference and why.

mod attention;
mod binding;
mod comparisons;

use std::fmt::Write;

use crate::experiments::Report;
use crate::stats::{Boundary, Rate};
pub(super) fn pct(r: &Rate) -> String {
    r.percent()
}

pub(super) fn diff_pp(ours: &Rate, seed_percent: f64) -> String {
    if ours.n == 0 {
        return "n/a".into();
    }
    format!("{:+.1}", 100.0 * ours.p - seed_percent)
}

pub(super) fn opt_secs(x: Option<f64>) -> String {
    x.map_or_else(|| "never".into(), |s| format!("{s:.1} s"))
}

pub(super) fn boundary(b: &Boundary) -> String {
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
    binding::spatial_section(&mut out, &r.spatial);
    binding::temporal_section(&mut out, &r.temporal);
    attention::task_relevance_section(&mut out, &r.task_relevance);
    attention::habituation_section(&mut out, &r.habituation);
    attention::attention_section(&mut out, &r.attention);
    comparisons::lang_section(&mut out, &r.lang);
    comparisons::deniz_section(&mut out, &r.deniz);
    comparisons::robonaut_section(&mut out, &r.robonaut);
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

pub(super) fn seq(s: &[String]) -> String {
    s.join(" → ")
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
