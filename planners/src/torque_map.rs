//! A leg's joint torques as a linear map of its foot's force at one posture (eq 4.3,
//! `τ = Jᵀf + τ_g`): what a planner that does not track the posture's joints writes its
//! torque limits with, about a reference posture.

use nalgebra::{Isometry3, Point3, Vector3};
use robots::RobotModel;

/// `τ = Jᵀf + τ_g` of one leg (world axes), and its joints' limits, N·m.
#[derive(Debug, Clone)]
pub struct TorqueMap {
    pub jacobian: nalgebra::Matrix3xX<f64>,
    pub gravity: Vec<f64>,
    pub limit: Vec<f64>,
}

impl TorqueMap {
    /// Leg `leg`'s map with the body at `body` and its foot at `point` (world), pressing
    /// along `toward`, under gravity `g` (m/s², world −z); `None` where the leg does not
    /// reach the point.
    pub fn at(robot: &RobotModel, leg: usize, body: &Isometry3<f64>, point: &Point3<f64>, toward: &Vector3<f64>, g: f64) -> Option<TorqueMap> {
        let l = &robot.legs[leg];
        let r = body.rotation;
        let q = l.kinematics.reach_in(body, point, toward).ok()?;
        let jb = l.kinematics.contact_jacobian(&q, &(r.inverse() * toward));
        Some(TorqueMap {
            jacobian: r.to_rotation_matrix().matrix() * jb,
            gravity: l.kinematics.gravity_torque(&q, &(r.inverse() * Vector3::new(0.0, 0.0, -g))).iter().copied().collect(),
            limit: l.joints.iter().map(|&j| robot.joints[j].law.torque_max).collect(),
        })
    }

    /// Joint `k`'s torque as terms over the force's world components `f` and a constant.
    pub fn joint(&self, k: usize, f: &[usize; 3]) -> (Vec<(usize, f64)>, f64) {
        ((0..3).map(|l| (f[l], self.jacobian[(l, k)])).collect(), self.gravity[k])
    }
}
