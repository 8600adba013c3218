//! How a body joint moves what hangs from it (robot.toml `body_joints`): per unit of its
//! angle, the velocity of each point of a leg's mount or of a body part, its mimics
//! following. The planners hold a body joint rigid at its angle (the legs' kinematics are
//! folded at it); its servo is a spring all the same, so the stance preloads it by the
//! load it carries ([`RobotModel::body_joint_loads`]), the way each leg's servos are
//! commanded past their footholds (eq 4.3-4.5 with the body joint's virtual work):
//! `Q_b = Σ_legs fᵀ ∂p/∂θ_b + Σ_masses m gᵀ ∂c/∂θ_b`, the goal `θ_b − Q_b / k_b`.

use crate::model::RobotModel;
use nalgebra::{Point3, Vector3};

/// The motion of a rigid part per unit angle of a body joint (body frame): a point `p`
/// of it moves at `ω × (p − origin) + velocity`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartMotion {
    pub omega: Vector3<f64>,
    pub origin: Point3<f64>,
    pub velocity: Vector3<f64>,
}

impl PartMotion {
    /// How fast point `p` of the part moves per unit angle, m/rad.
    pub fn of(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.omega.cross(&(p - self.origin)) + self.velocity
    }
}

/// What one body joint moves: each leg's mount (`None`: the leg does not hang from it)
/// and each of `RobotModel::body_parts`.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyJointMotion {
    pub legs: Vec<Option<PartMotion>>,
    pub parts: Vec<Option<PartMotion>>,
}

impl RobotModel {
    /// The generalized force on each body joint (per `body_joints`), N·m (N for a
    /// sliding one): from the forces on the feet, `(leg, point, force)` in the body
    /// frame, the legs at joint angles `q` (per `joints`), and gravity `g_body` (body
    /// frame, m/s²) on the legs and the body parts. Its servo holds it at its angle with
    /// its goal `−Q / k` from it.
    pub fn body_joint_loads(&self, q: &[f64], feet: &[(usize, Point3<f64>, Vector3<f64>)], g_body: &Vector3<f64>) -> Vec<f64> {
        self.body_joint_motion
            .iter()
            .map(|motion| {
                let mut load = 0.0;
                for (leg, p, f) in feet {
                    if let Some(m) = motion.legs[*leg] {
                        load += f.dot(&m.of(p));
                    }
                }
                for (leg, m) in self.legs.iter().zip(&motion.legs) {
                    let Some(m) = m else { continue };
                    let ql: Vec<f64> = leg.joints.iter().map(|&j| q[j]).collect();
                    for (mass, c) in leg.kinematics.mass_points(&ql) {
                        load += mass * g_body.dot(&m.of(&c));
                    }
                }
                for ((mass, c), m) in self.body_parts.iter().zip(&motion.parts) {
                    if let Some(m) = m {
                        load += mass * g_body.dot(&m.of(c));
                    }
                }
                load
            })
            .collect()
    }
}
