//! The grasp state `s = [α, β, γ, λ]` of section 3.4 from the gripper's and the hold's
//! frames: α and β the gripper's tilt away from square to the surface, about the hold's
//! horizontal (u) and up-the-face (v) axes, γ its fingers' turn about the surface's
//! normal from the hold's horizontal axis (folded into [−π/2, π/2]: two fingers closing
//! either way are the same grasp), λ the surface's friction coefficient.

use nalgebra::{UnitQuaternion, Vector3};

/// A hold's surface frame (world axes): its horizontal axis, up-the-face axis and
/// outward normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceFrame {
    pub u: Vector3<f64>,
    pub v: Vector3<f64>,
    pub normal: Vector3<f64>,
}

impl SurfaceFrame {
    /// Hold `hold` of `world`: its grasp face's axes (along, up, out); `None` if its wall
    /// is not in the world.
    pub fn of_hold(world: &worlds::World, hold: usize) -> Option<SurfaceFrame> {
        let (_, _, _, axes) = world.holds[hold].placement(world)?;
        let m = axes.matrix();
        Some(SurfaceFrame { u: m.column(0).into(), v: m.column(1).into(), normal: m.column(2).into() })
    }
}

/// The grasp state of `gripper` on hold `hold` of `world`, its foot link turned by
/// `foot` (world from link): its approach and finger axes against the hold's frame, λ the
/// hold's friction.
pub fn gripper_state(gripper: &robots::gripper::Gripper, foot: &UnitQuaternion<f64>, world: &worlds::World, hold: usize) -> Option<[f64; 4]> {
    let frame = SurfaceFrame::of_hold(world, hold)?;
    Some(grasp_state(&(foot * gripper.approach), &(foot * gripper.across), &frame, world.holds[hold].mu))
}

/// The grasp state of a gripper pressing along `approach` with fingers closing along
/// `across` (both world, unit) on a surface `frame` of friction `mu`.
pub fn grasp_state(approach: &Vector3<f64>, across: &Vector3<f64>, frame: &SurfaceFrame, mu: f64) -> [f64; 4] {
    // Square: the approach is −normal. Tilt about u moves it along v; about v, along u.
    let into = -approach.dot(&frame.normal);
    let alpha = approach.dot(&frame.v).atan2(into);
    let beta = (-approach.dot(&frame.u)).atan2(into);
    let mut gamma = across.dot(&frame.v).atan2(across.dot(&frame.u));
    if gamma > std::f64::consts::FRAC_PI_2 {
        gamma -= std::f64::consts::PI;
    } else if gamma < -std::f64::consts::FRAC_PI_2 {
        gamma += std::f64::consts::PI;
    }
    [alpha, beta, gamma, mu]
}

/// The span of each state a dataset covers (`[α, β, γ, λ]` lows and highs): a grasp
/// outside it is outside the model's range.
pub fn data_range(samples: &[super::ShearSample]) -> [[f64; 2]; 4] {
    std::array::from_fn(|k| samples.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], s| [lo.min(s.state[k]), hi.max(s.state[k])]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn a_square_gripper_is_at_zero_and_its_tilts_and_turn_read_back() {
        let frame = SurfaceFrame { u: Vector3::x(), v: Vector3::z(), normal: -Vector3::y() };
        // Square: pressing along +y (into a wall facing −y), fingers along u.
        let (a0, c0) = (Vector3::y(), Vector3::x());
        let s = grasp_state(&a0, &c0, &frame, 0.8);
        assert!(s[..3].iter().all(|x| x.abs() < 1e-12) && s[3] == 0.8, "{s:?}");
        // Tilted 0.3 rad about u, then 0.2 about v (small, separate), turned 0.5 about n.
        let about = |axis: Vector3<f64>, angle: f64| Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        let s = grasp_state(&(about(frame.u, 0.3) * a0), &c0, &frame, 0.8);
        assert!((s[0].abs() - 0.3).abs() < 1e-12 && s[1].abs() < 1e-12, "{s:?}");
        let s = grasp_state(&(about(frame.v, 0.2) * a0), &c0, &frame, 0.8);
        assert!((s[1].abs() - 0.2).abs() < 1e-12 && s[0].abs() < 1e-12, "{s:?}");
        let turn = about(frame.normal, 0.5);
        let s = grasp_state(&a0, &(turn * c0), &frame, 0.8);
        assert!((s[2].abs() - 0.5).abs() < 1e-12, "{s:?}");
        // Fingers the other way round: the same grasp.
        let s2 = grasp_state(&a0, &(turn * -c0), &frame, 0.8);
        assert!((s2[2] - s[2]).abs() < 1e-12, "{s:?} {s2:?}");
    }
}
