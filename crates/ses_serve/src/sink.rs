//! Where the service's results stream goes: each line published on `out/<kind>`, and
//! written to `--out` if given.

use std::io::Write;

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
    /// Puts that failed (a session closing).
    pub(crate) failed_puts: u64,
}

impl Sink {
    pub(crate) fn new(session: Session, keys: Keys, file: Option<Box<dyn Write + Send>>) -> Self {
        Self { session, keys, file, pending: Vec::new(), lines: Vec::new(), failed_puts: 0 }
    }

    fn publish(&mut self, line: &[u8]) {
        // Every line starts `{"kind":"<kind>"`.
        let kind = std::str::from_utf8(line)
            .ok()
            .and_then(|l| l.strip_prefix(r#"{"kind":""#))
            .and_then(|rest| rest.split('"').next())
            .unwrap_or("unknown");
        if self.session.put(self.keys.out(kind), line.to_vec()).wait().is_err() {
            self.failed_puts += 1;
        }
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if let Some(file) = &mut self.file {
            file.write_all(buf)?;
        }
        self.pending.extend_from_slice(buf);
        while let Some(end) = self.pending.iter().position(|&b| b == b'\n') {
            let mut line: Vec<u8> = self.pending.drain(..=end).collect();
            line.pop();
            self.lines.push(line);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        for line in std::mem::take(&mut self.lines) {
            self.publish(&line);
        }
        match &mut self.file {
            Some(file) => file.flush(),
            None => Ok(()),
        }
    }
}
