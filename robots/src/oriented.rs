//! Inverse kinematics with the foot link's orientation: a gripper placed on a hold must
//! be square to it (its approach axis along the hold's inward normal) as well as at its
//! grasp point, five conditions a limb of five joints or more can meet.

use crate::error::RobotError;
use crate::kinematics::LegKinematics;
use nalgebra::{DMatrix, DVector, Point3, Vector3};

impl LegKinematics {
    /// Joint angles from `q0` that put the foot centre on `center` (body frame) with the
    /// foot link's axis `axis` (its own frame) along `along` (body frame): damped
    /// Gauss-Newton on the residual `[p(q) − center; axis(q) − along]` (a 0.1 m lever on
    /// the direction), inside the joint limits, with the residual's Jacobian in closed
    /// form, `[J_p; ω × axis(q)]` ([`LegKinematics::point_jacobian`] and
    /// [`LegKinematics::angular_jacobian`] through a linkage's actuation map): one set of
    /// frames a step, where central differences took `2n + 1` (issue #19: the climb
    /// controller solves this for every gripper at every bus cycle).
    /// An error if it ends more than 0.1 mm or 0.01 rad off.
    pub fn reach_oriented(&self, center: &Point3<f64>, axis: &Vector3<f64>, along: &Vector3<f64>, q0: &[f64]) -> Result<Vec<f64>, RobotError> {
        const LEVER: f64 = 0.1;
        let (along, axis) = (along.normalize(), axis.normalize());
        let n = q0.len();
        // The residual at q and its Jacobian there, from the one set of frames (`None`
        // beyond the workspace).
        let residual = |q: &[f64]| -> Option<(DVector<f64>, DMatrix<f64>)> {
            let fr = self.frames(q);
            let p = fr.foot_center;
            let a = fr.foot_link.rotation * axis;
            let r = DVector::from_vec(vec![p.x - center.x, p.y - center.y, p.z - center.z, LEVER * (a.x - along.x), LEVER * (a.y - along.y), LEVER * (a.z - along.z)]);
            if !r.iter().all(|v| v.is_finite()) {
                return None;
            }
            let (jp, jw) = (self.point_jacobian(&fr, &p, usize::MAX), self.angular_jacobian(&fr, usize::MAX));
            let mut jac = DMatrix::zeros(6, n);
            for k in 0..n {
                jac.fixed_view_mut::<3, 1>(0, k).copy_from(&jp.column(k));
                jac.fixed_view_mut::<3, 1>(3, k).copy_from(&(jw.column(k).cross(&a) * LEVER));
            }
            Some((r, jac))
        };
        let clamp = |q: &mut Vec<f64>| {
            for (v, l) in q.iter_mut().zip(&self.limits) {
                *v = v.clamp(l[0], l[1]);
            }
        };
        let mut q = q0.to_vec();
        let (mut r, mut jac) = residual(&q).ok_or_else(|| self.unreachable(center, f64::INFINITY))?;
        let mut lambda = 1e-3;
        for _ in 0..200 {
            if r.norm() < 1e-10 {
                break;
            }
            let jt = jac.transpose();
            let (jtj, jtr) = (&jt * &jac, &jt * &r);
            let mut stepped = false;
            while lambda < 1e6 {
                let lhs = &jtj + DMatrix::identity(n, n) * lambda;
                let Some(step) = lhs.lu().solve(&jtr) else { break };
                let mut next: Vec<f64> = q.iter().zip(step.iter()).map(|(v, s)| v - s).collect();
                clamp(&mut next);
                if let Some((rn, jn)) = residual(&next).filter(|(rn, _)| rn.norm() < r.norm()) {
                    (q, r, jac) = (next, rn, jn);
                    lambda = (lambda * 0.3).max(1e-9);
                    stepped = true;
                    break;
                }
                lambda *= 4.0;
            }
            if !stepped {
                break;
            }
        }
        let (miss, turn) = (r.rows(0, 3).norm(), r.rows(3, 3).norm() / LEVER);
        if miss > 1e-4 || turn > 1e-2 {
            return Err(RobotError::Unreachable { limb: format!("{} (its foot link's axis {:.3?} along {:.3?}: {turn:.3} rad off)", self.name, axis.as_slice(), along.as_slice()), target: [center.x, center.y, center.z], miss });
        }
        Ok(q)
    }

    fn unreachable(&self, center: &Point3<f64>, miss: f64) -> RobotError {
        RobotError::Unreachable { limb: self.name.clone(), target: [center.x, center.y, center.z], miss }
    }
}
