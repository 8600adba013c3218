//! The trace in the result: body state, foot forces and joint torques at a fixed rate of
//! simulated time.

use super::{Observer, View};
use crate::result::TraceSample;
use crate::sensors;

pub struct Trace {
    /// Steps between samples (0: no trace).
    every: u64,
    pub samples: Vec<TraceSample>,
}

impl Trace {
    /// A sample every `1/rate` s of steps of `dt` s (`rate` 0: none).
    pub fn new(rate: f64, dt: f64) -> Self {
        let every = if rate > 0.0 { ((1.0 / rate) / dt).round().max(1.0) as u64 } else { 0 };
        Trace { every, samples: Vec::new() }
    }
}

impl Observer for Trace {
    fn observe(&mut self, view: &View<'_>) {
        if self.every == 0 || !view.steps.is_multiple_of(self.every) {
            return;
        }
        let feet: Vec<_> = (0..view.setup.robot.legs.len()).map(|i| sensors::foot_contact(view.physics, i)).collect();
        self.samples.push(TraceSample {
            time: view.physics.time,
            body: sensors::body_state(view.physics),
            foot_normal_force: feet.iter().map(|c| c.normal_force).collect(),
            foot_tangential_force: feet.iter().map(|c| c.tangential_force).collect(),
            joint_torque: view.servos.iter().map(|s| s.torque()).collect(),
        });
    }
}
