//! The report's PNG plots.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::Report;
use super::attention::Timeline;
use super::{spatial, task_relevance, temporal};
use crate::ReportError;
use crate::plot::render;
use crate::stats::Rate;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn e<E: std::fmt::Display>(err: E) -> String {
    err.to_string()
}

const FONT: &str = "sans-serif";
const SERIES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(127, 127, 127),
];

/// Writes every plot.
pub(super) fn all(report: &Report, dir: &Path) -> Result<(), ReportError> {
    render(&dir.join("spatial_roc.png"), 1500, 540, |root| spatial_roc(root, &report.spatial))?;
    render(&dir.join("temporal_binding.png"), 900, 520, |root| temporal_bars(root, &report.temporal))?;
    render(&dir.join("task_relevance.png"), 900, 520, |root| task_relevance(root, &report.task_relevance))?;
    render(&dir.join("habituation.png"), 1400, 520, |root| habituation(root, &report.habituation))?;
    render(&dir.join("attention_vs_database.png"), 1200, 760, |root| {
        let (top, bottom) = root.split_vertically(380);
        let lanes: Vec<&str> = super::attention::EXPECTED_SEED[..6].iter().copied().chain(["door", "grasp"]).collect();
        let vlines = [(28.0, "task: green block"), (34.0, "task: red block")];
        let presented: Vec<(usize, f64)> = report
            .attention
            .onsets
            .iter()
            .filter_map(|o| lanes.iter().position(|l| *l == o.source).map(|i| (i, o.onset_secs)))
            .collect();
        let duration = 42.0;
        timeline(
            &top,
            "A: attention network: focus of attention (black), presentations (blue)",
            &lanes,
            duration,
            &report.attention.network,
            &presented,
            &[],
            &vlines,
        )?;
        timeline(
            &bottom,
            "B: database search: the current task's first match (black)",
            &lanes,
            duration,
            &report.attention.database,
            &presented,
            &[],
            &vlines,
        )
    })?;
    render(&dir.join("lang.png"), 1200, 420, |root| {
        let lanes = ["P1 (45°)", "P2 (0°)", "P3 (-30°)", "P4 (-60°)"];
        let names = ["P1", "P2", "P3", "P4"];
        let network = rename(&report.lang.network, &names, &lanes);
        let bands: Vec<(usize, f64, f64)> =
            super::lang::INTERVALS.iter().enumerate().map(|(i, &(_, _, from, to))| (i, from, to)).collect();
        timeline(
            root,
            "Lang et al. condition: focus of attention (black) and who is speaking (shaded)",
            &lanes,
            42.0,
            &network,
            &[],
            &bands,
            &[],
        )
    })?;
    render(&dir.join("deniz.png"), 1000, 360, |root| {
        let lanes = ["coat rack", "person"];
        timeline(
            root,
            "Deniz et al. condition: focus of attention; the person speaks from 10.2 s",
            &lanes,
            12.6,
            &report.deniz.network,
            &[],
            &[(1, 10.2, 12.6)],
            &[(10.2, "sound")],
        )
    })?;
    render(&dir.join("robonaut.png"), 1400, 460, |root| {
        let (left, right) = root.split_horizontally(800);
        let r = &report.robonaut;
        let lanes = ["wrench", "drill"];
        // Each event as a tick on its source's lane, and a labelled line at its time.
        let presented: Vec<(usize, f64)> = r
            .drill_events
            .iter()
            .filter_map(|(t, _, source)| lanes.iter().position(|l| Some(*l) == source.as_deref()).map(|i| (i, *t)))
            .collect();
        let vlines: Vec<(f64, &str)> = r.drill_events.iter().map(|(t, spm, _)| (*t, spm.as_str())).collect();
        timeline(
            &left,
            "Robonaut, drill data set at a_TR = 1.4: focus (black), events (blue ticks, lines)",
            &lanes,
            11.0,
            &r.drill_network,
            &presented,
            &[],
            &vlines,
        )?;
        boundaries(&right, "Robonaut: a_TR at which the drill becomes the focus", &r.variant_boundaries, 1.4)
    })?;
    Ok(())
}

