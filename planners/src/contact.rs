//! A posture as the planners see it: the body pose and the feet in contact, each on a
//! contact surface of the world (point, normal, μ). From it, the compliance model's
//! inputs: joint angles by inverse kinematics, contact Jacobians, limb stiffnesses, and
//! the gravity load.

use crate::compliance::{gravity_load, limb_stiffness_with_structure, FootCompliance};
use nalgebra::{DVector, Isometry3, Matrix3xX, Point3, Vector3, Vector6};
use crate::PlannerError;
use robots::{RobotError, RobotModel};
use worlds::{ContactSurface, World};

/// One foot in contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Index into `RobotModel::legs`.
    pub leg: usize,
    /// Contact point on the surface, world frame, m.
    pub point: Point3<f64>,
    /// Unit normal of the surface, out of it toward the robot.
    pub normal: Vector3<f64>,
    pub mu: f64,
    /// The shear a gripper grasping here may count on (eq 3.2's `f_g`: the cautious
    /// bound of its adhesion, `planners::grasp`), N; 0 for a foot that only pushes.
    pub adhesion: f64,
    /// The pull off the surface a gripper grasping here holds (a pinching gripper's
    /// normal adhesion, `robots::gripper::GripperSpec::pull_off`), N; 0 for a foot or a
    /// shear-only spine gripper.
    pub pull_off: f64,
}

/// The body pose and the feet in contact; legs not in contact rest at `Leg::rest`.
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    pub body: Isometry3<f64>,
    pub contacts: Vec<Contact>,
}

/// The surface of `surfaces` holding `point` (within `tolerance` of its plane and inside
/// its polygon), preferring the nearest plane.
pub fn surface_at<'a>(surfaces: &'a [ContactSurface], point: &Point3<f64>, tolerance: f64) -> Option<&'a ContactSurface> {
    surfaces
        .iter()
        .filter_map(|s| {
            let d = (point - s.polygon[0]).dot(&s.normal);
            if d.abs() > tolerance {
                return None;
            }
            let p = point - s.normal * d;
            let n = s.polygon.len();
            let inside = (0..n).all(|i| {
                let (a, b) = (s.polygon[i], s.polygon[(i + 1) % n]);
                (b - a).cross(&(p - a)).dot(&s.normal) >= -1e-9
            });
            inside.then_some((d.abs(), s))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, s)| s)
}

impl Contact {
    /// The contact of leg `leg` at `point`, with the normal and μ of the world's surface there.
    pub fn on(world: &World, leg: usize, point: Point3<f64>) -> Result<Self, PlannerError> {
        let surfaces = world.contact_surfaces();
        let tolerance = 1e-3;
        let s = surface_at(&surfaces, &point, tolerance)
            .ok_or(PlannerError::NoSurface { point: point.into(), tolerance })?;
        Ok(Contact { leg, point, normal: s.normal, mu: s.mu, adhesion: 0.0, pull_off: 0.0 })
    }
}

/// The compliance model's view of a posture.
#[derive(Debug, Clone)]
pub struct PostureModel {
    /// Joint angles, per `RobotModel::joints`, rad.
    pub q: Vec<f64>,
    /// Per contact (same order as `Posture::contacts`).
    pub feet: Vec<FootCompliance>,
    /// Contact Jacobians `J_i` in world axes (`τ_i = J_iᵀ f_i`, eq 4.3).
    pub jacobians: Vec<Matrix3xX<f64>>,
    /// Torque limit of each contact leg's joints, N·m.
    pub torque_max: Vec<Vec<f64>>,
    /// Generalized gravity force on each contact leg's joints (its own weight), N·m:
    /// the servos deliver `−(Jᵀf + τ_g)`.
    pub gravity_torques: Vec<DVector<f64>>,
    /// Gravity on the whole robot at its centre of mass, `[F_tot; M_tot]` about the body origin.
    pub load: Vector6<f64>,
    /// Centre of mass relative to the body origin, world axes, m.
    pub com: Vector3<f64>,
}

