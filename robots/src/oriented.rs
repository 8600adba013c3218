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
        let residual = |q: &[f64]| self.square_residual(q, center, &axis, &along).map(|(r, j, _)| (r, j));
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
    fn square_residual(&self, q: &[f64], center: &Point3<f64>, axis: &Vector3<f64>, along: &Vector3<f64>) -> Option<(DVector<f64>, DMatrix<f64>, Vector3<f64>)> {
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
        Some((r, jac, a))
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
    /// ([`Self::inverse`], [`Self::reach_oriented`]). If it stops short (100 steps, no
    /// step left that keeps to the conditions, or [`STALL`] steps without the residual
    /// falling by a tenth) more than 1e-8 m or 1e-7 rad off, the
    /// answer is Gauss-Newton's reach from where it stopped (a solution, not the
    /// nearest); an error if that ends more than 0.1 mm or 0.01 rad off.
    pub fn reach_square(&self, center: &Point3<f64>, axis: &Vector3<f64>, along: &Vector3<f64>, warm: Option<&[f64]>) -> Result<Vec<f64>, RobotError> {
        let (along, axis) = (along.normalize(), axis.normalize());
        let (q, r, converged) = self.square_newton(center, &axis, &along, warm, CONVERGED)?;
        let (miss, turn) = (r.rows(0, 3).norm(), r.rows(3, 3).norm() / LEVER);
        let (most_miss, most_turn) = if converged { (1e-4, 1e-2) } else { (1e-8, 1e-7) };
        if miss > most_miss || turn > most_turn {
            return self.reach_oriented(center, &axis, &along, &q);
        }
        Ok(q)
    }

    /// [`Self::reach_square`] for a controller tracking its target from its last
    /// solution `last`: converged when a whole step is under `tolerance` (rad; its goals
    /// need to be well under its servos' resolution, not 1e-9: a step fewer a cycle),
    /// and an error when the reach from there ends more than 0.1 mm or 0.01 rad off, with
    /// no Gauss-Newton after it (a target beyond the joint limits: on SCALER's climb
    /// that Gauss-Newton never met the target where the reach had not, and took longer
    /// than a physics step).
    pub fn track_square(&self, center: &Point3<f64>, axis: &Vector3<f64>, along: &Vector3<f64>, last: Option<&[f64]>, tolerance: f64) -> Result<Vec<f64>, RobotError> {
        let (along, axis) = (along.normalize(), axis.normalize());
        let (q, r, _) = self.square_newton(center, &axis, &along, last, tolerance)?;
        let miss = r.rows(0, 3).norm();
        if miss > 1e-4 || r.rows(3, 3).norm() / LEVER > 1e-2 {
            return Err(self.unreachable(center, miss));
        }
        Ok(q)
    }

    /// The projected Newton of [`Self::reach_square`] (`axis` and `along` unit vectors)
    /// until a whole step is under `tolerance`: where it ends, its residual, and whether
    /// it converged. It stops unconverged after 100 steps, when no step is left that
    /// keeps to the conditions, or when the residual, off the conditions, has not
    /// fallen by a tenth in [`STALL`] steps (a target out of reach from here).
    fn square_newton(&self, center: &Point3<f64>, axis: &Vector3<f64>, along: &Vector3<f64>, warm: Option<&[f64]>, tolerance: f64) -> Result<(Vec<f64>, DVector<f64>, bool), RobotError> {
        let n = self.limits.len();
        let residual = |q: &[f64]| self.square_residual(q, center, axis, along);
        let near = |r: &DVector<f64>| r.rows(0, 3).norm() < WARM_MISS && r.rows(3, 3).norm() / LEVER < WARM_TURN;
        let start = match warm.filter(|w| w.len() == n).map(|w| (w.to_vec(), residual(w))) {
            Some((w, Some((r, j, a)))) if near(&r) => (w, r, j, a),
            _ => {
                let q = self.inverse(center)?;
                let q = self.reach_oriented(center, axis, along, &q).unwrap_or(q);
                let (r, j, a) = residual(&q).ok_or_else(|| self.unreachable(center, f64::INFINITY))?;
                (q, r, j, a)
            }
        };
        let (mut q, mut r, mut jac, mut a) = start;
        let mut slide = MAX_SLIDE;
        let (mut best, mut since) = (r.norm(), 0);
        for _ in 0..100 {
            let Some((step, whole, pull)) = self.square_step(&q, &r, &jac, &a, slide) else { break };
            if whole < tolerance {
                // The correction and the slide (orthogonal) both under it.
                return Ok((q, r, true));
            }
            let moved = step.norm();
            let mut next: Vec<f64> = q.iter().zip(step.iter()).map(|(v, s)| v + s).collect();
            self.clamp(&mut next);
            // A step that leaves the conditions farther than a tenth of its second order
            // is refused, and the slide shortened below the pull it had.
            match residual(&next).filter(|(rn, _, _)| rn.norm() <= r.norm().max(0.1 * moved * moved)) {
                Some((rn, jn, an)) => {
                    (q, r, jac, a) = (next, rn, jn, an);
                    slide = (slide * 2.0).min(MAX_SLIDE);
                }
                None => {
                    slide = slide.min(pull) / 4.0;
                    if slide < 1e-12 {
                        break;
                    }
                }
            }
            if r.norm() < 0.9 * best {
                (best, since) = (r.norm(), 0);
            } else {
                since += 1;
                if since >= STALL && r.norm() > STALLED_OFF {
                    break;
                }
            }
        }
        Ok((q, r, false))
    }

    /// One step of [`Self::reach_square`] at `q`, its slide at most `max_slide`, cut at
    /// the first joint limit it reaches; with the slide's full length (the reference's
    /// pull along the family) and its length before the cut. `None` if the Jacobian is
    /// degenerate.
    fn square_step(&self, q: &[f64], r: &DVector<f64>, jac: &DMatrix<f64>, axis: &Vector3<f64>, max_slide: f64) -> Option<(DVector<f64>, f64, f64)> {
        let n = q.len();
        let toward = DVector::from_iterator(n, q.iter().zip(&self.reference).map(|(v, r)| r - v));
        let mut held = vec![false; n];
        let (mut step, mut pull) = (DVector::zeros(n), 0.0);
        for _ in 0..=n {
            // The held joints' columns zeroed (a copy only when one is held).
            let mut j = std::borrow::Cow::Borrowed(jac);
            for (k, h) in held.iter().enumerate() {
                if *h {
                    j.to_mut().column_mut(k).fill(0.0);
                }
            }
            let (pinv, mut null) = inverse_and_null(&j, axis)?;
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

/// The squared reach's convergence: a whole step under this, rad.
const CONVERGED: f64 = 1e-9;

/// Steps without the residual falling by a tenth after which the squared reach stops,
/// where the residual is still above [`STALLED_OFF`] (m; a residual under it is at the
/// conditions, and the reach then slides along them with the residual flat).
const STALL: usize = 8;
const STALLED_OFF: f64 = 1e-8;

/// Of the reduced Jacobian's triangular factor, the smallest diagonal against the
/// largest above which the limb is taken as away from its singular postures (the
/// factorisation's answer then as good as the SVD's).
const REGULAR: f64 = 1e-3;

/// Of `j` (the squared reach's 6 × n Jacobian, its last three rows `LEVER ω × a` with
/// `a` the foot link's axis, so in the plane normal to `a`: rank 5 at most): the damped
/// inverse `V diag(σ / (σ² + λ²)) Uᵀ` (`λ` = [`DAMPING`]: the Moore-Penrose inverse
/// away from singular postures, bounded at them, a wrist whose outer axes line up,
/// SCALER's reference posture), and the projector on its null space `I − V_k V_kᵀ`
/// (`V_k` the directions of singular values above [`NULL`]; exact, so that the slide
/// cannot pull the reach off its conditions).
///
/// Away from singular postures by a QR factorisation of the five independent rows (the
/// last three's two components across `a`: the same singular values and directions),
/// `J₅ᵀ = Q₁R`: `J₅⁺ = Q₁ R (RᵀR + λ²)⁻¹`, null projector `I − Q₁Q₁ᵀ`, a fifth of
/// the SVD's time (issue #19: the SVD was most of a climbing gripper's reach); at and
/// near them ([`REGULAR`]) by the SVD.
fn inverse_and_null(j: &DMatrix<f64>, axis: &Vector3<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    regular_inverse_and_null(j, axis).or_else(|| svd_inverse_and_null(j))
}

/// [`inverse_and_null`] by QR, `None` near a singular posture.
fn regular_inverse_and_null(j: &DMatrix<f64>, axis: &Vector3<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = j.ncols();
    if n < 5 || j.nrows() != 6 {
        return None;
    }
    // Two unit vectors across the axis: the rotation rows' only components.
    let e1 = axis.cross(&if axis.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
    let e2 = axis.cross(&e1);
    let mut j5t = DMatrix::zeros(n, 5);
    for k in 0..n {
        let w = Vector3::new(j[(3, k)], j[(4, k)], j[(5, k)]);
        for i in 0..3 {
            j5t[(k, i)] = j[(i, k)];
        }
        j5t[(k, 3)] = e1.dot(&w);
        j5t[(k, 4)] = e2.dot(&w);
    }
    let qr = j5t.qr();
    let (q1, r) = (qr.q(), qr.r());
    let d: Vec<f64> = (0..5).map(|i| r[(i, i)].abs()).collect();
    let (lo, hi) = (d.iter().copied().fold(f64::INFINITY, f64::min), d.iter().copied().fold(0.0, f64::max));
    if !(lo > REGULAR * hi) || !r.iter().all(|v| v.is_finite()) {
        return None;
    }
    let m = r.tr_mul(&r) + DMatrix::identity(5, 5) * (DAMPING * DAMPING);
    let pinv5 = &q1 * &r * m.cholesky()?.inverse();
    // Back to the six rows: the rotation rows through the two directions across the axis.
    let mut pinv = DMatrix::zeros(n, 6);
    for k in 0..n {
        for i in 0..3 {
            pinv[(k, i)] = pinv5[(k, i)];
        }
        let w = e1 * pinv5[(k, 3)] + e2 * pinv5[(k, 4)];
        for i in 0..3 {
            pinv[(k, 3 + i)] = w[i];
        }
    }
    let null = DMatrix::identity(n, n) - &q1 * q1.transpose();
    Some((pinv, null))
}

/// [`inverse_and_null`] by the SVD of `j`.
fn svd_inverse_and_null(j: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A squared reach's Jacobian: three rows of a point's motion, three of `LEVER ω × a`.
    fn jacobian(seed: u64, n: usize, axis: &Vector3<f64>) -> DMatrix<f64> {
        let mut rng = draws(seed);
        let mut j = DMatrix::zeros(6, n);
        for k in 0..n {
            let (p, w) = (Vector3::new(rng(), rng(), rng()) * 0.3, Vector3::new(rng(), rng(), rng()));
            j.fixed_view_mut::<3, 1>(0, k).copy_from(&p);
            j.fixed_view_mut::<3, 1>(3, k).copy_from(&(w.cross(axis) * LEVER));
        }
        j
    }

    /// A seeded uniform draw in [−1, 1).
    fn draws(seed: u64) -> impl FnMut() -> f64 {
        let mut rng = worlds::SplitMix64(seed);
        move || rng.unit() * 2.0 - 1.0
    }

    #[test]
    fn the_factorised_inverse_and_null_space_are_the_svds() {
        let mut worst = (0.0f64, 0.0f64);
        for seed in 0..200u64 {
            let mut rng = draws(1000 + seed);
            let axis = Vector3::new(rng(), rng(), rng()).normalize();
            let n = 5 + (seed % 3) as usize;
            let j = jacobian(seed, n, &axis);
            let (Some((p1, n1)), Some((p2, n2))) = (regular_inverse_and_null(&j, &axis), svd_inverse_and_null(&j)) else { panic!("seed {seed}: a regular Jacobian") };
            // The inverse on residuals of the squared form (the rotation rows across the axis).
            let r = DVector::from_vec(vec![rng(), rng(), rng(), 0.0, 0.0, 0.0]) + DVector::from_iterator(6, [0.0, 0.0, 0.0].into_iter().chain(Vector3::new(rng(), rng(), rng()).cross(&axis).iter().copied()));
            worst.0 = worst.0.max((&p1 * &r - &p2 * &r).amax());
            worst.1 = worst.1.max((&n1 - &n2).amax());
        }
        assert!(worst.0 < 1e-9 && worst.1 < 1e-9, "QR against SVD: inverse {:.1e}, null projector {:.1e}", worst.0, worst.1);
        // A singular posture (two joints moving the foot alike): left to the SVD.
        let axis = Vector3::z();
        let mut j = jacobian(7, 6, &axis);
        let c = j.column(0).clone_owned();
        j.column_mut(1).copy_from(&c);
        j.column_mut(2).copy_from(&(c * 2.0));
        assert!(regular_inverse_and_null(&j, &axis).is_none(), "a rank-4 Jacobian is not regular");
        let (_, null) = inverse_and_null(&j, &axis).unwrap();
        assert!((&j * &null).amax() < 1e-9, "the SVD's null projector keeps the conditions");
        assert!((null.trace() - 2.0).abs() < 1e-9, "two directions free at the singular posture: {}", null.trace());
    }
}
