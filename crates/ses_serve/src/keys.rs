//! The service's key expressions (`shared/spec/INTERFACES.md`).

/// The key space of one robot's SES: `ses/<robot>/...`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    prefix: String,
}

impl Keys {
    /// The keys of the SES named `robot`.
    #[must_use]
    pub fn new(robot: &str) -> Self {
        Self { prefix: format!("ses/{robot}") }
    }

    /// `ses/<robot>/event/**`: what SPMs put (the SPM is the key's last chunk).
    #[must_use]
    pub fn events(&self) -> String {
        format!("{}/event/**", self.prefix)
    }

    /// `ses/<robot>/task/*`.
    #[must_use]
    pub fn tasks(&self) -> String {
        format!("{}/task/*", self.prefix)
    }

    /// `ses/<robot>/clock`: under `--clock events`, `{"t": x}` moves the clock without an
    /// event (the end of a replay, a quiet spell).
    #[must_use]
    pub fn clock(&self) -> String {
        format!("{}/clock", self.prefix)
    }

    /// `ses/<robot>/out/<kind>`: the results stream, a line a put.
    #[must_use]
    pub fn out(&self, kind: &str) -> String {
        format!("{}/out/{kind}", self.prefix)
    }

    /// `ses/<robot>/query` (queryable).
    #[must_use]
    pub fn query(&self) -> String {
        format!("{}/query", self.prefix)
    }

    /// `ses/<robot>/focus` (queryable).
    #[must_use]
    pub fn focus(&self) -> String {
        format!("{}/focus", self.prefix)
    }

    /// `ses/<robot>/spm/*`: the SPMs' liveliness tokens.
    #[must_use]
    pub fn spms(&self) -> String {
        format!("{}/spm/*", self.prefix)
    }

    /// The last chunk of a key: the SPM of `event/<spm>`, the task of `task/<name>`.
    #[must_use]
    pub fn last_chunk(key: &str) -> &str {
        key.rsplit('/').next().unwrap_or(key)
    }
}