impl Posture {
    /// Joint angles: inverse kinematics for the contact legs (foot sphere touching its
    /// point), the rest pose for the others.
    pub fn joint_angles(&self, robot: &RobotModel) -> Result<Vec<f64>, RobotError> {
        let mut q = vec![0.0; robot.joints.len()];
        for leg in &robot.legs {
            for (&j, r) in leg.joints.iter().zip(&leg.rest) {
                q[j] = *r;
            }
        }
        for c in &self.contacts {
            let leg = &robot.legs[c.leg];
            let ql = leg.kinematics.reach_in(&self.body, &c.point, &-c.normal)?;
            for (&j, v) in leg.joints.iter().zip(&ql) {
                q[j] = *v;
            }
        }
        Ok(q)
    }

    /// Builds the compliance model at this posture under gravity `g` (m/s², downward).
    pub fn model(&self, robot: &RobotModel, g: f64) -> Result<PostureModel, PlannerError> {
        self.model_at(robot, g, None)
    }

    /// As [`Posture::model`], with the feet commanded to `commanded` (body frame, one per
    /// contact): a leg of more than three joints then takes the posture its springs
    /// settle in at its contact point ([`settled_angles`]), not the inverse kinematics'
    /// choice among the postures that reach it.
    pub fn model_at(&self, robot: &RobotModel, g: f64, commanded: Option<&[Point3<f64>]>) -> Result<PostureModel, PlannerError> {
        let q = self.joint_angles(robot)?;
        self.model_with(robot, g, commanded, q)
    }

    /// Joint angles with each contact leg's foot *rolled* from `from` (this posture's
    /// contacts at another body pose): the material point of each foot that touched at
    /// `from` held on its contact point (friction holds it; the sphere rolls, its centre
    /// moving `r·Δφ` as the foot turns by `Δφ`), not the foot's centre held above it.
    /// To first order in the body's motion this is the rolling sphere. A stiff leg
    /// hardly turns its foot; a soft one with a large foot does: SCALER's 2 cm feet
    /// roll 0.1 mm as it stands, a tenth of its sag (tests/suite/scaler.rs).
    pub fn rolled_angles(&self, robot: &RobotModel, from: &Posture) -> Result<Vec<f64>, RobotError> {
        let reference = from.joint_angles(robot)?;
        let mut q = reference.clone();
        for (c, c0) in self.contacts.iter().zip(&from.contacts) {
            let leg = &robot.legs[c.leg];
            let q0 = robot.leg_angles(c.leg, &reference);
            let at = leg.kinematics.material_contact_point(&q0, &(from.body.rotation.inverse() * -c0.normal));
            let ql = leg.kinematics.inverse_point(&(self.body.inverse() * c.point), &at, &q0)?;
            for (&j, v) in leg.joints.iter().zip(&ql) {
                q[j] = *v;
            }
        }
        Ok(q)
    }

