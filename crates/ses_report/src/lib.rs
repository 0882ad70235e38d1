//! Reproduces the seed dissertation's experiments on the Sensory Ego-Sphere and scores them against ground truth: tables, plots and a report.

pub mod plot;
