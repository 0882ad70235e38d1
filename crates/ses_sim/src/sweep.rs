//! Sweeps: a scenario over a parameter grid and many seeds, cut into deterministic shards so
//! that the trials of one sweep can run as the tasks of a cluster job array (Slurm's
//! `SLURM_ARRAY_TASK_ID`, a Kubernetes Indexed Job's `JOB_COMPLETION_INDEX`) and be merged
//! afterwards into what one machine would have printed.
//!
//! A grid file names scenario fields and the values each takes; the sweep runs every
//! combination for every seed:
//!
//! ```toml
//! [grid]
//! "binding.t_b" = [1.0, 2.0, 3.0]
//! "ses.max_edges" = [1, 2]
//! ```
//!
//! # Example
//! ```
//! use ses_sim::sweep::{Grid, Shard, trials};
//!
//! let grid = Grid::parse("[grid]\n\"binding.t_b\" = [1.0, 2.0]\n", "grid.toml".as_ref())?;
//! let all = trials(grid.points().len(), &[0, 1, 2]);
//! assert_eq!(all.len(), 6);
//! let shard: Shard = "1/4".parse()?;
//! assert_eq!(shard.select(&all).iter().map(|t| t.index).collect::<Vec<_>>(), [1, 5]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};

use crate::scenario::{Scenario, ScenarioError};

/// Most points a grid may have (the product of its axes' lengths).
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// Why a grid file or a shard was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The grid file cannot be read.
    #[error("{path}: cannot read the grid: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The grid file is not a valid grid.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A grid point is not a valid scenario.
    #[error("grid point {point} ({values}): {reason}")]
    Point {
        /// The point's index.
        point: usize,
        /// Its values, `key = value, ...`.
        values: String,
        /// What the scenario said.
        reason: ScenarioError,
    },
    /// A shard that is not `I/N` with `0 <= I < N`.
    #[error(
        "shard `{0}`: expected I/N with whole numbers 0 <= I < N (I counts from 0, as SLURM_ARRAY_TASK_ID from --array=0-N-1 and JOB_COMPLETION_INDEX do)"
    )]
    Shard(String),
}

/// A parameter grid: scenario fields and the values each takes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Grid {
    /// Each axis: a dotted scenario field (see [`Scenario::with_values`]) and its values, in
    /// the key order of the file's `[grid]` table (alphabetical).
    pub axes: Vec<(String, Vec<toml::Value>)>,
}

/// One point of a grid: a value for every axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Its index in [`Grid::points`].
    pub index: usize,
    /// `(field, value)` for every axis.
    pub values: Vec<(String, toml::Value)>,
}

impl Point {
    /// The values as `key = value, ...` (empty for the grid without axes).
    #[must_use]
    pub fn label(&self) -> String {
        self.values.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ")
    }

    /// `base` with this point's values.
    ///
    /// # Errors
    /// [`SweepError::Point`] when the scenario refuses a value.
    pub fn apply(&self, base: &Scenario) -> Result<Scenario, SweepError> {
        base.with_values(self.values.iter().map(|(k, v)| (k.as_str(), v))).map_err(|reason| SweepError::Point {
            point: self.index,
            values: self.label(),
            reason,
        })
    }
}

impl Grid {
    /// Reads a grid file.
    ///
    /// # Errors
    /// [`SweepError`] naming the file and the key.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SweepError::Io { path: path.to_owned(), message: e.to_string() })?;
        Self::parse(&text, path)
    }

    /// Parses grid text; `path` names it in errors.
    ///
    /// # Errors
    /// [`SweepError::Invalid`]: bad TOML, keys other than `[grid]`, an axis that is not a
    /// non-empty list, or more than [`MAX_GRID_POINTS`] points.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SweepError> {
        let invalid = |message: String| SweepError::Invalid { path: path.to_owned(), message };
        let mut table: toml::Table = toml::from_str(text).map_err(|e| invalid(e.to_string().trim_end().to_owned()))?;
        let grid = table
            .remove("grid")
            .ok_or_else(|| invalid("no [grid] table: expected `[grid]` with `\"field\" = [values]` lines".into()))?;
        if let Some(other) = table.keys().next() {
            return Err(invalid(format!("unknown key `{other}`: a grid file holds only the [grid] table")));
        }
        let toml::Value::Table(grid) = grid else {
            return Err(invalid("`grid` is not a table: expected `[grid]` with `\"field\" = [values]` lines".into()));
        };
        let mut axes = Vec::with_capacity(grid.len());
        let mut points: usize = 1;
        for (key, values) in grid {
            let toml::Value::Array(values) = values else {
                // `binding.t_b = [...]` unquoted is a table `binding` holding `t_b`.
                let hint = match values.as_table().and_then(|t| t.keys().next()) {
                    Some(inner) => format!(" (a dotted field is one quoted key: \"{key}.{inner}\" = [...])"),
                    None => String::new(),
                };
                return Err(invalid(format!(
                    "grid.\"{key}\" is not a list (found {}): expected a list of values{hint}",
                    values.type_str()
                )));
            };
            if values.is_empty() {
                return Err(invalid(format!("grid.\"{key}\" is empty: expected at least one value")));
            }
            points = points.saturating_mul(values.len());
            axes.push((key, values));
        }
        if points > MAX_GRID_POINTS {
            return Err(invalid(format!("the grid has {points} points: at most {MAX_GRID_POINTS} are allowed")));
        }
        Ok(Self { axes })
    }

    /// Every combination of the axes' values, the last axis changing fastest; one point
    /// without values for a grid without axes.
    #[must_use]
    pub fn points(&self) -> Vec<Point> {
        let count: usize = self.axes.iter().map(|(_, v)| v.len()).product();
        (0..count)
            .map(|index| {
                let mut rest = index;
                let mut values = vec![(String::new(), toml::Value::Boolean(false)); self.axes.len()];
                for (slot, (key, axis)) in values.iter_mut().zip(&self.axes).rev() {
                    *slot = (key.clone(), axis[rest % axis.len()].clone());
                    rest /= axis.len();
                }
                Point { index, values }
            })
            .collect()
    }

    /// Every point applied to `base`, checked before anything runs.
    ///
    /// # Errors
    /// The first point the scenario refuses.
    pub fn scenarios(&self, base: &Scenario) -> Result<Vec<Scenario>, SweepError> {
        self.points().iter().map(|p| p.apply(base)).collect()
    }
}