    /// As [`Posture::model_at`], at joint angles `q` (per `RobotModel::joints`).
    pub fn model_with(&self, robot: &RobotModel, g: f64, commanded: Option<&[Point3<f64>]>, mut q: Vec<f64>) -> Result<PostureModel, PlannerError> {
        if let Some(commanded) = commanded {
            let g_body = self.body.rotation.inverse() * Vector3::new(0.0, 0.0, -g);
            for (c, cmd) in self.contacts.iter().zip(commanded) {
                let leg = &robot.legs[c.leg];
                if leg.joints.len() <= 3 {
                    continue;
                }
                let toward = self.body.rotation.inverse() * -c.normal;
                let q_cmd = leg.kinematics.inverse_contact(cmd, &toward)?;
                let settled = settled_angles(robot, c.leg, &robot.leg_angles(c.leg, &q), &q_cmd, &toward, &g_body);
                for (&j, v) in leg.joints.iter().zip(settled) {
                    q[j] = v;
                }
            }
        }
        let rot = self.body.rotation.to_rotation_matrix();
        let g_body = self.body.rotation.inverse() * Vector3::new(0.0, 0.0, -g);
        let mut feet = Vec::new();
        let mut jacobians = Vec::new();
        let mut torque_max = Vec::new();
        let mut gravity_torques = Vec::new();
        for c in &self.contacts {
            let leg = &robot.legs[c.leg];
            if leg.joints.len() < 3 {
                return Err(PlannerError::TooFewJoints { leg: leg.name.clone(), joints: leg.joints.len() });
            }
            let ql = robot.leg_angles(c.leg, &q);
            let toward = self.body.rotation.inverse() * -c.normal;
            let j_body = leg.kinematics.contact_jacobian(&ql, &toward);
            let k = robot.leg_joint_stiffness(c.leg);
            let flex = flexure_springs(leg, &ql, &toward);
            let k_body = limb_stiffness_with_structure(&j_body, &k, &flex).ok_or_else(|| PlannerError::Singular { leg: leg.name.clone() })?;
            let j_world = rot * j_body;
            let k_world = rot * k_body * rot.transpose();
            // The leg's weight deflects its joints by k⁻¹τ_g, which moves the foot by J k⁻¹ τ_g,
            // and its flexures by τ_g,f / k_f, which moves it by j_f τ_g,f / k_f.
            let tau_g = leg.kinematics.gravity_torque(&ql, &g_body);
            let sag = &j_world * DVector::from_fn(k.len(), |i, _| tau_g[i] / k[i]) + rot * flexure_sag(leg, &ql, &toward, &g_body);
            feet.push(FootCompliance {
                position: c.point.coords - self.body.translation.vector,
                stiffness: k_world,
                weight_offset: k_world * sag,
            });
            jacobians.push(j_world);
            gravity_torques.push(tau_g);
            torque_max.push(leg.joints.iter().map(|&j| robot.joints[j].law.torque_max).collect());
        }
        let com = rot * robot.center_of_mass(&q).coords;
        let load = gravity_load(robot.total_mass, &com, g);
        Ok(PostureModel { q, feet, jacobians, torque_max, gravity_torques, load, com })
    }
}

/// Each flexure of `leg` as a virtual spring at the contact point: its Jacobian column
/// (body frame) and stiffness.
fn flexure_springs(leg: &robots::Leg, q: &[f64], toward: &Vector3<f64>) -> Vec<(Vector3<f64>, f64)> {
    let cols = leg.kinematics.flexure_jacobian(q, toward, &leg.flexures);
    cols.into_iter().zip(&leg.flexures).map(|(j, f)| (j, f.stiffness)).collect()
}

/// How far the leg's weight moves its contact point by bending its flexures, body frame.
fn flexure_sag(leg: &robots::Leg, q: &[f64], toward: &Vector3<f64>, g_body: &Vector3<f64>) -> Vector3<f64> {
    let tau = leg.kinematics.flexure_gravity_torque(q, g_body, &leg.flexures);
    flexure_springs(leg, q, toward).iter().zip(tau).map(|((j, k), t)| j * (t / k)).sum()
}

/// Moves a body pose by a small deflection `[δd, δθ]` (translation, then rotation about
/// the body origin by the rotation vector δθ in world axes).
pub fn deflect(body: &Isometry3<f64>, deflection: &Vector6<f64>) -> Isometry3<f64> {
    let d = deflection.fixed_rows::<3>(0).into_owned();
    let w = deflection.fixed_rows::<3>(3).into_owned();
    Isometry3::from_parts(
        nalgebra::Translation3::from(body.translation.vector + d),
        nalgebra::UnitQuaternion::from_scaled_axis(w) * body.rotation,
    )
}

/// The static equilibrium of a braced posture: where the body settles and what each foot
/// pushes, for feet commanded to `commanded` (contact points in the body frame, one per
/// contact) while the walls hold them at their contact points.
#[derive(Debug, Clone)]
pub struct Equilibrium {
    /// Where the body settles.
    pub body: Isometry3<f64>,
    /// The wall's force on each contact foot, N.
    pub forces: Vec<Vector3<f64>>,
    /// The model at the settled body pose.
    pub model: PostureModel,
    /// Newton iterations taken, and the final force/moment residual (N, N·m).
    pub iterations: usize,
    pub residual: f64,
}

