//! Where the service's results stream goes: each line published on `out/<kind>`, and
//! written to `--out` if given.
//!
//! Each `out/<kind>` key is declared to the session once (`declare_keyexpr`) before its first
//! line: Zenoh then keeps the key's route (who subscribes to it) in its routing tables and
//! recomputes it only when a subscription changes, where a put on an undeclared key matched
//! the key against every subscription again (the larger part of a line's cost).

use std::collections::HashMap;
use std::io::Write;

use zenoh::key_expr::KeyExpr;
use zenoh::{Session, Wait};

use crate::keys::Keys;

/// A `Write` that cuts the stream into lines and publishes each on `out/<kind>`.
pub(crate) struct Sink {
    session: Session,
    keys: Keys,
    file: Option<Box<dyn Write + Send>>,
    pending: Vec<u8>,
    /// Complete lines not published yet: published at `flush`, so that a service publishes
    /// only what its journal holds.
    lines: Vec<Vec<u8>>,
    /// The declared `out/<kind>` key of each kind published so far.
    declared: HashMap<String, KeyExpr<'static>>,
    /// Puts that failed (a session closing).
    pub(crate) failed_puts: u64,
}

impl Sink {
    pub(crate) fn new(session: Session, keys: Keys, file: Option<Box<dyn Write + Send>>) -> Self {
        Self { session, keys, file, pending: Vec::new(), lines: Vec::new(), declared: HashMap::new(), failed_puts: 0 }
    }

    fn publish(&mut self, line: Vec<u8>) {
        // Every line starts `{"kind":"<kind>"`.
        let kind = std::str::from_utf8(&line)
            .ok()
            .and_then(|l| l.strip_prefix(r#"{"kind":""#))
            .and_then(|rest| rest.split('"').next())
            .unwrap_or("unknown");
        let key = match self.declared.get(kind) {
            Some(key) => key.clone(),
            None => {
                let out = self.keys.out(kind);
                // A key that cannot be declared (a session closing) is put by name.
                let key = match self.session.declare_keyexpr(out.clone()).wait() {
                    Ok(key) => key,
                    Err(_) => match KeyExpr::try_from(out) {
                        Ok(key) => key,
                        Err(_) => {
                            self.failed_puts += 1;
                            return;
                        }
                    },
                };
                self.declared.insert(kind.to_owned(), key.clone());
                key
            }
        };
        if self.session.put(key, line).wait().is_err() {
            self.failed_puts += 1;
        }
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if let Some(file) = &mut self.file {
            file.write_all(buf)?;
        }
        let mut rest = buf;
        while let Some(end) = rest.iter().position(|&b| b == b'\n') {
            let mut line = std::mem::take(&mut self.pending);
            line.extend_from_slice(&rest[..end]);
            self.lines.push(line);
            rest = &rest[end + 1..];
        }
        self.pending.extend_from_slice(rest);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        for line in std::mem::take(&mut self.lines) {
            self.publish(line);
        }
        match &mut self.file {
            Some(file) => file.flush(),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a test fails loudly on purpose
mod tests {
    use super::*;

    /// Lines are cut at every newline, whatever the writes' boundaries.
    #[test]
    fn lines_are_cut_across_writes() {
        let mut config = zenoh::Config::default();
        config.insert_json5("mode", r#""peer""#).unwrap();
        config.insert_json5("listen/endpoints", "[]").unwrap();
        config.insert_json5("scouting/multicast/enabled", "false").unwrap();
        let session = zenoh::open(config).wait().unwrap();
        let mut sink = Sink::new(session, Keys::new("t"), None);
        sink.write_all(b"{\"kind\":\"a\"}\n{\"kind\":").unwrap();
        sink.write_all(b"\"b\"}\n{\"kind\":\"c\"").unwrap();
        assert_eq!(sink.lines, vec![b"{\"kind\":\"a\"}".to_vec(), b"{\"kind\":\"b\"}".to_vec()]);
        sink.write_all(b"}\n").unwrap();
        assert_eq!(sink.lines.len(), 3);
        assert_eq!(sink.pending, Vec::<u8>::new());
        sink.flush().unwrap();
        assert_eq!(sink.failed_puts, 0);
        assert_eq!(sink.declared.len(), 3, "one declared key per kind");
    }
}
