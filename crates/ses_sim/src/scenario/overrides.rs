//! A scenario written back as TOML, and changed field by field: the parameter points of a
//! sweep (`ses batch --grid`, the Python package's `Scenario.with_values`) are the base
//! scenario with some values replaced, checked exactly as a file would be.

use super::{Part, RawScenario, Scenario, ScenarioError};

impl Scenario {
    /// The scenario as scenario-file TOML, every default written out: parsing it again (with
    /// the same [`Scenario::path`], so relative paths resolve the same) gives an equal scenario.
    #[must_use]
    pub fn to_toml(&self) -> String {
        // Serialising plain data to TOML fails only on what TOML cannot hold: a path that is
        // not UTF-8 (a scenario parsed from a file never has one); an empty string would then
        // fail to parse and say so, rather than panic.
        toml::to_string(&Written {
            scenario: &self.scenario,
            ses: &self.ses,
            binding: &self.binding,
            robot: self.robot.as_ref(),
            source: &self.sources,
            task: &self.tasks,
            event: &self.events,
        })
        .unwrap_or_default()
    }

    fn raw(&self) -> RawScenario {
        RawScenario {
            scenario: self.scenario.clone(),
            ses: self.ses.clone(),
            binding: self.binding.clone(),
            robot: self.robot.clone(),
            source: self.sources.clone(),
            task: self.tasks.clone(),
            event: self.events.clone(),
        }
    }

    /// The scenario with the fields at `key`s set to the values, then validated as a file
    /// would be. A key is a dotted field path as errors name them: `binding.t_b`,
    /// `ses.frequency`, `source[0].speed`, `task[1].change[0].value`. A missing table on the
    /// way is created (`robot.head.controller` on a scenario without `[robot.head]`); a
    /// missing array element is an error.
    ///
    /// # Errors
    /// [`ScenarioError::Value`] naming the key: a path that does not lead to a field, or a
    /// value the scenario refuses (wrong type, out of range, unknown field).
    pub fn with_values<'a>(
        &self,
        values: impl IntoIterator<Item = (&'a str, &'a toml::Value)>,
    ) -> Result<Self, ScenarioError> {
        let invalid = |field: &str, message: String| ScenarioError::Value {
            path: self.path.clone(),
            field: field.to_owned(),
            message,
        };
        let mut root = toml::Value::try_from(self.raw()).map_err(|e| invalid("", e.to_string()))?;
        let mut keys = Vec::new();
        for (key, value) in values {
            set(&mut root, key, value.clone()).map_err(|message| invalid(key, message))?;
            keys.push(key);
        }
        let text = toml::to_string(&root).map_err(|e| invalid("", e.to_string()))?;
        Self::parse(&text, &self.path).map_err(|e| match e {
            // The line and column are in generated text nobody sees: name the keys instead.
            ScenarioError::Invalid { field, message, .. } => match field.strip_suffix(": ") {
                Some(field) => invalid(field, message),
                None => invalid(&keys.join(", "), message),
            },
            other => other,
        })
    }
}

/// A scenario as written: the file's sections in its order, an empty list left out (TOML
/// would put `source = []` above `[scenario]`). Not `RawScenario` with `skip_serializing_if`:
/// schemars would then drop the lists' `default: []` from the published schema.
#[derive(serde::Serialize)]
struct Written<'a> {
    scenario: &'a super::ScenarioSection,
    ses: &'a ses_core::SesOptions,
    binding: &'a ses_core::BindingOptions,
    #[serde(skip_serializing_if = "Option::is_none")]
    robot: Option<&'a super::RobotSpec>,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    source: &'a [super::SourceSpec],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    task: &'a [super::TaskSpec],
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    event: &'a [super::ReplayEvent],
}

/// The parts of a dotted key, `a.b[2].c` -> `a`, `b`, 2, `c`.
fn parts(key: &str) -> Result<Vec<Part<'_>>, String> {
    let mut parts = Vec::new();
    for piece in key.split('.') {
        let (name, rest) = piece.split_once('[').map_or((piece, None), |(k, r)| (k, Some(r)));
        if name.is_empty() {
            return Err(format!("`{key}` has an empty field name: expected a dotted path like `binding.t_b`"));
        }
        parts.push(Part::Key(name));
        if let Some(rest) = rest {
            for index in rest.split('[') {
                let index = index
                    .strip_suffix(']')
                    .and_then(|i| i.parse().ok())
                    .ok_or_else(|| format!("`{key}`: `[{index}` is not an index: expected `[0]`, `[1]`, ..."))?;
                parts.push(Part::Index(index));
            }
        }
    }
    Ok(parts)
}

