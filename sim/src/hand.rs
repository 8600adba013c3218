//! The hand that holds the body while the stance is loaded (section 4.2): stiff during
//! the push ramp, then let go over the release time with its stiffness falling
//! geometrically from [`HAND_STIFFNESS`] to 1 N/m, then zero. With outside clients it
//! keeps the body on its stand for the whole run.

use crate::physics::Physics;

/// Stiffness of the hand, N/m (30x the legs').
const HAND_STIFFNESS: f64 = 1.0e6;
/// Its angular stiffness per linear stiffness, N·m/rad per N/m.
const HAND_ANGULAR_PER_LINEAR: f64 = 0.1;
/// Inertia used to damp the hand's rotation critically, kg·m².
const HAND_INERTIA: f64 = 0.3;

#[derive(Debug, Clone, Default)]
pub struct Hand {
    /// Never let go.
    pub hold: bool,
    released: bool,
}

impl Hand {
    /// Sets the hand for the step at run time `t` of a stance pushed over `push_ramp` s
    /// and released over `release` s, on a robot of `mass` kg.
    pub fn apply(&mut self, t: f64, push_ramp: f64, release: f64, physics: &mut Physics, mass: f64) {
        let s = if t < push_ramp {
            0.0
        } else if release > 0.0 {
            (t - push_ramp) / release
        } else {
            1.0
        };
        let s = if self.hold { 0.0 } else { s };
        let k = if s >= 1.0 { 0.0 } else { HAND_STIFFNESS * HAND_STIFFNESS.powf(-s) };
        if s > 1.0 && self.released {
            return;
        }
        self.released = s >= 1.0;
        physics.hold_body(k, k * HAND_ANGULAR_PER_LINEAR, mass, HAND_INERTIA);
    }
}
