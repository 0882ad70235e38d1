//! The scenario files' JSON Schema (`ses schema`, issue 24) against the files themselves:
//! every scenario we ship validates, and a misspelt field, a wrong type or an unknown enum
//! value does not, as the parser refuses them too. Validated with the `jsonschema` crate.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};

use ses_sim::scenario::{Scenario, json_schema};

fn scenario_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    for dir in [
        root.join("scenarios"),
        root.join("scenarios/experiments"),
        root.join("scenarios/robots"),
        root.join("tests/golden"),
    ] {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// A TOML document as the JSON value a validator reads.
fn as_json(text: &str) -> serde_json::Value {
    let value: toml::Value = toml::from_str(text).unwrap();
    serde_json::to_value(value).unwrap()
}

fn errors(validator: &jsonschema::Validator, text: &str) -> Vec<String> {
    validator.iter_errors(&as_json(text)).map(|e| format!("{} at {}", e, e.instance_path())).collect()
}

#[test]
fn every_scenario_we_ship_validates_against_the_schema() {
    let schema = json_schema();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let files = scenario_files();
    assert!(files.len() >= 12, "{} files", files.len());
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        Scenario::parse(&text, path).unwrap();
        let errors = errors(&validator, &text);
        assert!(errors.is_empty(), "{}: {errors:#?}", path.display());
    }
}

#[test]
fn what_the_parser_refuses_by_name_the_schema_refuses_too() {
    let schema = json_schema();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let base = "[scenario]\nname = \"x\"\nduration = 5.0\nseed = 1\n\n[ses]\nfrequency = 14\n\n\
                [[event]]\nt = 1.0\nspm = \"ir\"\nsensor = \"ir\"\naz = 10.0\n";
    assert!(errors(&validator, base).is_empty(), "{:?}", errors(&validator, base));
    for (bad, what) in [
        (base.replace("frequency = 14", "frequncy = 14"), "a misspelt [ses] field"),
        (base.replace("az = 10.0", "az = 10.0\nazimuth = 3.0"), "an unknown [[event]] field"),
        (base.replace("duration = 5.0", "duration = \"five\""), "a string for a number"),
        (base.replace("frequency = 14", "frequency = 14\ndecay = \"cubic\""), "an unknown decay"),
        (base.replace("frequency = 14", "frequency = 0"), "a frequency out of range"),
        (format!("{base}\n[robot]\nurdf = \"r.urdf\"\nmode = \"flying\"\n"), "an unknown robot mode"),
    ] {
        let errors = errors(&validator, &bad);
        assert!(!errors.is_empty(), "{what} passed the schema");
        assert!(Scenario::parse(&bad, Path::new("bad.toml")).is_err(), "{what} passed the parser");
    }
}

#[test]
fn the_schema_describes_the_fields_with_their_docs() {
    let schema = json_schema();
    let text = serde_json::to_string(&schema).unwrap();
    assert!(text.contains("\"title\":\"SES testbed scenario file\""));
    // Doc comments become descriptions (what an editor shows on hover).
    assert!(text.contains("Age limit"), "field docs in the schema");
    assert!(text.contains("\"additionalProperties\":false"), "unknown fields are refused");
}

/// `schemas/scenario.schema.json` (what editors are pointed at, `.taplo.toml`) is the schema
/// `ses schema` prints.
#[test]
fn the_schema_file_in_the_repository_is_current() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../schemas/scenario.schema.json");
    let stored: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(
        stored == json_schema(),
        "schemas/scenario.schema.json is out of date: run `ses schema > schemas/scenario.schema.json`"
    );
}
