//! The McCormick boxes of the coupled planner (section 5.2.2): per contact limb, bounds
//! on its toe's arm from the body point and on its force, and the heuristic ones of the
//! text's "expert" baseline (section 5.2.3).

use super::CoupledSettings;
use crate::posture::{PostureProblem, PostureSettings};
use nalgebra::Vector3;

/// One limb's McCormick box `B_S` (section 5.2.2), in the start's body frame: its toe's
/// arm from the body point, m, and its contact force, N, each `[lower, upper]` per axis.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbEnvelope {
    pub leg: String,
    pub position: [[f64; 3]; 2],
    pub force: [[f64; 3]; 2],
}

/// The envelopes of a robot's contact limbs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Envelope {
    pub robot: String,
    /// How it was made ("heuristic", or the learning that fit it).
    pub source: String,
    pub limbs: Vec<LimbEnvelope>,
}

/// The heuristic envelope (the text's "expert" baseline, section 5.2.3): each limb's arm
/// within its workspace ball about its nominal place, grown by the turn the rotation
/// bounds allow and by a round's body step (an instant's body is between two rounds'),
/// and its force pressing `[min_normal, max_normal]` along its start surface's normal
/// with at most `max_shear` (default the weight) along each tangent.
pub fn heuristic_envelope(problem: &PostureProblem, ps: &PostureSettings, s: &CoupledSettings, weight: f64, legs: &[String]) -> Vec<LimbEnvelope> {
    let r0t = problem.start.body.rotation.inverse();
    let rot = ps.rotation_max.iter().copied().fold(0.0, f64::max);
    let step = r0t * Vector3::from(ps.body_step);
    let shear = s.max_shear.unwrap_or(weight);
    problem
        .start
        .contacts
        .iter()
        .zip(&problem.nominal)
        .zip(legs)
        .map(|((c, v), leg)| {
            let n = r0t * c.normal;
            let (t1, t2) = crate::friction::tangents(&n);
            let mut position = [[0.0; 3]; 2];
            let mut force = [[0.0; 3]; 2];
            for k in 0..3 {
                let ext = ps.workspace_radius + rot * v.coords.norm() + step[k].abs();
                position[0][k] = v[k] - ext;
                position[1][k] = v[k] + ext;
                let (a, b) = (n[k] * s.min_normal, n[k] * s.max_normal);
                let t = (t1[k].abs() + t2[k].abs()) * shear;
                force[0][k] = a.min(b) - t;
                force[1][k] = a.max(b) + t;
            }
            LimbEnvelope { leg: leg.clone(), position, force }
        })
        .collect()
}
