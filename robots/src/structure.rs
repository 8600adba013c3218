//! Structure compliance: the links are not rigid. Section 4.3 of the dissertation
//! gauges the structure's share of a SiLVIA limb's compliance at about 30 %. chimney
//! models it as the virtual joint method does (eq 4.7's form, extended by virtual
//! springs for the links): a link may carry a *flexure*, a passive revolute spring at a
//! point of the link about an axis, both in the link's own frame. The simulator splits
//! the link there and joins the halves by that spring; the compliance model adds
//! `j_f j_fᵀ / k_f` for each flexure to the joints' `J k⁻¹ Jᵀ`.
//!
//! POLICY: the URDF does not say how a link's mass is spread, so each flexed link's
//! mass is split evenly between its two halves, both at the link's centre of mass (the
//! whole link's inertia is kept exactly).

use crate::LegKinematics;
use nalgebra::{Matrix3xX, Point3, Unit, Vector3};

/// A link's flexure (robot.toml `[[structure]]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Flexure {
    /// The URDF link it bends.
    pub link: String,
    /// Which link of its leg, from the body: 0 the first joint's child, ...
    pub segment: usize,
    /// The point it bends at and the axis it bends about, in the link's frame.
    pub at: Vector3<f64>,
    pub axis: Unit<Vector3<f64>>,
    /// Bending stiffness, N·m/rad, and damping, N·m·s/rad.
    pub stiffness: f64,
    pub damping: f64,
}

impl Flexure {
    /// Share of the link's mass on the far side of the flexure (see the POLICY above).
    pub const DISTAL_SHARE: f64 = 0.5;

    /// How far each of `flexures` bends (rad) under the force `f` on the contact point
    /// (body frame) and the leg's weight: `(j_fᵀf + τ_g,f) / k_f`, with `columns` their
    /// contact Jacobian columns and `weight` their gravity torques (the same sign
    /// convention as the joints': `Jᵀf = k(θ − θ_cmd) − τ_g`).
    pub fn bends(flexures: &[Flexure], columns: &[Vector3<f64>], weight: &[f64], f: &Vector3<f64>) -> Vec<f64> {
        flexures.iter().zip(columns).zip(weight).map(|((fl, c), t)| (c.dot(f) + t) / fl.stiffness).collect()
    }
}

impl LegKinematics {
    /// Each flexure's point and axis in the body frame at joint angles `q`.
    pub fn flexure_frames(&self, q: &[f64], flexures: &[Flexure]) -> Vec<(Point3<f64>, Vector3<f64>)> {
        self.flexure_frames_bent(q, flexures, &vec![0.0; flexures.len()])
    }

    /// As [`Self::flexure_frames`], the flexures bent by `bend` (rad).
    pub fn flexure_frames_bent(&self, q: &[f64], flexures: &[Flexure], bend: &[f64]) -> Vec<(Point3<f64>, Vector3<f64>)> {
        let fr = self.frames_bent(q, flexures, bend);
        flexures.iter().map(|f| {
            let link = fr.links[f.segment];
            (link * Point3::from(f.at), link.rotation * f.axis.into_inner())
        }).collect()
    }

    /// The contact point's Jacobian with the flexures bent by `bend`: the joints' columns
    /// (`dp/dq`) and the flexures' (`dp/dbend`), body frame.
    pub fn bent_jacobian(&self, q: &[f64], toward_contact: &Vector3<f64>, flexures: &[Flexure], bend: &[f64]) -> (Matrix3xX<f64>, Vec<Vector3<f64>>) {
        let fr = self.frames_bent(q, flexures, bend);
        let p = fr.foot_center + toward_contact.normalize() * self.foot_radius;
        let j = self.point_jacobian(&fr, &p, usize::MAX);
        let cols = self.flexure_frames_bent(q, flexures, bend).iter().map(|(o, a)| a.cross(&(p - o))).collect();
        (j, cols)
    }

    /// The joint angles that put the foot-sphere centre at `center` (body frame) with the
    /// flexures bent by `bend`: Gauss-Newton (the least-norm step of the Jacobian's
    /// pseudo-inverse) from `q0`, the angles that reach nearby.
    pub fn inverse_bent(&self, center: &Point3<f64>, flexures: &[Flexure], bend: &[f64], q0: &[f64]) -> Option<Vec<f64>> {
        let mut q = q0.to_vec();
        for _ in 0..50 {
            let fr = self.frames_bent(&q, flexures, bend);
            let miss = center - fr.foot_center;
            if miss.norm() < 1e-12 {
                return Some(q);
            }
            let j = self.point_jacobian(&fr, &fr.foot_center, usize::MAX);
            let step = j.pseudo_inverse(1e-12).ok()? * miss;
            for (v, s) in q.iter_mut().zip(step.iter()) {
                *v += s;
            }
        }
        None
    }