fn rename(t: &Timeline, from: &[&str], to: &[&str]) -> Timeline {
    Timeline {
        points: t
            .points
            .iter()
            .map(|(time, s)| {
                let s = s
                    .as_ref()
                    .map(|s| from.iter().position(|f| f == s).map_or_else(|| s.clone(), |i| to[i].to_owned()));
                (*time, s)
            })
            .collect(),
    }
}

fn pct(r: &Rate) -> (f64, f64, f64) {
    (r.p, r.lo, r.hi)
}

fn spatial_roc(root: &Area<'_>, s: &spatial::SpatialResult) -> Result<(), String> {
    let panels = root.split_evenly((1, 3));
    for (c, area) in panels.iter().enumerate() {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{} (AUC of baseline {:.2})", spatial::PAIRS[c], s.roc_auc[c]), (FONT, 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..1.0, 0.0..1.02)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("false alarms (group B)")
            .y_desc("hits (group A)")
            .label_style((FONT, 14))
            .draw()
            .map_err(e)?;
        let curve: Vec<(f64, f64)> = s.roc[c].iter().map(|p| (p.1, p.2)).collect();
        chart
            .draw_series(LineSeries::new(curve, SERIES[0].stroke_width(2)))
            .map_err(e)?
            .label("probabilistic baseline (eq 5.2)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], SERIES[0].stroke_width(2)));
        for (m, row) in s.rows.iter().enumerate() {
            let (x, x0, x1) = pct(&row.false_alarms[c]);
            let (y, y0, y1) = pct(&row.hits[c]);
            let colour = SERIES[3];
            chart
                .draw_series([
                    PathElement::new(vec![(x0, y), (x1, y)], colour.stroke_width(1)),
                    PathElement::new(vec![(x, y0), (x, y1)], colour.stroke_width(1)),
                ])
                .map_err(e)?;
            let series = chart
                .draw_series([Rectangle::new([(x - 0.012, y - 0.012), (x + 0.012, y + 0.012)], colour.filled())])
                .map_err(e)?;
            if m == 0 {
                series
                    .label("ours, max_edges 1..3 (95% Wilson)")
                    .legend(move |(x, y)| Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], colour.filled()));
            }
            chart
                .draw_series([Text::new(format!("E={}", row.max_edges), (x + 0.02, y - 0.03), (FONT, 14).into_font())])
                .map_err(e)?;
            let (sx, sy) = (spatial::SEED_FALSE_ALARMS[m][c] / 100.0, spatial::SEED_HITS[m][c] / 100.0);
            let seed = chart
                .draw_series([Rectangle::new(
                    [(sx - 0.012, sy - 0.012), (sx + 0.012, sy + 0.012)],
                    BLACK.stroke_width(1),
                )])
                .map_err(e)?;
            if m == 0 {
                seed.label("seed, 16 trials per group")
                    .legend(|(x, y)| Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], BLACK.stroke_width(1)));
            }
            chart
                .draw_series([Text::new(
                    format!("seed E={}", row.max_edges),
                    (sx + 0.02, sy + 0.01),
                    (FONT, 12).into_font().color(&BLACK.mix(0.7)),
                )])
                .map_err(e)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

fn bar(chart_x: f64, width: f64, rate: (f64, f64, f64), colour: RGBColor) -> Vec<PathElement<(f64, f64)>> {
    let (p, lo, hi) = rate;
    vec![
        PathElement::new(vec![(chart_x, lo), (chart_x, hi)], BLACK.stroke_width(1)),
        PathElement::new(vec![(chart_x - width / 4.0, lo), (chart_x + width / 4.0, lo)], BLACK.stroke_width(1)),
        PathElement::new(vec![(chart_x - width / 4.0, hi), (chart_x + width / 4.0, hi)], BLACK.stroke_width(1)),
        PathElement::new(vec![(chart_x - width / 2.0, p), (chart_x + width / 2.0, p)], colour.stroke_width(1)),
    ]
}

