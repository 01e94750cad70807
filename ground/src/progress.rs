//! Progress of a long job: an indicatif bar when stderr is a terminal,
//! otherwise a plain log line at every 10 %.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

pub struct Progress {
    bar: Option<ProgressBar>,
    label: String,
    len: u64,
    pos: u64,
    next_log: u64,
    logged_at: u64,
}

impl Progress {
    pub fn new(len: u64, label: &str) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = ProgressBar::new(len);
            if let Ok(style) =
                ProgressStyle::with_template("{prefix:>24} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}")
            {
                b.set_style(style.progress_chars("=> "));
            }
            b.set_prefix(label.to_string());
            b
        });
        Self { bar, label: label.to_string(), len: len.max(1), pos: 0, next_log: 0, logged_at: u64::MAX }
    }

    pub fn inc(&mut self, n: u64) {
        self.pos += n;
        match &self.bar {
            Some(b) => b.inc(n),
            None => {
                if self.pos >= self.next_log {
                    eprintln!(
                        "{}: {}/{} ({:.0} %)",
                        self.label,
                        self.pos,
                        self.len,
                        100.0 * self.pos as f64 / self.len as f64
                    );
                    self.next_log = self.pos + self.len.div_ceil(10);
                    self.logged_at = self.pos;
                }
            }
        }
    }

    pub fn finish(self) {
        if let Some(b) = self.bar {
            b.finish_and_clear();
        } else if self.logged_at != self.pos {
            eprintln!("{}: done ({}/{})", self.label, self.pos, self.len);
        }
    }
}
