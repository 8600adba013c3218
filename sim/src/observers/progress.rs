//! The wall clock's observers, kept out of the loop: progress on a terminal, and pacing
//! against real time (for outside clients on the buses).

use super::{Observer, View};
use std::time::{Duration, Instant};

/// `t = … / … s` on stderr about twice a second.
pub struct Progress {
    duration: f64,
    started: Instant,
    last_report: Instant,
    time: f64,
}

impl Progress {
    /// Progress toward `duration` s of simulated time, if stderr is a terminal.
    pub fn on_terminal(duration: f64) -> Option<Self> {
        std::io::IsTerminal::is_terminal(&std::io::stderr()).then(|| {
            let now = Instant::now();
            Progress { duration, started: now, last_report: now, time: 0.0 }
        })
    }
}

impl Observer for Progress {
    fn observe(&mut self, view: &View<'_>) {
        self.time = view.physics.time;
        if self.last_report.elapsed().as_secs_f64() > 0.5 {
            self.last_report = Instant::now();
            eprint!("\r  t = {:.2} / {:.2} s", self.time, self.duration);
        }
    }

    fn finish(self: Box<Self>, _result: &crate::RunResult) {
        if self.started.elapsed().as_secs_f64() > 0.5 {
            eprintln!("\r  t = {:.2} / {:.2} s", self.time, self.duration);
        }
    }
}

/// Sleeps so that simulated time runs `factor` times as fast as the wall clock.
pub struct Pace {
    factor: f64,
    started: Instant,
}

impl Pace {
    pub fn new(factor: f64) -> Self {
        Pace { factor, started: Instant::now() }
    }
}

impl Observer for Pace {
    fn observe(&mut self, view: &View<'_>) {
        let due = view.physics.time / self.factor;
        let now = self.started.elapsed().as_secs_f64();
        if due > now {
            std::thread::sleep(Duration::from_secs_f64(due - now));
        }
    }
}
