//! Each limb's reachable set, as the posture planner sees it: a box in the body frame
//! inside which the limb's inverse kinematics reaches every contact point within its
//! joint limits (issue 18, item 3).
//!
//! Eq 5.16's workspace ball `‖pᵢ − p_B − R(Θ)vᵢ‖ ≤ ΔFK` is a ball about the foot's
//! nominal place; the leg's true reachable set (section 5.1.3: the forward kinematics
//! under the joint limits) is not a ball, and not convex. A plan inside the ball can ask
//! a femur for more than its limit (walls 1.15 m apart: RM's femur would need −1.632 rad
//! of its ±1.6 for a swing). The planner keeps each contact point, and the point its
//! swing lifts to, in a convex inner approximation of the reachable set as well: an
//! axis-aligned box of the body frame grown from the nominal place face by face, a face
//! moving out only while every point of a grid on it is reached by the inverse
//! kinematics, then shrunk by a margin (the planned deflections, the linearised
//! rotation). A box is convex, so a swing's straight line between two points inside is
//! inside too.

use nalgebra::{Point3, Vector3};
use robots::LegKinematics;

/// How a limb's box is grown.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReachSettings {
    /// Whether the posture planner keeps the feet inside their boxes (off: the
    /// dissertation's workspace ball alone).
    pub enabled: bool,
    /// How far a face moves per growth step, m.
    pub step: f64,
    /// Points per side of the grid checked on a face.
    pub grid: usize,
    /// Largest distance of a face from the nominal place, m (none, the default: the
    /// workspace ball's radius and the clearance, all the planner can use).
    pub extent: Option<f64>,
    /// What the grown box is shrunk by on every face, m.
    pub margin: f64,
    /// Swing clearance kept reachable: each foothold lifted by this along its surface's
    /// normal is inside the box too, m (the gait lifts as high as its `lift_height`
    /// where the leg reaches, and no lower than this).
    pub clearance: f64,
}

impl Default for ReachSettings {
    fn default() -> Self {
        ReachSettings { enabled: true, step: 0.005, grid: 5, extent: None, margin: 0.008, clearance: 0.01 }
    }
}

/// How many steps the faces along the climb grow for each step of the others.
pub const PRIMARY_RATE: usize = 2;

/// A limb's box: contact points `lo ≤ p ≤ hi` (body frame, per axis) are reached.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReachBox {
    pub lo: Vector3<f64>,
    pub hi: Vector3<f64>,
}

impl ReachBox {
    /// Whether `p` (body frame) is inside, within `tol`.
    pub fn contains(&self, p: &Point3<f64>, tol: f64) -> bool {
        (0..3).all(|k| p[k] >= self.lo[k] - tol && p[k] <= self.hi[k] + tol)
    }

    /// How far `p` is outside (0 inside), m.
    pub fn excess(&self, p: &Point3<f64>) -> f64 {
        (0..3).map(|k| (self.lo[k] - p[k]).max(p[k] - self.hi[k]).max(0.0)).fold(0.0, f64::max)
    }

    /// Shrunk by `d` on every face, toward `keep` where a side would cross it.
    pub fn shrunk(&self, d: f64, keep: &Point3<f64>) -> ReachBox {
        let mut b = *self;
        for k in 0..3 {
            b.lo[k] = (b.lo[k] + d).min(keep[k]);
            b.hi[k] = (b.hi[k] - d).max(keep[k]);
        }
        b
    }
}

/// The box of contact points `kin` reaches touching in direction `toward` (body frame)
/// about `nominal` (body frame), no face farther than `extent` from it; `None` if
/// `nominal` itself is out of reach. The faces grow together, a step each in turn, those
/// of the axis nearest `along` (body frame: the way the climb moves the feet through the
/// body, where a box must be long) [`PRIMARY_RATE`] steps at a time.
pub fn inner_box(kin: &LegKinematics, nominal: &Point3<f64>, toward: &Vector3<f64>, along: &Vector3<f64>, extent: f64, s: &ReachSettings) -> Option<ReachBox> {
    let reached = |p: &Point3<f64>| kin.inverse_contact(p, toward).is_ok();
    if !reached(nominal) {
        return None;
    }
    let (mut lo, mut hi) = (nominal.coords, nominal.coords);
    let n = s.grid.max(2);
    // The face of the box [lo, hi] at `side` of axis `k` (its other two axes gridded).
    let face_reached = |lo: &Vector3<f64>, hi: &Vector3<f64>, k: usize, at: f64| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        (0..n).all(|u| {
            (0..n).all(|v| {
                let mut p = Vector3::zeros();
                p[k] = at;
                p[a] = lo[a] + (hi[a] - lo[a]) * u as f64 / (n - 1) as f64;
                p[b] = lo[b] + (hi[b] - lo[b]) * v as f64 / (n - 1) as f64;
                reached(&Point3::from(p))
            })
        })
    };
    let first = (0..3).max_by(|&a, &b| along[a].abs().total_cmp(&along[b].abs())).unwrap_or(2);
    let mut open = [[true; 2]; 3];
    while open.iter().flatten().any(|o| *o) {
        for k in 0..3 {
            for _ in 0..if k == first { PRIMARY_RATE } else { 1 } {
                for side in 0..2 {
                    if !open[k][side] {
                        continue;
                    }
                    let at = if side == 0 { lo[k] - s.step } else { hi[k] + s.step };
                    if (at - nominal[k]).abs() > extent + 1e-12 || !face_reached(&lo, &hi, k, at) {
                        open[k][side] = false;
                        continue;
                    }
                    if side == 0 {
                        lo[k] = at;
                    } else {
                        hi[k] = at;
                    }
                }
            }
        }
    }
    Some(ReachBox { lo, hi }.shrunk(s.margin, nominal))
}