    /// The contact point's Jacobian column of each flexure, `a_f × (p − o_f)` (body
    /// frame, as [`LegKinematics::contact_jacobian`]'s columns for the joints).
    pub fn flexure_jacobian(&self, q: &[f64], toward_contact: &Vector3<f64>, flexures: &[Flexure]) -> Vec<Vector3<f64>> {
        let p = self.contact_point(q, toward_contact);
        self.flexure_frames(q, flexures).iter().map(|(o, a)| a.cross(&(p - o))).collect()
    }

    /// Generalized gravity force on each flexure (N·m) for gravity `g` in the body frame:
    /// the weight beyond it, its own link's distal share and the links further out.
    pub fn flexure_gravity_torque(&self, q: &[f64], g: &Vector3<f64>, flexures: &[Flexure]) -> Vec<f64> {
        let coms = self.link_centers_of_mass(q);
        self.flexure_frames(q, flexures).iter().zip(flexures).map(|((o, a), f)| {
            (f.segment..coms.len()).map(|l| {
                let m = if l == f.segment { Flexure::DISTAL_SHARE * self.link_masses[l] } else { self.link_masses[l] };
                a.cross(&(coms[l] - o)).dot(&(g * m))
            }).sum()
        }).collect()
    }
}

impl crate::RobotModel {
    /// The servo goals that hold leg `leg`'s foot where the joint angles `q` put it with
    /// straight links, while the leg carries only its own weight (gravity `g`, body
    /// frame): the joints turn to make up for the flexures' sag (`τ_g,f / k_f`), and each
    /// servo's goal is offset so that its spring holds the weight, `k (goal − θ) = −τ_g`.
    /// Without flexures: `q − k⁻¹τ_g`.
    pub fn holding_goals(&self, leg: usize, q: &[f64], g: &Vector3<f64>) -> Vec<f64> {
        let l = &self.legs[leg];
        let kin = &l.kinematics;
        let mut theta = q.to_vec();
        if !l.flexures.is_empty() {
            let weight = kin.flexure_gravity_torque(q, g, &l.flexures);
            let sag = Flexure::bends(&l.flexures, &vec![Vector3::zeros(); l.flexures.len()], &weight, &Vector3::zeros());
            theta = kin.inverse_bent(&kin.foot_center(q), &l.flexures, &sag, q).unwrap_or(theta);
        }
        let tau_g = kin.gravity_torque(&theta, g);
        let k = self.leg_joint_stiffness(leg);
        (0..theta.len()).map(|j| theta[j] - tau_g[j] / k[j]).collect()
    }
}

impl crate::RobotModel {
    /// Where leg `leg`'s contact point is (body frame) at joint angles `q` read back, its
    /// servos at goals `goals`, under gravity `g` (body frame): with flexures, bent by the
    /// force its servo springs carry (`Jᵀf = −k·e − τ_g`, e the position error past the
    /// gear play: the springs are the leg's force sensor; least squares where the leg
    /// has other than three joints), as a controller can tell from its reads alone.
    /// Without flexures, the straight-link contact point.
    pub fn loaded_contact_point(&self, leg: usize, q: &[f64], goals: &[f64], toward: &Vector3<f64>, g: &Vector3<f64>) -> Point3<f64> {
        let l = &self.legs[leg];
        let kin = &l.kinematics;
        if l.flexures.is_empty() {
            return kin.contact_point(q, toward);
        }
        let tau_g = kin.gravity_torque(q, g);
        let jt_f = nalgebra::DVector::from_fn(q.len(), |k, _| {
            let law = &self.joints[l.joints[k]].law;
            -law.stiffness * law.effective_error(goals[k] - q[k]) - tau_g[k]
        });
        let Some(f) = crate::force_from_torques(&kin.contact_jacobian(q, toward), &jt_f) else { return kin.contact_point(q, toward) };
        let cols = kin.flexure_jacobian(q, toward, &l.flexures);
        let tau_f = kin.flexure_gravity_torque(q, g, &l.flexures);
        let bend = Flexure::bends(&l.flexures, &cols, &tau_f, &f);
        kin.frames_bent(q, &l.flexures, &bend).foot_center + toward.normalize() * kin.foot_radius
    }
}
