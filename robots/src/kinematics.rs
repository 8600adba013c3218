//! Analytic kinematics of a 3-revolute leg (coxa yaw, femur pitch, tibia pitch), the
//! leg of SiLVIA (dissertation section 3.1).
//!
//! All positions are in the body frame. The Jacobian is taken at the foot's contact
//! point, not at the centre of the foot sphere: the sphere radius adds a lever arm
//! (rapier-notes.md: 2-5 % of the force otherwise).

use crate::RobotError;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// Kinematic parameters of one leg, read from the URDF joint origins.
#[derive(Debug, Clone)]
pub struct LegKinematics {
    pub name: String,
    /// Pose of the coxa joint frame in the body frame (the hip).
    pub hip: Isometry3<f64>,
    /// Sign of each joint axis: coxa about `sign·z`, femur and tibia about `sign·y`.
    pub axis_sign: [f64; 3],
    /// Coxa, femur and tibia lengths, m.
    pub lengths: [f64; 3],
    /// Foot sphere radius, m.
    pub foot_radius: f64,
    /// Joint names and limits `[lower, upper]`, rad.
    pub joint_names: [String; 3],
    pub limits: [[f64; 2]; 3],
    /// Mass (kg) and centre of mass (in the link's own frame, m) of the coxa, femur
    /// and tibia links, from the URDF `<inertial>`s.
    pub link_masses: [f64; 3],
    pub link_coms: [Vector3<f64>; 3],
}

/// Position and axis of each joint, and the foot-sphere centre, in the body frame.
#[derive(Debug, Clone, Copy)]
pub struct LegFrames {
    pub joint_origins: [Point3<f64>; 3],
    pub joint_axes: [Vector3<f64>; 3],
    pub foot_center: Point3<f64>,
    /// Pose of the foot link (the tibia) in the body frame.
    pub foot_link: Isometry3<f64>,
    /// Poses of the coxa, femur and tibia link frames in the body frame.
    pub links: [Isometry3<f64>; 3],
}

impl LegKinematics {
    /// Frames of the joints and the foot centre at joint angles `q` (rad).
    pub fn frames(&self, q: &[f64; 3]) -> LegFrames {
        self.frames_bent(q, &[], &[])
    }

