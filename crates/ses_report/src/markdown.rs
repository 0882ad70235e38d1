//! `report.md`.

use crate::experiments::Report;

/// The report as Markdown.
pub(crate) fn render(report: &Report) -> String {
    format!("# Report\n\n{report:?}\n")
}