#[cfg(test)]
mod tests {
    use super::*;
    use robots::chain::Chain;

    /// A leg written here: `joints` revolute joints (yaw, then pitches), limits ±`limit`.
    fn leg(joints: usize, limit: f64) -> LegKinematics {
        let mut urdf = String::from(r#"<robot name="t"><link name="body"/>"#);
        let lengths = [0.06, 0.2, 0.25, 0.12];
        for k in 0..joints {
            let (axis, xyz) = if k == 0 { ("0 0 1", "0.1 0.2 0".to_string()) } else { ("0 1 0", format!("{} 0 0", lengths[k - 1])) };
            urdf += &format!(
                r#"<link name="l{k}"/><joint name="j{k}" type="revolute"><parent link="{}"/><child link="l{k}"/><origin xyz="{xyz}" rpy="0 0 {}"/><axis xyz="{axis}"/><limit lower="-{limit}" upper="{limit}" effort="1" velocity="1"/></joint>"#,
                if k == 0 { "body".to_string() } else { format!("l{}", k - 1) },
                if k == 0 { 0.7 } else { 0.0 }
            );
        }
        urdf += "</robot>";
        let robot = urdf_rs::read_from_string(&urdf).unwrap();
        let chain = Chain::from_urdf(&robot, std::path::Path::new("t.urdf"), "body", &format!("l{}", joints - 1)).unwrap();
        let reference: Vec<f64> = (0..joints)
            .map(|k| {
                if k == 0 {
                    0.0
                } else if k % 2 == 1 {
                    -0.4
                } else {
                    0.8
                }
            })
            .collect();
        let masses = vec![(0.3, Vector3::zeros()); joints];
        LegKinematics::new("T", chain, Point3::new(lengths[joints - 1], 0.0, 0.0), 0.01, vec![[-limit, limit]; joints], masses, reference)
    }

    /// Every point of the box is reached (sampled far finer than the growth's grid), and
    /// no face could have grown: a step beyond it (and the margin) some point is not.
    fn check(kin: &LegKinematics, s: &ReachSettings) -> ReachBox {
        let q0: Vec<f64> = kin.reference.clone();
        let toward = Vector3::new(0.0, 0.0, -1.0);
        let nominal = kin.foot_center(&q0) + toward * kin.foot_radius;
        let extent = 0.12;
        if let Err(e) = kin.inverse_contact(&nominal, &toward) {
            panic!("{e} at {nominal:?} q {q0:?}");
        }
        let b = inner_box(kin, &nominal, &toward, &Vector3::z(), extent, s).expect("the nominal place is reached");
        assert!(b.contains(&nominal, 0.0));
        let n = 9;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let f = |a: usize, axis: usize| b.lo[axis] + (b.hi[axis] - b.lo[axis]) * a as f64 / (n - 1) as f64;
                    let p = Point3::new(f(i, 0), f(j, 1), f(k, 2));
                    assert!(kin.inverse_contact(&p, &toward).is_ok(), "{p:?} inside {b:?} is not reached");
                }
            }
        }
        let grown = ReachBox { lo: b.lo.add_scalar(-s.margin), hi: b.hi.add_scalar(s.margin) };
        for axis in 0..3 {
            for side in 0..2 {
                let at = if side == 0 { grown.lo[axis] - s.step } else { grown.hi[axis] + s.step };
                if (at - nominal[axis]).abs() > extent {
                    continue;
                }
                let (a, c) = ((axis + 1) % 3, (axis + 2) % 3);
                let m = s.grid;
                let blocked = (0..m).any(|u| {
                    (0..m).any(|v| {
                        let mut p = nominal;
                        p[axis] = at;
                        p[a] = grown.lo[a] + (grown.hi[a] - grown.lo[a]) * u as f64 / (m - 1) as f64;
                        p[c] = grown.lo[c] + (grown.hi[c] - grown.lo[c]) * v as f64 / (m - 1) as f64;
                        kin.inverse_contact(&p, &toward).is_err()
                    })
                });
                assert!(blocked, "axis {axis} side {side}: the face could have grown");
            }
        }
        b
    }

    #[test]
    fn a_three_joint_leg_reaches_all_of_its_box() {
        let s = ReachSettings::default();
        let kin = leg(3, 1.6);
        assert!(kin.analytic.is_some(), "the closed form");
        let b = check(&kin, &s);
        // Tight joint limits give a smaller box.
        let small = check(&leg(3, 1.0), &s);
        assert!((small.hi - small.lo).norm() < (b.hi - b.lo).norm(), "{small:?} vs {b:?}");
    }

    #[test]
    fn a_four_joint_leg_reaches_all_of_its_box() {
        let kin = leg(4, 1.6);
        assert!(kin.analytic.is_none(), "the numerical inverse");
        let b = check(&kin, &ReachSettings { grid: 4, step: 0.01, ..ReachSettings::default() });
        assert!((0..3).all(|k| b.hi[k] - b.lo[k] > 0.02), "{b:?}");
    }
}
