//! Property test (issue 23): the scenario the generator builds, written as TOML by
//! `Scenario::to_toml` and parsed, is the same scenario, for any seed, with and without the
//! robot, with faults and without (their NaN and infinite readings included); and the text
//! `ses generate` prints is that TOML. `ses batch --grid` rewrites scenarios this way, so
//! whatever the generator can produce must survive it.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use ses_sim::robustness::{GenerateOptions, generate, generate_value};
use ses_sim::scenario::Scenario;

fn isac() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/isac.urdf")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn generate_write_parse_gives_the_same_scenario(seed in any::<u64>(), robot in any::<bool>(), faults in any::<bool>()) {
        let options = GenerateOptions { robot_urdf: robot.then(isac), faults, ..GenerateOptions::default() };
        let (value, _) = generate_value(seed, &options);
        let generated = generate(seed, &options);
        let written = value.to_toml();
        prop_assert!(generated.text.ends_with(&written), "seed {}: the text is not the value's TOML", seed);
        let parsed = Scenario::parse(&generated.text, &value.path)
            .map_err(|e| TestCaseError::fail(format!("seed {seed}: the generated text does not parse: {e}\n{written}")))?;
        // Faults put NaN into some events (a corrupted reading), and NaN != NaN: such a
        // scenario is compared by its text, which is a fixed point; every other one as a value.
        if written.contains("nan") {
            prop_assert_eq!(parsed.to_toml(), written, "seed {}", seed);
        } else {
            prop_assert_eq!(parsed, value, "seed {}", seed);
        }
    }
}
