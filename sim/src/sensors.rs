//! What the simulator measures: foot contact forces (as a foot force sensor would
//! read them), six-axis force/torque sensors (SCALER's wrists), and the body state (as
//! the IMU and a motion-capture system would).

use crate::convert::to_na;
use crate::physics::{Physics, Touchable};
use nalgebra::{Point3, Vector3};
use rapier3d::prelude::*;
use rapier3d::utils::OrthonormalBasis;
use serde::Serialize;

/// The contact of one foot, summed over everything it touches.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct FootContact {
    /// What the foot touches (the one carrying the largest normal force).
    pub touching: Option<Touchable>,
    /// Total force of the world on the foot, N (world frame).
    pub force: [f64; 3],
    /// Unit contact normal, out of the surface toward the foot.
    pub normal: [f64; 3],
    /// Normal force `nᵀf`, N (>= 0).
    pub normal_force: f64,
    /// Tangential force `|f − (nᵀf) n|`, N.
    pub tangential_force: f64,
    /// Friction coefficient the contact uses.
    pub mu: f64,
}

impl FootContact {
    pub fn in_contact(&self) -> bool {
        self.normal_force > 0.0
    }

    /// Friction used, `μ_c = |f_t| / f_n` (0 without contact).
    pub fn friction_used(&self) -> f64 {
        if self.normal_force > 0.0 {
            self.tangential_force / self.normal_force
        } else {
            0.0
        }
    }

    pub fn force(&self) -> Vector3<f64> {
        Vector3::from(self.force)
    }
}

/// Contact of foot `leg`, from the impulses of the last step. Rapier stores, per contact
/// point, the whole-step normal impulse and the tangent impulses in the solver's tangent
/// basis (built from the normal by `orthonormal_vector`), all applied to collider 1.
pub fn foot_contact(physics: &Physics, leg: usize) -> FootContact {
    collider_contact(physics, physics.robot.feet[leg])
}

/// [`foot_contact`] of any foot collider (another robot's in the world, say).
pub fn collider_contact(physics: &Physics, foot: ColliderHandle) -> FootContact {
    let inv_dt = 1.0 / physics.params.dt as f64;
    let mut force = Vector3::zeros();
    let mut best: Option<(f64, Touchable, Vector3<f64>, f64)> = None;
    for pair in physics.narrow_phase.contact_pairs_with(foot) {
        let Some(rigid) = pair.rigid() else { continue };
        let (other, sign) = if pair.collider1 == foot { (pair.collider2, 1.0) } else { (pair.collider1, -1.0) };
        let Some(what) = physics.touchable(other) else { continue };
        let mut pair_force = Vector3::zeros();
        let mut pair_normal_impulse = 0.0;
        let mut mu = 0.0;
        for m in rigid.solver_manifolds() {
            let n = m.data.normal; // from collider 1 toward collider 2
            let dir1 = -n; // direction of the normal impulse on collider 1
            let t1 = dir1.orthonormal_vector();
            let t2 = dir1.cross(t1);
            let mut on1 = Vector::ZERO;
            for p in &m.points {
                on1 += dir1 * p.data.impulse + t1 * p.data.tangent_impulse.x + t2 * p.data.tangent_impulse.y;
                pair_normal_impulse += p.data.impulse as f64;
            }
            pair_force += to_na(on1) * sign * inv_dt;
            mu = m.data.friction as f64;
        }
        if pair_normal_impulse > 0.0 {
            force += pair_force;
            // The surface normal toward the foot: the manifold normal points from collider 1 to 2.
            let manifold_normal = rigid.solver_manifolds().first().map_or(Vector3::zeros(), |m| to_na(m.data.normal));
            let normal = if pair_force.norm() > 1e-12 { manifold_normal * -sign } else { Vector3::zeros() };
            if best.is_none_or(|b| pair_normal_impulse > b.0) {
                best = Some((pair_normal_impulse, what, normal, mu));
            }
        }
    }
    match best {
        None => FootContact { touching: None, force: [0.0; 3], normal: [0.0; 3], normal_force: 0.0, tangential_force: 0.0, mu: 0.0 },
        Some((_, what, normal, mu)) => {
            let fn_ = force.dot(&normal).max(0.0);
            let ft = (force - normal * force.dot(&normal)).norm();
            FootContact { touching: Some(what), force: force.into(), normal: normal.into(), normal_force: fn_, tangential_force: ft, mu }
        }
    }
}

