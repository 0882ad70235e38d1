//! `ses dome --frequency N [--json]`.

use anyhow::anyhow;
use ses_dome::Dome;

use crate::Failure;

/// Arguments of `ses dome`.
#[derive(Debug, clap::Args)]
pub struct DomeArgs {
    /// Subdivision frequency N (1..=256); the SES default is 14 (1962 nodes).
    #[arg(long, short = 'n', default_value_t = 14)]
    frequency: u32,
    /// Print the statistics as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &DomeArgs) -> Result<(), Failure> {
    let dome = Dome::new(args.frequency).map_err(|e| Failure::BadInput(anyhow!("--frequency: {e}")))?;
    let stats = dome.stats();
    if args.json {
        let text = serde_json::to_string_pretty(&stats).map_err(|e| Failure::Run(e.into()))?;
        outln!("{text}");
        return Ok(());
    }
    outln!("geodesic dome, frequency {}", stats.frequency);
    outln!(
        "  nodes  {:>8}  ({} with five neighbours, {} with six)",
        stats.nodes,
        stats.five_neighbour_nodes,
        stats.six_neighbour_nodes
    );
    outln!("  edges  {:>8}", stats.edges);
    outln!("  faces  {:>8}", stats.faces);
    outln!("  rings  {:>8}  (i = 0..{})", stats.rings, stats.rings - 1);
    outln!(
        "  edge angle (great circle)  min {:.3}  mean {:.3}  max {:.3} deg",
        stats.edge_min_deg,
        stats.edge_mean_deg,
        stats.edge_max_deg
    );
    outln!(
        "  edge length in (az, el), away from the poles  min {:.3}  max {:.3} deg",
        stats.edge_min_azel_deg,
        stats.edge_max_azel_deg
    );
    Ok(())
}
