//! The parts of the `ses` command line that benchmarks and tests use directly.

pub mod recording;