impl Posture {
    /// This posture with the body at `body`.
    pub fn with_body(&self, body: Isometry3<f64>) -> Posture {
        Posture { body, contacts: self.contacts.clone() }
    }

    /// The wall's force on each contact foot with the body at this pose and the feet
    /// commanded to `commanded` (body frame), without linearizing: each leg's joints sit
    /// where the foot touches its point, and its springs give
    /// `f = J(θ)⁻ᵀ (k (θ − θ_cmd) − τ_g(θ))` (eq 4.3-4.5 with the leg's weight).
    pub fn foot_forces(&self, robot: &RobotModel, model: &PostureModel, commanded: &[Point3<f64>], g: f64) -> Result<Vec<Vector3<f64>>, PlannerError> {
        let rot = self.body.rotation;
        let g_body = rot.inverse() * Vector3::new(0.0, 0.0, -g);
        let mut out = Vec::with_capacity(self.contacts.len());
        for (c, cmd) in self.contacts.iter().zip(commanded) {
            let leg = &robot.legs[c.leg];
            let toward = rot.inverse() * -c.normal;
            let q_cmd = leg.kinematics.inverse_contact(cmd, &toward)?;
            let q = settled_angles(robot, c.leg, &robot.leg_angles(c.leg, &model.q), &q_cmd, &toward, &g_body);
            let j = leg.kinematics.contact_jacobian(&q, &toward);
            let k = robot.leg_joint_stiffness(c.leg);
            let tau_g = leg.kinematics.gravity_torque(&q, &g_body);
            let tau = DVector::from_fn(k.len(), |i, _| k[i] * (q[i] - q_cmd[i]) - tau_g[i]);
            let mut f = robots::force_from_torques(&j, &tau).ok_or_else(|| PlannerError::Singular { leg: leg.name.clone() })?;
            if !leg.flexures.is_empty() {
                f = flexed_force(robot, c.leg, &q, &q_cmd, &toward, &g_body, f)?;
            }
            out.push(rot * f);
        }
        Ok(out)
    }

    /// The exact static equilibrium (eq 4.15-4.16) with nonlinear leg forces, found by
    /// Newton's method with the whole-body stiffness `A` (eq 4.18) as the Jacobian. The
    /// dissertation's single linearization (`compliance::solve`) is 8 % off in total push
    /// for a braced SiLVIA, whose body rises 2.5 cm under a 2 cm push; this is within
    /// 0.5 % per foot of the simulator (tests/suite/compliance.rs). The feet roll as the body
    /// moves from this posture ([`Posture::rolled_angles`]).
    pub fn equilibrium(&self, robot: &RobotModel, commanded: &[Point3<f64>], g: f64) -> Result<Equilibrium, PlannerError> {
        const MAX_ITERATIONS: usize = 20;
        const TOLERANCE: f64 = 1e-6; // N and N·m
        let mut posture = self.clone();
        for it in 0.. {
            let q = posture.rolled_angles(robot, self)?;
            let model = posture.model_with(robot, g, Some(commanded), q)?;
            let forces = posture.foot_forces(robot, &model, commanded, g)?;
            let mut residual = model.load;
            for (f, foot) in forces.iter().zip(&model.feet) {
                let m = foot.position.cross(f);
                residual += Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
            }
            let r = residual.norm();
            if r < TOLERANCE || it == MAX_ITERATIONS {
                return Ok(Equilibrium { body: posture.body, forces, model, iterations: it, residual: r });
            }
            let a = crate::compliance::whole_body_stiffness(&model.feet);
            let step = a.lu().solve(&residual).ok_or(PlannerError::Singular { leg: "(whole body)".into() })?;
            posture = posture.with_body(deflect(&posture.body, &step));
        }
        unreachable!("the loop returns")
    }
}

