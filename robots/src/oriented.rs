//! Inverse kinematics with the foot link's orientation: a gripper placed on a hold must
//! be square to it (its approach axis along the hold's inward normal) as well as at its
//! grasp point, five conditions a limb of five joints or more can meet.

use crate::error::RobotError;
use crate::kinematics::LegKinematics;
use nalgebra::{DMatrix, DVector, Point3, Vector3};

/// The squared reach's lever on a direction, m: an axis 0.01 rad off weighs as 1 mm.
const LEVER: f64 = 0.1;

/// How far a warm start may be from its target for the squared reach to start from it,
/// m and rad: farther, the reach starts cold (from the position inverse).
const WARM_MISS: f64 = 5e-3;
const WARM_TURN: f64 = 5e-2;

/// The squared reach's longest slide along its family of solutions a step, rad.
const MAX_SLIDE: f64 = 0.1;

/// How near a joint limit the squared reach counts a joint as at it, rad.
const LIMIT_TOL: f64 = 1e-12;

/// The squared reach's damping of singular directions, m (a direction of the limb that
/// moves its residual less than this per radian is not stepped along at full length).
const DAMPING: f64 = 1e-3;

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
        let (along, axis) = (along.normalize(), axis.normalize());
        let residual = |q: &[f64]| self.square_residual(q, center, &axis, &along);
        let n = q0.len();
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
                self.clamp(&mut next);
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

    /// The squared reach's residual `[p(q) − center; LEVER (axis(q) − along)]` at `q`
    /// and its Jacobian `[J_p; LEVER ω × axis(q)]`, from one set of frames (`None`
    /// beyond the workspace). `axis` and `along` unit vectors.
    fn square_residual(&self, q: &[f64], center: &Point3<f64>, axis: &Vector3<f64>, along: &Vector3<f64>) -> Option<(DVector<f64>, DMatrix<f64>)> {
        let fr = self.frames(q);
        let p = fr.foot_center;
        let a = fr.foot_link.rotation * axis;
        let r = DVector::from_vec(vec![p.x - center.x, p.y - center.y, p.z - center.z, LEVER * (a.x - along.x), LEVER * (a.y - along.y), LEVER * (a.z - along.z)]);
        if !r.iter().all(|v| v.is_finite()) {
            return None;
        }
        let (jp, jw) = (self.point_jacobian(&fr, &p, usize::MAX), self.angular_jacobian(&fr, usize::MAX));
        let mut jac = DMatrix::zeros(6, q.len());
        for k in 0..q.len() {
            jac.fixed_view_mut::<3, 1>(0, k).copy_from(&jp.column(k));
            jac.fixed_view_mut::<3, 1>(3, k).copy_from(&(jw.column(k).cross(&a) * LEVER));
        }
        Some((r, jac))
    }

    fn clamp(&self, q: &mut [f64]) {
        for (v, l) in q.iter_mut().zip(&self.limits) {
            *v = v.clamp(l[0], l[1]);
        }
    }

    fn unreachable(&self, center: &Point3<f64>, miss: f64) -> RobotError {
        RobotError::Unreachable { limb: self.name.clone(), target: [center.x, center.y, center.z], miss }
    }

    /// The squared reach of a limb with more joints than its five conditions (a foot
    /// centre and an axis): of the joint angles that meet them, the one nearest the
    /// limb's reference posture (least `‖q − q_ref‖²` inside the limits, on the family
    /// of solutions the start lies on). The conditions leave such a limb a family of
    /// solutions (SCALER's six-joint gripper limbs one), and Gauss-Newton from wherever
    /// it starts lands on any of them: this names one, so that a controller may start
    /// each bus cycle from its last solution (`warm`) and get the planner's (issue #19:
    /// the position inverse and a Gauss-Newton from it every cycle were most of the
    /// climb controller's work).
    ///
    /// Projected Newton on the Lagrangian: each step `Δq = −J⁺ r + (I − J⁺J)(q_ref − q)`
    /// ([`Self::reach_oriented`]'s residual and Jacobian; the slide along the family at
    /// most [`MAX_SLIDE`], shortened when a step would leave the conditions; a step cut
    /// at the first joint limit it reaches, a joint at a limit that the step would pass
    /// held there), until a step is under 1e-9 rad. From a warm start within 5 mm and
    /// 0.05 rad of the target, else from Gauss-Newton's reach from the position inverse
    /// ([`Self::inverse`], [`Self::reach_oriented`]). If it stops short (100 steps, or
    /// no step left that keeps to the conditions) more than 1e-8 m or 1e-7 rad off, the
    /// answer is Gauss-Newton's reach from where it stopped (a solution, not the
    /// nearest); an error if that ends more than 0.1 mm or 0.01 rad off.
    pub fn reach_square(&self, center: &Point3<f64>, axis: &Vector3<f64>, along: &Vector3<f64>, warm: Option<&[f64]>) -> Result<Vec<f64>, RobotError> {
        let (along, axis) = (along.normalize(), axis.normalize());
        let n = self.limits.len();
        let residual = |q: &[f64]| self.square_residual(q, center, &axis, &along);
        let near = |r: &DVector<f64>| r.rows(0, 3).norm() < WARM_MISS && r.rows(3, 3).norm() / LEVER < WARM_TURN;
        let start = match warm.filter(|w| w.len() == n).map(|w| (w.to_vec(), residual(w))) {
            Some((w, Some((r, j)))) if near(&r) => (w, r, j),
            _ => {
                let q = self.inverse(center)?;
                let q = self.reach_oriented(center, &axis, &along, &q).unwrap_or(q);
                let (r, j) = residual(&q).ok_or_else(|| self.unreachable(center, f64::INFINITY))?;
                (q, r, j)
            }
        };
        let (mut q, mut r, mut jac) = start;
        let mut slide = MAX_SLIDE;
        let mut converged = false;
        for _ in 0..100 {
            let Some((step, whole, pull)) = self.square_step(&q, &r, &jac, slide) else { break };
            if whole < 1e-9 {
                // The correction and the slide (orthogonal) both under it.
                converged = true;
                break;
            }
            let moved = step.norm();
            let mut next: Vec<f64> = q.iter().zip(step.iter()).map(|(v, s)| v + s).collect();
            self.clamp(&mut next);
            // A step that leaves the conditions farther than a tenth of its second order
            // is refused, and the slide shortened below the pull it had.
            match residual(&next).filter(|(rn, _)| rn.norm() <= r.norm().max(0.1 * moved * moved)) {
                Some((rn, jn)) => {
                    (q, r, jac) = (next, rn, jn);
                    slide = (slide * 2.0).min(MAX_SLIDE);
                }
                None => {
                    slide = slide.min(pull) / 4.0;
                    if slide < 1e-12 {
                        break;
                    }
                }
            }
        }
        let (miss, turn) = (r.rows(0, 3).norm(), r.rows(3, 3).norm() / LEVER);
        let (most_miss, most_turn) = if converged { (1e-4, 1e-2) } else { (1e-8, 1e-7) };
        if miss > most_miss || turn > most_turn {
            return self.reach_oriented(center, &axis, &along, &q);
        }
        Ok(q)
    }

    /// One step of [`Self::reach_square`] at `q`, its slide at most `max_slide`, cut at
    /// the first joint limit it reaches; with the slide's full length (the reference's
    /// pull along the family) and its length before the cut. `None` if the Jacobian is
    /// degenerate.
    fn square_step(&self, q: &[f64], r: &DVector<f64>, jac: &DMatrix<f64>, max_slide: f64) -> Option<(DVector<f64>, f64, f64)> {
        let n = q.len();
        let toward = DVector::from_iterator(n, q.iter().zip(&self.reference).map(|(v, r)| r - v));
        let mut held = vec![false; n];
        let (mut step, mut pull) = (DVector::zeros(n), 0.0);
        for _ in 0..=n {
            let mut j = jac.clone();
            for (k, h) in held.iter().enumerate() {
                if *h {
                    j.column_mut(k).fill(0.0);
                }
            }
            let (pinv, mut null) = inverse_and_null(&j)?;
            for (k, h) in held.iter().enumerate() {
                if *h {
                    null.row_mut(k).fill(0.0);
                    null.column_mut(k).fill(0.0);
                }
            }
            let slide = &null * &toward;
            pull = slide.norm();
            step = slide * (max_slide / pull).min(1.0) - &pinv * r;
            let mut more = false;
            for k in 0..n {
                let [lo, hi] = self.limits[k];
                if !held[k] && ((q[k] <= lo + LIMIT_TOL && step[k] < 0.0) || (q[k] >= hi - LIMIT_TOL && step[k] > 0.0)) {
                    held[k] = true;
                    more = true;
                }
            }
            if !more {
                break;
            }
        }
        // Cut at the first limit the step reaches: that joint lands on it, and is held
        // the next step if the pull is still past it.
        let mut cut = 1.0f64;
        for k in 0..n {
            let [lo, hi] = self.limits[k];
            if step[k] > 0.0 && q[k] + step[k] > hi {
                cut = cut.min((hi - q[k]).max(0.0) / step[k]);
            } else if step[k] < 0.0 && q[k] + step[k] < lo {
                cut = cut.min((lo - q[k]).min(0.0) / step[k]);
            }
        }
        let whole = step.norm();
        let mut step = step * cut;
        // The joint that cut it lands on its limit exactly.
        for k in 0..n {
            let [lo, hi] = self.limits[k];
            let to = q[k] + step[k];
            if (to - hi).abs() < LIMIT_TOL {
                step[k] = hi - q[k];
            } else if (to - lo).abs() < LIMIT_TOL {
                step[k] = lo - q[k];
            }
        }
        Some((step, whole, pull))
    }
}

/// Singular values of the squared reach's Jacobian below this are its null space, m/rad.
const NULL: f64 = 1e-7;

/// Of `j`, by its SVD: the damped inverse `V diag(σ / (σ² + λ²)) Uᵀ` (`λ` =
/// [`DAMPING`]: the Moore-Penrose inverse away from singular postures, bounded at them,
/// a wrist whose outer axes line up, SCALER's reference posture), and the projector on
/// its null space `I − V_k V_kᵀ` (`V_k` the directions of singular values above
/// [`NULL`]; exact, so that the slide cannot pull the reach off its conditions).
fn inverse_and_null(j: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = j.ncols();
    let svd = j.clone().svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    if !svd.singular_values.iter().all(|s| s.is_finite()) {
        return None;
    }
    let scaled = DMatrix::from_diagonal(&svd.singular_values.map(|s| s / (s * s + DAMPING * DAMPING)));
    let mut null = DMatrix::identity(n, n);
    for (k, s) in svd.singular_values.iter().enumerate() {
        if *s > NULL {
            let v = v_t.row(k).transpose();
            null -= &v * v.transpose();
        }
    }
    Some((v_t.transpose() * scaled * u.transpose(), null))
}
