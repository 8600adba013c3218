//! The compliance (stiffness) model of dissertation chapter 4: limb stiffness by the
//! virtual joint method (eq 4.7) and the whole-body stiffness that gives the body's
//! deflection and every foot's force from the commanded wall deflections (eq 4.13-4.18).
//!
//! Frames: every vector is in world-aligned axes; foot positions `r_i` are relative to
//! the body reference point (the body link origin), and the body deflection
//! `δCM = [δd, δθ]` is the small translation and rotation of that point.

use nalgebra::{DVector, Matrix3, Matrix3xX, Matrix6, SMatrix, Vector3, Vector6};
use std::ops::AddAssign;

/// Limb stiffness by the virtual joint method, eq 4.7: `K = (J k⁻¹ Jᵀ)⁻¹`, with `J` the
/// 3×N foot Jacobian at the contact point (eq 4.2) and `k = diag(k_i)` the N joint
/// stiffnesses (eq 4.6, N·m/rad). Returns N/m, or `None` at a singular posture (a leg of
/// fewer than three joints is always singular: it cannot yield in some direction).
pub fn limb_stiffness(jacobian: &Matrix3xX<f64>, joint_stiffness: &[f64]) -> Option<Matrix3<f64>> {
    invert_compliance(joint_compliance(jacobian, joint_stiffness))
}

/// A compliance's inverse, `None` when it is singular to rounding (its smallest
/// eigenvalue under 1e-12 of its largest: a direction the leg does not yield in).
fn invert_compliance(c: Matrix3<f64>) -> Option<Matrix3<f64>> {
    let e = c.symmetric_eigenvalues();
    if !(e.min() > 1e-12 * e.max().abs()) {
        return None;
    }
    c.try_inverse()
}

/// The joints' share of a limb's compliance, `J k⁻¹ Jᵀ` (m/N), eq 4.7 before inversion.
pub fn joint_compliance(jacobian: &Matrix3xX<f64>, joint_stiffness: &[f64]) -> Matrix3<f64> {
    assert_eq!(jacobian.ncols(), joint_stiffness.len(), "one stiffness per Jacobian column");
    let k_inv = DVector::from_iterator(joint_stiffness.len(), joint_stiffness.iter().map(|k| 1.0 / k));
    let scaled = Matrix3xX::from_fn(jacobian.ncols(), |r, c| jacobian[(r, c)] * k_inv[c]);
    scaled * jacobian.transpose()
}

/// The structure's share, `Σ j_f j_fᵀ / k_f` (m/N): a virtual spring of stiffness `k_f`
/// per link flexure with contact-point Jacobian column `j_f` (section 4.3; the virtual
/// joint method's link springs, in eq 4.7's form).
pub fn structure_compliance(flexures: &[(Vector3<f64>, f64)]) -> Matrix3<f64> {
    flexures.iter().map(|(j, k)| j * j.transpose() / *k).sum()
}

/// Limb stiffness with flexible links: `K = (J k⁻¹ Jᵀ + Σ j_f j_fᵀ / k_f)⁻¹`.
pub fn limb_stiffness_with_structure(jacobian: &Matrix3xX<f64>, joint_stiffness: &[f64], flexures: &[(Vector3<f64>, f64)]) -> Option<Matrix3<f64>> {
    invert_compliance(joint_compliance(jacobian, joint_stiffness) + structure_compliance(flexures))
}

/// `P_i` of eq 4.13: the cross-product matrix of `r_i`, so that `P_i f = r_i × f`.
pub fn cross_matrix(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// One foot in contact, as the whole-body model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootCompliance {
    /// `r_i`: contact point relative to the body reference point, m.
    pub position: Vector3<f64>,
    /// `K_i`, N/m (eq 4.7, rotated to world axes).
    pub stiffness: Matrix3<f64>,
    /// Force the leg's own weight takes off the foot, N: with the leg's generalized
    /// gravity force `τ_g`, its joints deflect by `k⁻¹τ_g` and the foot force becomes
    /// `f_i = K_i(δ_wall − [I Pᵀ]δCM) − K_i J k⁻¹ τ_g`. The dissertation's legs are
    /// massless (offset zero); SiLVIA's weigh 1.1 kg each.
    pub weight_offset: Vector3<f64>,
}

impl FootCompliance {
    /// `[I Pᵢᵀ]` of eq 4.12: how the body deflection moves this foot rigidly.
    pub fn rigid_map(&self) -> SMatrix<f64, 3, 6> {
        let mut m = SMatrix::<f64, 3, 6>::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&cross_matrix(&self.position).transpose());
        m
    }

    /// Eq 4.14: the wall's force on the foot for wall deflection `wall` (m: the
    /// commanded foot position is `contact − wall`) and body deflection `body`.
    pub fn force(&self, wall: &Vector3<f64>, body: &Vector6<f64>) -> Vector3<f64> {
        self.stiffness * (wall - self.rigid_map() * body) - self.weight_offset
    }
}