/// The force `f` (body frame) on a leg with flexures whose contact point is held where
/// the joints `q` put it with straight links, its servos commanded to `q_cmd`. The
/// flexures bend by `b_f = (j_fᵀf + τ_g,f) / k_f`; the joints take the angles θ that
/// reach the contact with the links so bent, and `f = J(θ, b)⁻ᵀ(k(θ − θ_cmd) − τ_g)`
/// (eq 4.3-4.5 on the bent leg; the weights' torques at straight links: the legs' weight
/// is small beside a brace's push). A fixed point, contracting by about the structure's
/// share of the compliance each iteration; `f0` is the straight-link force.
#[allow(clippy::too_many_arguments)]
fn flexed_force(robot: &RobotModel, leg_index: usize, q: &[f64], q_cmd: &[f64], toward: &Vector3<f64>, g_body: &Vector3<f64>, f0: Vector3<f64>) -> Result<Vector3<f64>, PlannerError> {
    let leg = &robot.legs[leg_index];
    let (kin, flex) = (&leg.kinematics, &leg.flexures);
    let k = robot.leg_joint_stiffness(leg_index);
    let center = kin.foot_center(q);
    let tau_f = kin.flexure_gravity_torque(q, g_body, flex);
    let tau_g = kin.gravity_torque(q, g_body);
    let singular = || PlannerError::Singular { leg: leg.name.clone() };
    let (mut f, mut theta, mut bend) = (f0, q.to_vec(), vec![0.0; flex.len()]);
    for _ in 0..200 {
        let (_, cols) = kin.bent_jacobian(&theta, toward, flex, &bend);
        bend = robots::Flexure::bends(flex, &cols, &tau_f, &f);
        theta = kin.inverse_bent(&center, flex, &bend, &theta).ok_or_else(singular)?;
        let (j, _) = kin.bent_jacobian(&theta, toward, flex, &bend);
        let tau = DVector::from_fn(k.len(), |i, _| k[i] * (theta[i] - q_cmd[i]) - tau_g[i]);
        let next = robots::force_from_torques(&j, &tau).ok_or_else(singular)?;
        let step = (next - f).norm();
        f = next;
        if step < 1e-10 * (1.0 + f.norm()) {
            break;
        }
    }
    Ok(f)
}


/// The posture a leg of more than three joints settles in with its contact point held
/// where `q` puts it and its servos commanded to `q_cmd`: among the postures that reach
/// the point, the one whose spring torques `k(θ − θ_cmd) − τ_g` are `Jᵀf` for some force
/// (eq 4.3-4.5; what is left over would turn the leg in its null space). Newton's method
/// in the null space, `(P k P + I − P) Δθ = −P r` with `P = I − J⁺J`, then the contact
/// point put back. A leg of three joints or fewer has `q` alone.
pub fn settled_angles(robot: &RobotModel, leg: usize, q: &[f64], q_cmd: &[f64], toward: &Vector3<f64>, g_body: &Vector3<f64>) -> Vec<f64> {
    let kin = &robot.legs[leg].kinematics;
    let n = q.len();
    if n <= 3 {
        return q.to_vec();
    }
    let k = robot.leg_joint_stiffness(leg);
    let target = kin.contact_point(q, toward);
    let mut theta = q.to_vec();
    for _ in 0..50 {
        let j = kin.contact_jacobian(&theta, toward);
        let Ok(pinv) = j.clone().pseudo_inverse(1e-12) else { break };
        let p = nalgebra::DMatrix::identity(n, n) - &pinv * &j;
        let tau_g = kin.gravity_torque(&theta, g_body);
        let r = DVector::from_fn(n, |i, _| k[i] * (theta[i] - q_cmd[i]) - tau_g[i]);
        let kd = nalgebra::DMatrix::from_diagonal(&DVector::from_column_slice(&k));
        let a = &p * kd * &p + (nalgebra::DMatrix::identity(n, n) - &p);
        let Some(step) = a.lu().solve(&(-(&p * &r))) else { break };
        for (v, d) in theta.iter_mut().zip(step.iter()) {
            *v += d;
        }
        // Back onto the contact point.
        for _ in 0..3 {
            let miss = target - kin.contact_point(&theta, toward);
            let Ok(pinv) = kin.contact_jacobian(&theta, toward).pseudo_inverse(1e-12) else { break };
            for (v, d) in theta.iter_mut().zip((pinv * miss).iter()) {
                *v += d;
            }
        }
        if step.norm() < 1e-12 {
            break;
        }
    }
    theta
}
