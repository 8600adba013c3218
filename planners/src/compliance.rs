//! The compliance (stiffness) model of dissertation chapter 4.

use nalgebra::Matrix3;

/// Limb stiffness by the virtual joint method, eq 4.7: `K = (J k⁻¹ Jᵀ)⁻¹`, with `J` the
/// 3x3 foot Jacobian at the contact point (eq 4.2) and `k = diag(k_i)` the joint
/// stiffnesses (eq 4.6, N·m/rad). Returns N/m, or `None` at a singular posture.
pub fn limb_stiffness(jacobian: &Matrix3<f64>, joint_stiffness: &[f64; 3]) -> Option<Matrix3<f64>> {
    let k_inv = Matrix3::from_diagonal(&nalgebra::Vector3::from(joint_stiffness.map(|k| 1.0 / k)));
    (jacobian * k_inv * jacobian.transpose()).try_inverse()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn stiffness_reproduces_joint_springs() {
        // A force f at the foot loads the joints with τ = Jᵀf (eq 4.3), which deflect by
        // δθ = k⁻¹τ (eq 4.5) and move the foot by δX = Jδθ (eq 4.2); K must map δX back to f.
        let j = Matrix3::new(0.1, -0.3, 0.05, 0.4, 0.2, -0.1, 0.0, 0.35, 0.3);
        let k = [120.0, 90.0, 150.0];
        let stiff = limb_stiffness(&j, &k).unwrap();
        let f = Vector3::new(3.0, -20.0, 7.0);
        let tau = j.transpose() * f;
        let dtheta = Vector3::new(tau.x / k[0], tau.y / k[1], tau.z / k[2]);
        let dx = j * dtheta;
        assert!((stiff * dx - f).norm() < 1e-9);
        assert!((stiff - stiff.transpose()).norm() < 1e-9);
    }

    #[test]
    fn singular_posture_has_no_stiffness() {
        let j = Matrix3::new(1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0, 1.0);
        assert!(limb_stiffness(&j, &[1.0, 1.0, 1.0]).is_none());
    }
}