/// Body state in the world frame.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct BodyState {
    pub position: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub rpy: [f64; 3],
    pub linear_velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
}

pub fn body_state(physics: &Physics) -> BodyState {
    let pose = physics.body_pose();
    let (v, w) = physics.body_velocity();
    let (r, p, y) = pose.rotation.euler_angles();
    BodyState {
        position: pose.translation.vector.into(),
        rpy: [r, p, y],
        linear_velocity: v.into(),
        angular_velocity: w.into(),
    }
}

/// A foot's position for slip tracking: the foot-sphere centre, m.
pub fn foot_position(physics: &Physics, leg: usize) -> Point3<f64> {
    physics.foot_center(leg)
}

/// The IMU's orientation reading: the body's rotation in the world.
pub fn imu(physics: &Physics) -> nalgebra::UnitQuaternion<f64> {
    physics.body_pose().rotation
}

/// A six-axis force/torque reading, in the sensor's axes: N and N·m about its origin.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct Wrench {
    pub force: [f64; 3],
    pub torque: [f64; 3],
}

/// What force/torque sensor `k` (`RobotModel::ft_sensors`) reads after the last step:
/// the wrench the world's contacts, grasps and gravity put on what it carries, about its origin,
/// in its link's axes. Quasi-static: the carried links' inertia is not in it (at rest,
/// the wrench the sensor passes to the limb; moving, short of it by their `m·a`).
pub fn force_torque(physics: &Physics, k: usize) -> Wrench {
    let mount = &physics.robot.ft[k];
    let inv_dt = 1.0 / physics.params.dt as f64;
    let pose = physics.pose_of(mount.body);
    let origin = pose * mount.origin;
    let (mut f, mut tau) = (Vector3::zeros(), Vector3::zeros());
    for &c in &mount.colliders {
        for pair in physics.narrow_phase.contact_pairs_with(c) {
            let Some(rigid) = pair.rigid() else { continue };
            let (other, sign) = if pair.collider1 == c { (pair.collider2, 1.0) } else { (pair.collider1, -1.0) };
            if physics.touchable(other).is_none() {
                continue;
            }
            let at1 = physics.colliders[pair.collider1].position();
            for m in rigid.solver_manifolds() {
                let dir1 = -m.data.normal;
                let t1 = dir1.orthonormal_vector();
                let t2 = dir1.cross(t1);
                for p in &m.points {
                    let on1 = dir1 * p.data.impulse + t1 * p.data.tangent_impulse.x + t2 * p.data.tangent_impulse.y;
                    let force = to_na(on1) * sign * inv_dt;
                    let at = Point3::from(to_na(at1.transform_point(p.local_p1)));
                    f += force;
                    tau += (at - origin).cross(&force);
                }
            }
        }
    }
    // A grasp's pin on a carried link: its force at its point.
    for pin in physics.pins.iter().filter(|p| mount.bodies.contains(&p.body)) {
        let force = physics.pin_force(pin);
        f += force;
        tau += (physics.pose_of(pin.body) * pin.local - origin).cross(&force);
    }
    let g = Vector3::new(0.0, 0.0, -physics.gravity);
    for &b in &mount.bodies {
        let body = &physics.bodies[b];
        let weight = g * body.mass() as f64;
        let com = Point3::from(to_na(body.center_of_mass()));
        f += weight;
        tau += (com - origin).cross(&weight);
    }
    let inv = pose.rotation.inverse();
    Wrench { force: (inv * f).into(), torque: (inv * tau).into() }
}

/// What a controller's sensors read after a step (`Task::sense`): the body IMU
/// (orientation, and angular velocity in the body frame) and each force/torque sensor.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Readings {
    pub imu: nalgebra::UnitQuaternion<f64>,
    pub angular_velocity: [f64; 3],
    pub force_torque: Vec<Wrench>,
}

/// The readings after the last step, the IMU as `imu` reads it.
pub fn readings(physics: &Physics, imu: nalgebra::UnitQuaternion<f64>) -> Readings {
    let w = physics.body_pose().rotation.inverse() * physics.body_velocity().1;
    Readings { imu, angular_velocity: w.into(), force_torque: (0..physics.robot.ft.len()).map(|k| force_torque(physics, k)).collect() }
}