/// Whole-body stiffness `A` of eq 4.18, for the feet in contact.
pub fn whole_body_stiffness(feet: &[FootCompliance]) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    for f in feet {
        let k = f.stiffness;
        let p = cross_matrix(&f.position);
        a.fixed_view_mut::<3, 3>(0, 0).add_assign(&k);
        a.fixed_view_mut::<3, 3>(0, 3).add_assign(&(k * p.transpose()));
        a.fixed_view_mut::<3, 3>(3, 0).add_assign(&(p * k));
        a.fixed_view_mut::<3, 3>(3, 3).add_assign(&(p * k * p.transpose()));
    }
    a
}

/// The right-hand side of eq 4.17 less the load: `Σ [Kᵢδᵢ − gᵢ; Pᵢ(Kᵢδᵢ − gᵢ)]`.
fn wall_term(feet: &[FootCompliance], walls: &[Vector3<f64>]) -> Vector6<f64> {
    let mut b = Vector6::zeros();
    for (f, w) in feet.iter().zip(walls) {
        let kd = f.stiffness * w - f.weight_offset;
        b.fixed_rows_mut::<3>(0).add_assign(&kd);
        b.fixed_rows_mut::<3>(3).add_assign(&(cross_matrix(&f.position) * kd));
    }
    b
}

/// The solution of the compliance model for one posture and set of wall deflections.
#[derive(Debug, Clone, PartialEq)]
pub struct ComplianceSolution {
    /// `δCM = [δd, δθ]` (m, rad).
    pub body_deflection: Vector6<f64>,
    /// The wall's force on each foot, N.
    pub forces: Vec<Vector3<f64>>,
}

/// Solves eq 4.17 for the body deflection under `load = [F_tot; M_tot]` (N, N·m about
/// the body reference point) and the wall deflections, then eq 4.14 for each foot's
/// force. Any number of feet; `None` if `A` is singular (fewer than 2-3 feet, or
/// degenerate geometry).
pub fn solve(feet: &[FootCompliance], load: &Vector6<f64>, walls: &[Vector3<f64>]) -> Option<ComplianceSolution> {
    assert_eq!(feet.len(), walls.len(), "one wall deflection per foot");
    let a = whole_body_stiffness(feet);
    let body = a.lu().solve(&(load + wall_term(feet, walls)))?;
    if !body.iter().all(|x| x.is_finite()) {
        return None;
    }
    let forces = feet.iter().zip(walls).map(|(f, w)| f.force(w, &body)).collect();
    Some(ComplianceSolution { body_deflection: body, forces })
}

