//! Progress of a batch run on stderr, per study: a redrawn bar with the study's ETA on a
//! terminal, otherwise a line at every tenth of a study's units (and at its end).

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

/// Progress of every study with pending units.
pub struct Progress {
    tty: bool,
    state: Mutex<Vec<StudyProgress>>,
}

struct StudyProgress {
    name: &'static str,
    total: usize,
    done: usize,
    started: Option<Instant>,
    last_decile: usize,
}

impl Progress {
    /// `totals`: per study, its name and how many of its units will run.
    pub fn new(totals: &[(&'static str, usize)]) -> Progress {
        let state = totals
            .iter()
            .filter(|(_, total)| *total > 0)
            .map(|&(name, total)| StudyProgress {
                name,
                total,
                done: 0,
                started: None,
                last_decile: 0,
            })
            .collect();
        Progress {
            tty: std::io::stderr().is_terminal(),
            state: Mutex::new(state),
        }
    }

    fn with(&self, study: &str, f: impl FnOnce(&mut StudyProgress)) {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(s) = state.iter_mut().find(|s| s.name == study) {
            f(s);
        }
    }

    /// A unit of `study` starts.
    pub fn start(&self, study: &str) {
        self.with(study, |s| {
            s.started.get_or_insert_with(Instant::now);
        });
    }

    /// A unit of `study` is done.
    pub fn tick(&self, study: &str) {
        let tty = self.tty;
        self.with(study, |s| {
            s.done += 1;
            let elapsed = s.started.map_or(0.0, |t| t.elapsed().as_secs_f64());
            let eta = elapsed / s.done as f64 * (s.total - s.done) as f64;
            if tty {
                let width = 30;
                let filled = width * s.done / s.total.max(1);
                eprint!(
                    "\r{:<18} [{}{}] {}/{}  {elapsed:.0} s, ETA {eta:.0} s      ",
                    s.name,
                    "#".repeat(filled),
                    "-".repeat(width - filled),
                    s.done,
                    s.total
                );
                if s.done == s.total {
                    eprintln!();
                }
            } else {
                let decile = 10 * s.done / s.total.max(1);
                if decile > s.last_decile || s.done == s.total {
                    s.last_decile = decile;
                    eprintln!(
                        "progress: {} {}/{} units, {elapsed:.0} s, ETA {eta:.0} s",
                        s.name, s.done, s.total
                    );
                }
            }
        });
    }
}