    /// Frames at joint angles `q` with the links' `flexures` bent by `bend` (rad, one
    /// per flexure): beyond a flexure, its link turns about its axis through its point.
    /// `links` are the links' own (near) frames; `foot_link` is the foot's, bent.
    pub fn frames_bent(&self, q: &[f64; 3], flexures: &[crate::Flexure], bend: &[f64]) -> LegFrames {
        let [c, f, t] = self.lengths;
        let z = Vector3::z();
        let y = Vector3::y();
        let far = |segment: usize, link: Isometry3<f64>| -> Isometry3<f64> {
            match flexures.iter().zip(bend).find(|(fl, _)| fl.segment == segment) {
                Some((fl, &b)) => {
                    let turn = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&fl.axis, b));
                    link * Translation3::from(fl.at) * turn * Translation3::from(-fl.at)
                }
                None => link,
            }
        };
        let t1 = self.hip;
        let o1 = t1 * Point3::origin();
        let a1 = t1.rotation * (z * self.axis_sign[0]);
        let r1 = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(z * self.axis_sign[0]), q[0]);
        let l1 = t1 * Isometry3::from_parts(Translation3::identity(), r1);
        let t2 = far(0, l1) * Translation3::new(c, 0.0, 0.0);
        let o2 = t2 * Point3::origin();
        let a2 = t2.rotation * (y * self.axis_sign[1]);
        let r2 = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(y * self.axis_sign[1]), q[1]);
        let l2 = t2 * Isometry3::from_parts(Translation3::identity(), r2);
        let t3 = far(1, l2) * Translation3::new(f, 0.0, 0.0);
        let o3 = t3 * Point3::origin();
        let a3 = t3.rotation * (y * self.axis_sign[2]);
        let r3 = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(y * self.axis_sign[2]), q[2]);
        let l3 = t3 * Isometry3::from_parts(Translation3::identity(), r3);
        let t4 = far(2, l3);
        LegFrames {
            joint_origins: [o1, o2, o3],
            joint_axes: [a1, a2, a3],
            foot_center: t4 * Point3::new(t, 0.0, 0.0),
            foot_link: t4,
            links: [l1, l2, l3],
        }
    }

    /// Forward kinematics: the foot-sphere centre in the body frame, m.
    pub fn foot_center(&self, q: &[f64; 3]) -> Point3<f64> {
        self.frames(q).foot_center
    }

    /// The contact point: the point of the foot sphere in direction `toward_contact`
    /// (a unit vector in the body frame, e.g. minus the wall normal).
    pub fn contact_point(&self, q: &[f64; 3], toward_contact: &Vector3<f64>) -> Point3<f64> {
        self.foot_center(q) + toward_contact.normalize() * self.foot_radius
    }

    /// The 3x3 Jacobian `dp/dq` of the contact point (a material point of the foot
    /// sphere, in direction `toward_contact` from its centre). Column j is
    /// `axis_j × (p − o_j)`; eq 4.2 `δX = J δθ`, and eq 4.3 `τ = Jᵀ f`.
    pub fn contact_jacobian(&self, q: &[f64; 3], toward_contact: &Vector3<f64>) -> Matrix3<f64> {
        let fr = self.frames(q);
        let p = fr.foot_center + toward_contact.normalize() * self.foot_radius;
        let mut j = Matrix3::zeros();
        for k in 0..3 {
            j.set_column(k, &fr.joint_axes[k].cross(&(p - fr.joint_origins[k])));
        }
        j
    }

    /// Centres of mass of the three links in the body frame, m.
    pub fn link_centers_of_mass(&self, q: &[f64; 3]) -> [Point3<f64>; 3] {
        let fr = self.frames(q);
        [0, 1, 2].map(|k| fr.links[k] * Point3::from(self.link_coms[k]))
    }

    /// Generalized gravity force on the leg's joints (N·m) for gravity `g` given in the
    /// body frame (m/s²): `τ_g,j = Σ_{l ≥ j} (a_j × (c_l − o_j)) · m_l g`. The joint
    /// springs must supply `−τ_g` to hold the leg's own weight.
    pub fn gravity_torque(&self, q: &[f64; 3], g: &Vector3<f64>) -> Vector3<f64> {
        let fr = self.frames(q);
        let coms = self.link_centers_of_mass(q);
        Vector3::from_fn(|j, _| {
            (j..3)
                .map(|l| fr.joint_axes[j].cross(&(coms[l] - fr.joint_origins[j])).dot(&(g * self.link_masses[l])))
                .sum()
        })
    }

    /// Inverse kinematics for the foot-sphere centre (body frame, m), knee up.
    pub fn inverse(&self, foot_center: &Point3<f64>) -> Result<[f64; 3], RobotError> {
        let [c, f, t] = self.lengths;
        let p = self.hip.inverse() * foot_center;
        let s = self.axis_sign;
        // Coxa: yaw about s0·z points the leg plane at the target.
        let q0 = s[0] * p.y.atan2(p.x);
        let rho = (p.x * p.x + p.y * p.y).sqrt() - c;
        let down = -p.z;
        let d2 = rho * rho + down * down;
        let dist = d2.sqrt();
        let (min_reach, max_reach) = ((f - t).abs(), f + t);
        if dist > max_reach || dist < min_reach {
            return Err(RobotError::OutOfReach {
                leg: self.name.clone(),
                target: [foot_center.x, foot_center.y, foot_center.z],
                distance: dist,
                min_reach,
                max_reach,
            });
        }
        // Planar two-link, angles measured downward from the leg's horizontal.
        let cos_knee = ((d2 - f * f - t * t) / (2.0 * f * t)).clamp(-1.0, 1.0);
        let knee = cos_knee.acos(); // > 0: tibia below the femur line (knee up)
        let femur = down.atan2(rho) - (t * knee.sin()).atan2(f + t * knee.cos());
        // A rotation by +θ about +y turns x toward −z (downward).
        let q = [q0, s[1] * femur, s[2] * knee];
        for k in 0..3 {
            let [lo, hi] = self.limits[k];
            if q[k] < lo || q[k] > hi {
                return Err(RobotError::JointLimit {
                    leg: self.name.clone(),
                    joint: self.joint_names[k].clone(),
                    angle: q[k],
                    lower: lo,
                    upper: hi,
                });
            }
        }
        Ok(q)
    }

    /// Inverse kinematics for a contact point: the foot touches `contact` with its
    /// sphere surface in direction `toward_contact` from its centre.
    pub fn inverse_contact(&self, contact: &Point3<f64>, toward_contact: &Vector3<f64>) -> Result<[f64; 3], RobotError> {
        self.inverse(&(contact - toward_contact.normalize() * self.foot_radius))
    }

    /// Inverse kinematics for a contact point given in the world: the joint angles that
    /// put the foot on `contact` (world frame), touching it in direction `toward_contact`
    /// (world) from the foot centre, with the body at pose `body` (world from body).
    pub fn reach_in(&self, body: &Isometry3<f64>, contact: &Point3<f64>, toward_contact: &Vector3<f64>) -> Result<[f64; 3], RobotError> {
        let inv = body.inverse();
        self.inverse_contact(&(inv * contact), &(inv.rotation * toward_contact))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> LegKinematics {
        LegKinematics {
            name: "T".into(),
            hip: Isometry3::new(Vector3::new(0.1, 0.2, 0.0), Vector3::z() * 0.7),
            axis_sign: [1.0, 1.0, 1.0],
            lengths: [0.057, 0.195, 0.375],
            foot_radius: 0.015,
            joint_names: ["a".into(), "b".into(), "c".into()],
            limits: [[-3.0, 3.0]; 3],
            link_masses: [0.4, 0.45, 0.25],
            link_coms: [Vector3::new(0.03, 0.0, 0.0), Vector3::new(0.12, 0.0, 0.0), Vector3::new(0.15, 0.0, 0.0)],
        }
    }

    #[test]
    fn straight_leg_reaches_its_full_length() {
        let l = leg();
        let p = l.hip.inverse() * l.foot_center(&[0.0; 3]);
        assert!((p - Point3::new(0.627, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn ik_inverts_fk() {
        let l = leg();
        for q in [[0.2, -0.4, 1.1], [-0.5, 0.3, 0.4], [0.0, -1.0, 2.0]] {
            let p = l.foot_center(&q);
            let q2 = l.inverse(&p).unwrap();
            assert!((l.foot_center(&q2) - p).norm() < 1e-10, "{q:?} -> {q2:?}");
            for k in 0..3 {
                assert!((q[k] - q2[k]).abs() < 1e-9, "{q:?} -> {q2:?}");
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let l = leg();
        let q = [0.3, -0.5, 1.2];
        let d = Vector3::new(0.3, 0.9, -0.2).normalize();
        let j = l.contact_jacobian(&q, &d);
        // The contact point moves as a material point of the tibia.
        let fr0 = l.frames(&q);
        let material = fr0.foot_link.inverse() * (fr0.foot_center + d * l.foot_radius);
        let body_point = |qq: &[f64; 3]| l.frames(qq).foot_link * material;
        let h = 1e-7;
        for k in 0..3 {
            let mut qp = q;
            qp[k] += h;
            let mut qm = q;
            qm[k] -= h;
            let col = (body_point(&qp) - body_point(&qm)) / (2.0 * h);
            assert!((col - j.column(k)).norm() < 1e-5, "column {k}: {col} vs {}", j.column(k));
        }
    }

    #[test]
    fn gravity_torque_is_the_gradient_of_potential_energy() {
        let l = leg();
        let g = Vector3::new(0.0, 0.0, -9.81);
        let potential = |q: &[f64; 3]| -> f64 {
            let c = l.link_centers_of_mass(q);
            (0..3).map(|k| -l.link_masses[k] * g.dot(&c[k].coords)).sum()
        };
        let q = [0.3, -0.6, 1.4];
        let tau = l.gravity_torque(&q, &g);
        let h = 1e-6;
        for j in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let generalized = -(potential(&qp) - potential(&qm)) / (2.0 * h);
            assert!((generalized - tau[j]).abs() < 1e-6, "joint {j}: {generalized} vs {}", tau[j]);
        }
    }

    #[test]
    fn out_of_reach_is_a_clear_error() {
        let l = leg();
        let e = l.inverse(&Point3::new(2.0, 0.0, 0.0)).unwrap_err();
        assert!(matches!(e, RobotError::OutOfReach { .. }));
        assert!(e.to_string().contains("out of reach"), "{e}");
    }

    #[test]
    fn joint_limits_are_checked() {
        let mut l = leg();
        l.limits[2] = [0.0, 0.5];
        let p = l.foot_center(&[0.1, -0.5, 1.5]);
        assert!(matches!(l.inverse(&p).unwrap_err(), RobotError::JointLimit { .. }));
    }

    #[test]
    fn reach_in_is_inverse_kinematics_in_the_body_frame() {
        let l = leg();
        let body = Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.1, -0.2, 0.9));
        let q = [0.2, -0.4, 1.2];
        let toward_body = Vector3::new(0.0, 1.0, 0.0);
        let contact = body * l.contact_point(&q, &toward_body);
        let got = l.reach_in(&body, &contact, &(body.rotation * toward_body)).unwrap();
        for k in 0..3 {
            assert!((got[k] - q[k]).abs() < 1e-9, "joint {k}: {} vs {}", got[k], q[k]);
        }
        // Far from the body, the same world point is out of reach.
        let away = Isometry3::translation(5.0, 0.0, 0.0) * body;
        assert!(matches!(l.reach_in(&away, &contact, &Vector3::y()), Err(RobotError::OutOfReach { .. })));
    }
}
