//! Shared helpers for the testbed's public-API integration tests under `tests/`.

pub use ses_core;
pub use ses_dome;
pub use ses_sim;