/// One run of a sweep: a grid point and a seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Trial {
    /// Its index in [`trials`]' list.
    pub index: usize,
    /// The grid point.
    pub point: usize,
    /// The seed.
    pub seed: u64,
}

/// Every trial of a sweep over `points` grid points and `seeds`, point by point, the seeds in
/// the given order within each.
#[must_use]
pub fn trials(points: usize, seeds: &[u64]) -> Vec<Trial> {
    (0..points)
        .flat_map(|point| seeds.iter().map(move |&seed| (point, seed)))
        .enumerate()
        .map(|(index, (point, seed))| Trial { index, point, seed })
        .collect()
}

/// The `index`-th of `count` deterministic slices of a sweep's trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// Which slice, from 0.
    pub index: u32,
    /// How many slices.
    pub count: u32,
}

impl Default for Shard {
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl Shard {
    /// The trials of this shard: every `count`-th, starting at the `index`-th, so that costly
    /// grid points spread over the shards. The shards of one sweep are disjoint and together
    /// hold every trial.
    #[must_use]
    pub fn select(&self, trials: &[Trial]) -> Vec<Trial> {
        trials.iter().copied().skip(self.index as usize).step_by(self.count.max(1) as usize).collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = SweepError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || SweepError::Shard(s.to_owned());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_disjoint_and_cover_every_trial() {
        for points in [1, 3, 7] {
            let seeds: Vec<u64> = (10..23).collect();
            let all = trials(points, &seeds);
            assert_eq!(all.len(), points * seeds.len());
            for count in [1, 2, 5, 64, 200] {
                let mut seen: Vec<Trial> = (0..count).flat_map(|index| Shard { index, count }.select(&all)).collect();
                seen.sort();
                assert_eq!(seen, all, "{count} shards over {points} points");
            }
        }
    }

    #[test]
    fn points_are_the_product_last_axis_fastest() {
        let grid = Grid::parse("[grid]\na = [1, 2]\nb = [\"x\", \"y\", \"z\"]\n", Path::new("g.toml")).expect("valid");
        let labels: Vec<String> = grid.points().iter().map(Point::label).collect();
        assert_eq!(labels[0], "a = 1, b = \"x\"");
        assert_eq!(labels[1], "a = 1, b = \"y\"");
        assert_eq!(labels[3], "a = 2, b = \"x\"");
        assert_eq!(labels.len(), 6);
        assert_eq!(Grid::default().points().len(), 1, "no axes: the base scenario alone");
    }

    #[test]
    fn bad_grids_and_shards_are_named() {
        let err = |text: &str| Grid::parse(text, Path::new("g.toml")).expect_err(text).to_string();
        assert!(err("a = [1]").contains("unknown key `a`") || err("a = [1]").contains("no [grid]"));
        assert!(err("[grid]\na = 1\n").contains("grid.\"a\" is not a list (found integer)"));
        assert!(err("[grid]\nbinding.t_b = [1.0]\n").contains("\"binding.t_b\" = [...]"), "unquoted dotted key");
        assert!(err("[grid]\na = []\n").contains("is empty"));
        assert!(err("[grid]\na = [1\n").starts_with("g.toml: "));
        assert!(err("[grid]\na = [1]\n[other]\n").contains("unknown key `other`"));
        for bad in ["", "3", "4/4", "-1/4", "1/0", "a/b", "1/2/3"] {
            let e = bad.parse::<Shard>().expect_err(bad).to_string();
            assert!(e.contains("expected I/N"), "{e}");
        }
        assert_eq!("3/4".parse::<Shard>().expect("valid"), Shard { index: 3, count: 4 });
    }
}
