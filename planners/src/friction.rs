//! Friction cones as the planners write them (eq 5.15): a surface's tangent directions,
//! and the inscribed pyramid that makes a cone linear.

use nalgebra::Vector3;

/// Facets of the friction pyramid: an octagon inscribed in the cone.
pub const FACETS: usize = 8;

/// Two unit tangents of a surface of normal `n`, with `n` a right-handed frame.
pub fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let t1 = n.cross(&if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
    (t1, n.cross(&t1))
}

/// The facets `aᵀf ≤ 0` of the pyramid of [`FACETS`] sides inscribed in the cone
/// `‖f_t‖ ≤ μ nᵀf` of a surface of normal `n` (μ already divided by any safety factor):
/// every force they admit the cone admits too, within `1 − cos(π/FACETS)` (8 %) of it.
pub fn pyramid(n: &Vector3<f64>, mu: f64) -> [Vector3<f64>; FACETS] {
    let (t1, t2) = tangents(n);
    let mu = mu * (std::f64::consts::PI / FACETS as f64).cos();
    std::array::from_fn(|q| {
        let a = 2.0 * std::f64::consts::PI * q as f64 / FACETS as f64;
        t1 * a.cos() + t2 * a.sin() - n * mu
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pyramid_lies_inside_its_cone_and_touches_it_between_facets() {
        let n = Vector3::new(0.0, -1.0, 0.0);
        let mu = 0.5;
        let facets = pyramid(&n, mu);
        let (t1, t2) = tangents(&n);
        for k in 0..360 {
            let a = (k as f64).to_radians();
            let t = t1 * a.cos() + t2 * a.sin();
            // The largest shear along t the pyramid admits under a unit normal force.
            let s = facets.iter().filter(|f| f.dot(&t) > 1e-12).map(|f| f.dot(&-n) / f.dot(&t)).fold(f64::INFINITY, f64::min);
            assert!(s <= mu + 1e-12, "{s} beyond the cone's {mu} at {k}°");
            assert!(s >= mu * (std::f64::consts::PI / FACETS as f64).cos() - 1e-12, "{s} at {k}°");
        }
        assert!(t1.dot(&n).abs() < 1e-12 && t2.dot(&n).abs() < 1e-12 && t1.cross(&t2).dot(&n) > 0.99);
    }
}
