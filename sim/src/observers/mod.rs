//! What watches a run without touching it: the Rerun recorder ([`record`]), the trace
//! ([`trace`]), progress on a terminal and wall-clock pacing ([`progress`]). Each gets
//! a read-only [`View`] after every step. (The [`crate::metrics::Monitor`], whose
//! verdict can stop a run, is fed by the run itself.)

pub mod progress;
#[cfg(feature = "rerun")]
pub mod record;
pub mod trace;

use crate::metrics::Failure;
use crate::physics::Physics;
use crate::sensors::FootContact;
use crate::servo::Servo;
use crate::tasks::Task;
use crate::options::RunOptions;
use crate::{SimError, Setup};
use nalgebra::Point3;

/// The state of a run after a step, read-only.
pub struct View<'a> {
    pub setup: &'a Setup,
    pub physics: &'a Physics,
    pub servos: &'a [Servo],
    /// Contact and centre of every foot, measured at the end of the last step.
    pub feet: &'a [(FootContact, Point3<f64>)],
    pub task: &'a dyn Task,
    /// The failures so far, first of each kind.
    pub failures: &'a [Failure],
    /// Steps taken.
    pub steps: u64,
    /// The grippers' grasps.
    pub grasping: &'a crate::grasp::Grasping,
}

pub trait Observer {
    /// After every step (and once before the first).
    fn observe(&mut self, view: &View<'_>);
    /// After the last, with the result.
    fn finish(self: Box<Self>, _result: &crate::RunResult) {}
}

/// The observers `options` ask for: the Rerun recorder, pacing, progress on a terminal
/// toward `duration` s.
pub fn asked_for(view: &View<'_>, options: &RunOptions, duration: f64) -> Result<Vec<Box<dyn Observer>>, SimError> {
    let sc = &view.setup.scenario;
    let mut out: Vec<Box<dyn Observer>> = Vec::new();
    if let Some((sink, rate)) = &options.rerun {
        #[cfg(feature = "rerun")]
        {
            let sink = record::Sink::parse(sink).map_err(|e| SimError::field(sc, "--rerun", e))?;
            out.push(Box::new(record::Recorder::new(&sink, *rate, view)?));
        }
        #[cfg(not(feature = "rerun"))]
        {
            let _ = (sink, rate);
            return Err(SimError::field(sc, "--rerun", "this chimney was built without Rerun: build with `--features rerun` (cargo run --release --features rerun -- ...)"));
        }
    }
    if let Some(factor) = options.realtime_factor.or(options.dxl_pty.then_some(1.0)) {
        out.push(Box::new(progress::Pace::new(factor)));
    }
    if options.progress {
        if let Some(p) = progress::Progress::on_terminal(duration) {
            out.push(Box::new(p));
        }
    }
    Ok(out)
}