fn temporal_bars(root: &Area<'_>, t: &temporal::TemporalResult) -> Result<(), String> {
    let mut chart = ChartBuilder::on(root)
        .caption("Temporal binding (Table 6): A bound alone (the seed's criterion)", (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.5..2.5, 0.0..105.0)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(3)
        .x_label_formatter(&|x: &f64| {
            let i = (x - 0.5).round();
            if (x - 0.5 - i).abs() < 1e-6 && (0.0..3.0).contains(&i) {
                format!("{}°", 5 * (i as i32 + 1))
            } else {
                String::new()
            }
        })
        .x_desc("separation between persons A and B")
        .y_desc("trials with A bound alone (%)")
        .label_style((FONT, 14))
        .draw()
        .map_err(e)?;
    // The separations under their groups, placed by hand (the mesh's own labels would sit on
    // round numbers, not on the groups).
    for (i, row) in t.rows.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64, 0.0));
        root.draw(&Text::new(format!("{:.0}°", row.separation_deg), (px - 10, py + 8), (FONT, 16).into_font()))
            .map_err(e)?;
    }
    let width = 0.22;
    let names = ["seed (published, 4 trials each)", "seed's binder, our trials", "our gated binder"];
    for (k, name) in names.iter().enumerate() {
        let colour = [SERIES[5], SERIES[1], SERIES[2]][k];
        let mut rects = Vec::new();
        for (i, row) in t.rows.iter().enumerate() {
            let x = i as f64 + (k as f64 - 1.0) * (width + 0.03);
            let p = if k == 0 { temporal::SEED_SUCCESS[i] } else { 100.0 * row.success[k - 1].p };
            rects.push(Rectangle::new([(x - width / 2.0, 0.0), (x + width / 2.0, p)], colour.filled()));
        }
        chart
            .draw_series(rects)
            .map_err(e)?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled()));
        if k > 0 {
            for (i, row) in t.rows.iter().enumerate() {
                let x = i as f64 + (k as f64 - 1.0) * (width + 0.03);
                let r = &row.success[k - 1];
                chart.draw_series(bar(x, width, (100.0 * r.p, 100.0 * r.lo, 100.0 * r.hi), colour)).map_err(e)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(e)?;
    Ok(())
}

fn task_relevance(root: &Area<'_>, t: &task_relevance::TaskRelevanceResult) -> Result<(), String> {
    let top = t
        .rows
        .iter()
        .flat_map(|r| r.boundaries.iter().map(crate::stats::Boundary::value))
        .fold(3.0_f64, f64::max)
        .min(task_relevance::MAX_A_TR)
        + 0.5;
    let mut chart = ChartBuilder::on(root)
        .caption("Task relevance vs incidence (Table 7): boundary a_TR per row", (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.5..5.5, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(5)
        .x_label_formatter(&|x: &f64| format!("row {}", x.round() as i32))
        .x_desc("row of Table 7 (other events: 1, 2, 3, 2, 3 against 1, 1, 1, 2, 2 task-relevant)")
        .y_desc("a_TR")
        .label_style((FONT, 14))
        .draw()
        .map_err(e)?;
    for (i, row) in t.rows.iter().enumerate() {
        let x = i as f64 + 1.0;
        let n = row.boundaries.len().max(1) as f64;
        let dots: Vec<Circle<(f64, f64), i32>> = row
            .boundaries
            .iter()
            .enumerate()
            .map(|(k, b)| Circle::new((x - 0.2 + 0.4 * k as f64 / n, b.value()), 2, SERIES[0].mix(0.6).filled()))
            .collect();
        let s = chart.draw_series(dots).map_err(e)?;
        if i == 0 {
            s.label("ours, one dot per trial").legend(|(x, y)| Circle::new((x + 8, y), 3, SERIES[0].filled()));
        }
        let m = chart
            .draw_series([PathElement::new(
                vec![(x - 0.3, row.median), (x + 0.3, row.median)],
                SERIES[0].stroke_width(3),
            )])
            .map_err(e)?;
        if i == 0 {
            m.label("our median (additive)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], SERIES[0].stroke_width(3)));
        }
        let plus =
            chart.draw_series([Cross::new((x + 0.12, row.median + 1.0), 6, SERIES[5].stroke_width(2))]).map_err(e)?;
        if i == 0 {
            plus.label("additive median + 1").legend(|(x, y)| Cross::new((x + 8, y), 5, SERIES[5].stroke_width(2)));
        }
        let mul = chart
            .draw_series([TriangleMarker::new((x - 0.12, row.median_multiplicative), 6, SERIES[2].filled())])
            .map_err(e)?;
        if i == 0 {
            mul.label("our median (multiplicative)")
                .legend(|(x, y)| TriangleMarker::new((x + 8, y), 5, SERIES[2].filled()));
        }
        let seed = row.spec.seed_a_tr;
        let sd = chart
            .draw_series([Rectangle::new([(x - 0.06, seed - 0.06), (x + 0.06, seed + 0.06)], SERIES[3].filled())])
            .map_err(e)?;
        if i == 0 {
            sd.label("seed").legend(|(x, y)| Rectangle::new([(x + 4, y - 4), (x + 12, y + 4)], SERIES[3].filled()));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(e)?;
    Ok(())
}

fn habituation(root: &Area<'_>, h: &super::habituation::HabituationResult) -> Result<(), String> {
    let (left, right) = root.split_horizontally(700);
    let span = h.series.iter().flat_map(|s| s.newest.last().map(|p| p.0)).fold(1.0, f64::max);
    let mut chart = ChartBuilder::on(&left)
        .caption(format!("Fig. 13: a habitual IR event's salience (median of {} trials)", h.trials), (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..span, 0.0..1.08)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("time since the hand's first event (s)")
        .y_desc("salience of the newest event, I * H")
        .label_style((FONT, 14))
        .draw()
        .map_err(e)?;
    for (i, s) in h.series.iter().enumerate() {
        let colour = if s.b_h.is_some() { SERIES[i % SERIES.len()] } else { BLACK };
        let label = s.b_h.map_or_else(|| "habituation off".to_owned(), |b| format!("b_H = {b}"));
        chart
            .draw_series(LineSeries::new(s.newest.iter().copied(), colour.stroke_width(2)))
            .map_err(e)?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::MiddleRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(e)?;
    let duration = h.series.iter().flat_map(|s| s.focus_salience.last().map(|p| p.0)).fold(1.0, f64::max);
    let top = h.rated().flat_map(|s| s.focus_salience.iter().map(|p| p.1)).fold(1.0, f64::max) * 1.1;
    let mut chart = ChartBuilder::on(&right)
        .caption("Salience at the focus, every live event summed (trial 1)", (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..duration, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("salience of the focus")
        .label_style((FONT, 14))
        .draw()
        .map_err(e)?;
    for (i, s) in h.series.iter().enumerate().filter(|(_, s)| s.b_h.is_some()) {
        let colour = SERIES[i % SERIES.len()];
        chart.draw_series(LineSeries::new(s.focus_salience.iter().copied(), colour.stroke_width(2))).map_err(e)?;
    }
    Ok(())
}

/// A focus-of-attention timeline: one lane per source, the focus as a black line, optional
/// presentation ticks, shaded bands and vertical markers.
#[allow(clippy::too_many_arguments)]
fn timeline(
    area: &Area<'_>,
    title: &str,
    lanes: &[&str],
    duration: f64,
    focus: &Timeline,
    presented: &[(usize, f64)],
    bands: &[(usize, f64, f64)],
    vlines: &[(f64, &str)],
) -> Result<(), String> {
    let n = lanes.len();
    let names: Vec<String> = lanes.iter().map(|s| (*s).to_owned()).collect();
    let label = move |y: &f64| {
        let i = y.round();
        if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
            names[i as usize].clone()
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(110)
        .build_cartesian_2d(0.0..duration, -0.6..(n as f64 - 0.4))
        .map_err(e)?;
    chart
        .configure_mesh()
        .y_labels(n)
        .y_label_formatter(&label)
        .disable_y_mesh()
        .x_desc("time (s)")
        .label_style((FONT, 14))
        .draw()
        .map_err(e)?;
    for &(lane, from, to) in bands {
        let y = lane as f64;
        chart
            .draw_series([Rectangle::new([(from, y - 0.3), (to, y + 0.3)], SERIES[1].mix(0.25).filled())])
            .map_err(e)?;
    }
    for &(lane, t) in presented {
        let y = lane as f64;
        chart
            .draw_series([PathElement::new(vec![(t, y - 0.35), (t, y + 0.35)], SERIES[0].stroke_width(2))])
            .map_err(e)?;
    }
    for &(t, text) in vlines {
        chart
            .draw_series([PathElement::new(vec![(t, -0.6), (t, n as f64 - 0.4)], SERIES[3].mix(0.7).stroke_width(1))])
            .map_err(e)?;
        chart
            .draw_series([Text::new(text.to_owned(), (t + 0.2, n as f64 - 0.55), (FONT, 13).into_font())])
            .map_err(e)?;
    }
    // The focus: horizontal runs on a lane, vertical jumps between lanes, gaps where nothing
    // (or a source outside the lanes) was the focus.
    let mut paths: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut last: Option<f64> = None;
    for (t, source) in &focus.points {
        let lane = source.as_deref().and_then(|s| lanes.iter().position(|l| *l == s)).map(|i| i as f64);
        match (lane, last) {
            (Some(y), Some(prev)) => {
                if (y - prev).abs() > 1e-9 {
                    current.push((*t, prev));
                }
                current.push((*t, y));
            }
            (Some(y), None) => current.push((*t, y)),
            (None, Some(prev)) => {
                current.push((*t, prev));
                paths.push(std::mem::take(&mut current));
            }
            (None, None) => {}
        }
        last = lane;
    }
    if let (Some(prev), Some(&(t, _))) = (last, focus.points.last()) {
        current.push((t, prev));
    }
    paths.push(current);
    for path in paths.into_iter().filter(|p| p.len() > 1) {
        chart.draw_series([PathElement::new(path, BLACK.stroke_width(3))]).map_err(e)?;
    }
    Ok(())
}

fn boundaries(area: &Area<'_>, title: &str, values: &[crate::stats::Boundary], seed: f64) -> Result<(), String> {
    let v: Vec<f64> = values.iter().map(crate::stats::Boundary::value).collect();
    let top = v.iter().copied().fold(seed, f64::max) + 0.5;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..(v.len().max(1) as f64), 0.0..top)
        .map_err(e)?;
    chart.configure_mesh().x_desc("variant").y_desc("boundary a_TR").label_style((FONT, 14)).draw().map_err(e)?;
    chart
        .draw_series(v.iter().enumerate().map(|(i, &b)| Circle::new((i as f64 + 0.5, b), 3, SERIES[0].filled())))
        .map_err(e)?
        .label("ours, per variant")
        .legend(|(x, y)| Circle::new((x + 8, y), 3, SERIES[0].filled()));
    chart
        .draw_series([PathElement::new(vec![(0.0, seed), (v.len().max(1) as f64, seed)], SERIES[3].stroke_width(2))])
        .map_err(e)?
        .label("seed: 1.4")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], SERIES[3].stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(e)?;
    Ok(())
}