fn set(root: &mut toml::Value, key: &str, value: toml::Value) -> Result<(), String> {
    let parts = parts(key)?;
    let mut here = root;
    let mut walked = String::new();
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        here = match (*part, here) {
            (Part::Key(name), toml::Value::Table(table)) => {
                if !walked.is_empty() {
                    walked.push('.');
                }
                walked.push_str(name);
                if last {
                    table.insert(name.to_owned(), value);
                    return Ok(());
                }
                let next_is_index = matches!(parts[i + 1], Part::Index(_));
                if !table.contains_key(name) && next_is_index {
                    return Err(format!("`{walked}` is not in the scenario: there is no element to index"));
                }
                table.entry(name).or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            (Part::Index(index), toml::Value::Array(array)) => {
                let len = array.len();
                walked.push_str(&format!("[{index}]"));
                let element =
                    array.get_mut(index).ok_or_else(|| format!("`{walked}` is past the end: it has {len} elements"))?;
                if last {
                    *element = value;
                    return Ok(());
                }
                element
            }
            (Part::Key(name), other) => {
                return Err(format!("`{walked}` is a {}, not a table: it has no field `{name}`", other.type_str()));
            }
            (Part::Index(index), other) => {
                return Err(format!("`{walked}` is a {}, not a list: it has no element [{index}]", other.type_str()));
            }
        };
    }
    Err(format!("`{key}` is empty: expected a dotted path like `binding.t_b`"))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn scenario(name: &str) -> Scenario {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name);
        Scenario::load(&path).expect("a shipped scenario loads")
    }

    #[test]
    fn every_shipped_scenario_survives_to_toml_and_back() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut n = 0;
        let mut paths = Vec::new();
        for folder in [dir.clone(), dir.join("experiments")] {
            for entry in std::fs::read_dir(&folder).expect("the scenario folders exist") {
                paths.push(entry.expect("a directory entry").path());
            }
        }
        for path in paths.iter().filter(|p| p.extension().is_some_and(|e| e == "toml")) {
            let original = Scenario::load(path).expect("a shipped scenario loads");
            let again = Scenario::parse(&original.to_toml(), path)
                .unwrap_or_else(|e| panic!("{}: to_toml does not parse again: {e}", path.display()));
            assert_eq!(again, original, "{}", path.display());
            n += 1;
        }
        assert!(n >= 10, "only {n} scenarios found");
    }

    #[test]
    fn values_replace_fields_and_are_checked() {
        let base = scenario("demo.toml");
        let t_b = toml::Value::Float(1.25);
        let changed = base.with_values([("binding.t_b", &t_b)]).expect("a valid value");
        assert!((changed.binding.t_b - 1.25).abs() < f64::EPSILON);
        assert_eq!(changed.ses, base.ses, "nothing else changes");
        let face = toml::Value::String("lee".into());
        let renamed = base.with_values([("source[0].face", &face)]).expect("a source's face");
        assert_eq!(renamed.sources[0].face.as_deref(), Some("lee"));
        let speed = toml::Value::Float(0.5);

        let negative = toml::Value::Float(-1.0);
        let err = base.with_values([("binding.t_b", &negative)]).expect_err("t_b < 0 is refused").to_string();
        assert!(err.contains("binding.t_b"), "{err}");
        let text = toml::Value::String("soon".into());
        let err = base.with_values([("scenario.duration", &text)]).expect_err("a string duration").to_string();
        assert!(err.contains("scenario.duration"), "{err}");
        let err = base.with_values([("binding.t_bee", &t_b)]).expect_err("a misspelt field").to_string();
        assert!(err.contains("t_bee") && err.contains("did you mean `t_b`"), "{err}");
        let err = base.with_values([("source[99].speed", &speed)]).expect_err("no such source").to_string();
        assert!(err.contains("past the end"), "{err}");
        let err = base.with_values([("scenario.name.x", &speed)]).expect_err("into a string").to_string();
        assert!(err.contains("not a table"), "{err}");
        let err = base.with_values([("binding..t_b", &t_b)]).expect_err("an empty part").to_string();
        assert!(err.contains("empty field name"), "{err}");
    }
}