/// The load of gravity on a robot of mass `mass` (kg) whose centre of mass is at `com`
/// relative to the body reference point: `[F_tot; M_tot]` of eq 4.15-4.16.
pub fn gravity_load(mass: f64, com: &Vector3<f64>, g: f64) -> Vector6<f64> {
    let f = Vector3::new(0.0, 0.0, -mass * g);
    let m = com.cross(&f);
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dynamic(j: &Matrix3<f64>) -> Matrix3xX<f64> {
        Matrix3xX::from_column_slice(j.as_slice())
    }

    #[test]
    fn a_redundant_leg_is_softer_than_its_three_first_joints() {
        // A fourth joint in parallel adds compliance J₄J₄ᵀ/k₄: the leg is softer, and its
        // stiffness still maps the foot's deflection back to the force.
        let j3 = Matrix3::new(0.1, -0.3, 0.05, 0.4, 0.2, -0.1, 0.0, 0.35, 0.3);
        let mut j4 = Matrix3xX::zeros(4);
        j4.columns_mut(0, 3).copy_from(&j3);
        j4.set_column(3, &Vector3::new(0.2, 0.1, -0.25));
        let k = [120.0, 90.0, 150.0, 60.0];
        let stiff = limb_stiffness(&j4, &k).unwrap();
        let f = Vector3::new(3.0, -20.0, 7.0);
        let tau = j4.transpose() * f;
        let dtheta = DVector::from_fn(4, |i, _| tau[i] / k[i]);
        assert!((stiff * (&j4 * dtheta) - f).norm() < 1e-9);
        let three = limb_stiffness(&dynamic(&j3), &k[..3]).unwrap();
        assert!((three - stiff).symmetric_eigenvalues().iter().all(|e| *e > -1e-9));
        // Two joints cannot yield in every direction: no finite stiffness.
        assert!(limb_stiffness(&j4.columns(0, 2).into_owned(), &k[..2]).is_none());
    }

    #[test]
    fn stiffness_reproduces_joint_springs() {
        // A force f at the foot loads the joints with τ = Jᵀf (eq 4.3), which deflect by
        // δθ = k⁻¹τ (eq 4.5) and move the foot by δX = Jδθ (eq 4.2); K must map δX back to f.
        let j = Matrix3::new(0.1, -0.3, 0.05, 0.4, 0.2, -0.1, 0.0, 0.35, 0.3);
        let k = [120.0, 90.0, 150.0];
        let stiff = limb_stiffness(&dynamic(&j), &k).unwrap();
        let f = Vector3::new(3.0, -20.0, 7.0);
        let tau = j.transpose() * f;
        let dtheta = Vector3::new(tau.x / k[0], tau.y / k[1], tau.z / k[2]);
        let dx = j * dtheta;
        assert!((stiff * dx - f).norm() < 1e-9);
        assert!((stiff - stiff.transpose()).norm() < 1e-9);
    }

    #[test]
    fn flexures_add_compliance_in_series() {
        // A force f bends each flexure by j_fᵀf / k_f, which moves the foot by j_f times
        // that, on top of the joints' J k⁻¹ Jᵀ f: K must map the sum back to f.
        let j = Matrix3::new(0.1, -0.3, 0.05, 0.4, 0.2, -0.1, 0.0, 0.35, 0.3);
        let k = [120.0, 90.0, 150.0];
        let flex = [(Vector3::new(0.0, 0.2, -0.1), 400.0), (Vector3::new(0.1, 0.0, 0.3), 250.0)];
        let stiff = limb_stiffness_with_structure(&dynamic(&j), &k, &flex).unwrap();
        let f = Vector3::new(3.0, -20.0, 7.0);
        let tau = j.transpose() * f;
        let mut dx = j * Vector3::new(tau.x / k[0], tau.y / k[1], tau.z / k[2]);
        for (jf, kf) in &flex {
            dx += jf * (jf.dot(&f) / kf);
        }
        assert!((stiff * dx - f).norm() < 1e-9);
        // Softer than the joints alone in every direction.
        let rigid = limb_stiffness(&dynamic(&j), &k).unwrap();
        assert!((rigid - stiff).symmetric_eigenvalues().iter().all(|e| *e > -1e-9));
    }

    #[test]
    fn singular_posture_has_no_stiffness() {
        let j = Matrix3::new(1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0, 1.0);
        assert!(limb_stiffness(&dynamic(&j), &[1.0, 1.0, 1.0]).is_none());
    }

    fn feet(n: usize) -> Vec<FootCompliance> {
        (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                let k = Matrix3::new(3000.0, 200.0, -100.0, 200.0, 1500.0, 300.0, -100.0, 300.0, 2000.0);
                FootCompliance { position: Vector3::new(0.5 * a.cos(), 0.6 * a.sin(), -0.1), stiffness: k, weight_offset: Vector3::new(0.0, 0.0, 0.5 * i as f64) }
            })
            .collect()
    }

    #[test]
    fn solution_is_in_static_equilibrium_for_any_number_of_feet() {
        for n in [3, 4, 5, 6, 8] {
            let feet = feet(n);
            let load = gravity_load(10.3, &Vector3::new(0.01, -0.02, 0.0), 9.81);
            let walls: Vec<_> = feet.iter().map(|f| -f.position.normalize() * 0.02).collect();
            let s = solve(&feet, &load, &walls).unwrap();
            // Eq 4.15-4.16: forces and moments balance the load.
            let total: Vector3<f64> = s.forces.iter().sum();
            let moment: Vector3<f64> = feet.iter().zip(&s.forces).map(|(f, fi)| f.position.cross(fi)).sum();
            assert!((total + load.fixed_rows::<3>(0)).norm() < 1e-9, "{n} feet: {total}");
            assert!((moment + load.fixed_rows::<3>(3)).norm() < 1e-9, "{n} feet: {moment}");
        }
    }

    #[test]
    fn a_rigid_body_motion_of_the_walls_moves_the_body_without_forces() {
        // If every wall deflection is what a small rigid motion of the body would give,
        // the body follows it and no foot is deformed (no load, no leg weight).
        let mut feet = feet(6);
        for f in &mut feet {
            f.weight_offset = Vector3::zeros();
        }
        let motion = Vector6::new(0.003, -0.002, 0.001, 0.01, -0.02, 0.015);
        let walls: Vec<_> = feet.iter().map(|f| f.rigid_map() * motion).collect();
        let s = solve(&feet, &Vector6::zeros(), &walls).unwrap();
        assert!((s.body_deflection - motion).norm() < 1e-12);
        assert!(s.forces.iter().all(|f| f.norm() < 1e-9));
    }

    #[test]
    fn two_feet_on_a_line_cannot_hold_a_moment() {
        let mut f = feet(2);
        f[0].position = Vector3::new(0.5, 0.0, 0.0);
        f[1].position = Vector3::new(-0.5, 0.0, 0.0);
        // Rotation about the line through both feet is unresisted: A is singular.
        for x in &mut f {
            x.stiffness = Matrix3::identity() * 1000.0;
        }
        assert!(solve(&f, &Vector6::zeros(), &[Vector3::zeros(), Vector3::zeros()]).is_none());
    }
}
