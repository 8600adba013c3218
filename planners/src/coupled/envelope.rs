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

/// The envelopes of a robot's contact limbs: one box a limb (`limbs`), or two or more
/// mutually exclusive modes of boxes (`modes`; section 5.2.4.3: ground and wall).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Envelope {
    pub robot: String,
    /// How it was made ("heuristic", or the learning that fit it).
    pub source: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub limbs: Vec<LimbEnvelope>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<EnvelopeMode>,
}

/// One mode of a multi-mode envelope (section 5.2.4.3): its name (`ground`, `wall`) and
/// a box a limb. P1 puts each limb, at each posture, in one mode's box, a binary a mode.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeMode {
    pub name: String,
    pub limbs: Vec<LimbEnvelope>,
}

/// Per limb (the same legs in the same order in every mode), the smallest box holding
/// its box of every mode: the bounds of its variables whatever the mode.
pub fn hull(modes: &[EnvelopeMode]) -> Vec<LimbEnvelope> {
    let Some(first) = modes.first() else { return Vec::new() };
    let mut out = first.limbs.clone();
    for m in &modes[1..] {
        for (h, l) in out.iter_mut().zip(&m.limbs) {
            for k in 0..3 {
                h.position[0][k] = h.position[0][k].min(l.position[0][k]);
                h.position[1][k] = h.position[1][k].max(l.position[1][k]);
                h.force[0][k] = h.force[0][k].min(l.force[0][k]);
                h.force[1][k] = h.force[1][k].max(l.force[1][k]);
            }
        }
    }
    out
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
