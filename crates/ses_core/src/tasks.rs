//! The task table: tasks live forever; a value of 0 means "not current" (spec 5).

use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

use crate::event::Event;

/// One task: a name, the words that make an event relevant to it, and its weight `a_TR`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// Unique name, e.g. `"look at person"`.
    pub name: String,
    /// An event matches when its spm, sensor, identifier or one of its tags equals one of these.
    pub words: Vec<String>,
    /// Task-relevance weight `a_TR`; 0 means the task is not current.
    pub value: f64,
    /// When the value last changed, seconds (`-inf` before any change; `null` in JSON).
    #[serde(with = "crate::snapshot::never_as_null")]
    pub changed_at: f64,
}

#[derive(Debug, Clone, Default)]
pub(crate) struct TaskTable {
    tasks: Vec<Task>,
    by_name: FxHashMap<String, usize>,
}

impl TaskTable {
    pub(crate) fn tasks(&self) -> &[Task] {
        &self.tasks
    }

    pub(crate) fn index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// Adds a task, or replaces the words of an existing one (keeping its value).
    pub(crate) fn define(&mut self, name: &str, words: Vec<String>) -> usize {
        if let Some(&i) = self.by_name.get(name) {
            self.tasks[i].words = words;
            return i;
        }
        let i = self.tasks.len();
        self.tasks.push(Task { name: name.to_owned(), words, value: 0.0, changed_at: f64::NEG_INFINITY });
        self.by_name.insert(name.to_owned(), i);
        i
    }

    /// Puts back a task as a snapshot recorded it (value and time of its last change
    /// included), replacing one of the same name.
    pub(crate) fn restore(&mut self, task: Task) {
        let i = self.define(&task.name, task.words.clone());
        self.tasks[i] = task;
    }

    pub(crate) fn set_value(&mut self, i: usize, value: f64, t: f64) {
        let task = &mut self.tasks[i];
        if task.value != value {
            task.value = value;
            task.changed_at = t;
        }
    }

    /// `a_TR` of an event: the largest value among current tasks it matches (0 if none).
    pub(crate) fn weight(&self, event: &Event) -> f64 {
        self.tasks()
            .iter()
            .filter(|task| task.value > 0.0 && task.words.iter().any(|w| event.has_word(w)))
            .map(|task| task.value)
            .fold(0.0, f64::max)
    }

    pub(crate) fn get(&self, i: usize) -> &Task {
        &self.tasks[i]
    }
}
