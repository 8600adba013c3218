//! Kinematic chains read from a URDF: any limb, any number of revolute, continuous or
//! prismatic joints (issue #12's general limbs). A chain runs from a root link (the
//! body) to a tip link; fixed joints on the way are merged into the transforms between
//! the moving ones, `<mimic>` joints follow the joint they copy, and joint axes and zero
//! offsets come from the URDF's own frames. It gives forward kinematics, the position
//! Jacobian of any point of the tip (`δp = J δq`, eq 4.2 for any N: `τ = Jᵀf`, eq 4.3),
//! and numerical inverse kinematics: damped least squares (Levenberg-Marquardt) from
//! several seeds, inside the joint limits, keeping the solution nearest a reference
//! posture.
//!
//! Weighed against the `k` crate (URDF chains, Jacobian, a Jacobian IK solver): it keeps
//! the joint state in its node graph (set positions, then update transforms), where a
//! `RobotModel` is an immutable value shared by planners and worker threads, and its IK
//! runs from the current state without limit-aware seeds or a choice among branches.

use crate::RobotError;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::path::Path;

/// How a chain joint moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Rotation about the axis, rad (continuous joints: limits ±∞).
    Revolute,
    /// Translation along the axis, m.
    Prismatic,
}

/// One moving joint of a chain.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    /// URDF joint name.
    pub name: String,
    pub motion: Motion,
    /// Pose of the joint frame in the previous joint's frame (the root's for the first),
    /// with the fixed joints between them merged in.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// `[lower, upper]` (rad or m).
    pub limits: [f64; 2],
    /// A mimic joint: it moves as `multiplier · q[master] + offset`, `master` an index
    /// into the chain's coordinates (see [`Chain::coordinates`]).
    pub mimic: Option<(usize, f64, f64)>,
}

/// A serial chain from `root` to `tip`.
#[derive(Debug, Clone)]
pub struct Chain {
    pub root: String,
    pub tip: String,
    pub joints: Vec<ChainJoint>,
    /// Pose of the tip link's frame in the last joint's frame (fixed joints merged).
    pub tip_offset: Isometry3<f64>,
}

/// Settings of the inverse kinematics.
#[derive(Debug, Clone, Copy)]
pub struct IkSettings {
    /// Accepted distance to the target, m.
    pub tolerance: f64,
    /// Iterations per seed.
    pub iterations: usize,
    /// Seeds besides the reference (deterministic, spread over the limits).
    pub seeds: usize,
    /// Starting damping λ of `Δq = Jᵀ(JJᵀ + λ²I)⁻¹ e`, m (adapted as Levenberg-Marquardt).
    pub damping: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        IkSettings { tolerance: 1e-8, iterations: 200, seeds: 16, damping: 1e-2 }
    }
}

const PRIMES: [usize; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];

/// The van der Corput radical inverse of `i` in base `b`, in [0, 1).
fn radical_inverse(mut i: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), r)
}

impl Chain {
    /// The chain of `urdf` (read from `path`, for errors) from link `root` to link `tip`.
    pub fn from_urdf(urdf: &urdf_rs::Robot, path: &Path, root: &str, tip: &str) -> Result<Chain, RobotError> {
        let field = format!("chain {root} -> {tip}");
        let bad = |m: String| RobotError::invalid(path, field.clone(), m);
        for link in [root, tip] {
            if !urdf.links.iter().any(|l| l.name == link) {
                return Err(bad(format!("no link `{link}` in the URDF")));
            }
        }
        // Walk up from the tip to the root.
        let mut path_joints = Vec::new();
        let mut at = tip.to_string();
        while at != root {
            let j = urdf.joints.iter().find(|j| j.child.link == at).ok_or_else(|| bad(format!("link `{at}` has no parent joint: `{tip}` does not hang from `{root}`")))?;
            path_joints.push(j);
            at = j.parent.link.clone();
            if path_joints.len() > urdf.joints.len() {
                return Err(bad("the joints form a loop".into()));
            }
        }
        path_joints.reverse();
        let mut joints: Vec<ChainJoint> = Vec::new();
        let mut pending = Isometry3::identity();
        for j in &path_joints {
            let origin = pending * pose(&j.origin);
            let motion = match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    pending = origin;
                    continue;
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Motion::Revolute,
                urdf_rs::JointType::Prismatic => Motion::Prismatic,
                ref other => return Err(bad(format!("joint `{}` is {other:?}: a limb's joints are revolute, continuous, prismatic or fixed", j.name))),
            };
            let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            if !(a.norm() > 1e-9) || !a.iter().all(|x| x.is_finite()) {
                return Err(bad(format!("joint `{}` has no usable axis", j.name)));
            }
            let limits = match j.joint_type {
                urdf_rs::JointType::Continuous => [f64::NEG_INFINITY, f64::INFINITY],
                _ => [j.limit.lower, j.limit.upper],
            };
            if !(limits[0] <= limits[1]) {
                return Err(bad(format!("joint `{}`: lower limit {} above upper {}", j.name, limits[0], limits[1])));
            }
            joints.push(ChainJoint { name: j.name.clone(), motion, origin, axis: Unit::new_normalize(a), limits, mimic: None });
            pending = Isometry3::identity();
        }
        // Mimic joints follow a joint of the same chain.
        for k in 0..joints.len() {
            let Some(m) = path_joints.iter().find(|j| j.name == joints[k].name).and_then(|j| j.mimic.clone()) else { continue };
            let master = joints.iter().position(|c| c.name == m.joint).ok_or_else(|| bad(format!("joint `{}` mimics `{}`, which is not a joint of this chain", joints[k].name, m.joint)))?;
            if joints[master].mimic.is_some() || master == k {
                return Err(bad(format!("joint `{}` mimics `{}`, itself a mimic joint (a mimic cycle or chain)", joints[k].name, m.joint)));
            }
            joints[k].mimic = Some((master, m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0)));
        }
        // Coordinates are the non-mimic joints: re-index masters.
        let coord: Vec<Option<usize>> = {
            let mut n = 0;
            joints.iter().map(|j| if j.mimic.is_none() { n += 1; Some(n - 1) } else { None }).collect()
        };
        for j in &mut joints {
            if let Some((m, a, b)) = j.mimic {
                let c = coord[m].ok_or_else(|| bad(format!("joint `{}` mimics a mimic joint", j.name)))?;
                j.mimic = Some((c, a, b));
            }
        }
        Ok(Chain { root: root.into(), tip: tip.into(), joints, tip_offset: pending })
    }

    /// The chain's coordinates: its joints but the mimic ones, in order from the root.
    pub fn coordinates(&self) -> Vec<&ChainJoint> {
        self.joints.iter().filter(|j| j.mimic.is_none()).collect()
    }

    /// Number of coordinates (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.iter().filter(|j| j.mimic.is_none()).count()
    }

    /// For each joint (mimic joints included), the coordinate it moves with and how
    /// much: `(k, 1)` for the k-th coordinate, `(master, multiplier)` for a mimic joint.
    pub fn coordinate_of(&self) -> Vec<(usize, f64)> {
        self.coordinate_each().collect()
    }

    /// [`Chain::coordinate_of`] joint by joint, without a vector (hot paths).
    pub fn coordinate_each(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        let mut k = 0;
        self.joints.iter().map(move |j| match j.mimic {
            None => {
                k += 1;
                (k - 1, 1.0)
            }
            Some((m, a, _)) => (m, a),
        })
    }

    /// Each joint's value (mimic joints included) from the coordinates `q`.
    pub fn joint_values(&self, q: &[f64]) -> Vec<f64> {
        self.joints.iter().zip(self.coordinate_each()).map(|(j, (c, _))| match j.mimic {
            None => q[c],
            Some((m, a, b)) => a * q[m] + b,
        }).collect()
    }

    /// Each joint's frame (at its origin, before it moves) and the tip's frame, in the
    /// root frame, at coordinates `q`.
    pub fn frames(&self, q: &[f64]) -> (Vec<Isometry3<f64>>, Isometry3<f64>) {
        assert_eq!(q.len(), self.dof(), "chain {} -> {}: one coordinate per joint", self.root, self.tip);
        let values = self.joint_values(q);
        let mut t = Isometry3::identity();
        let mut frames = Vec::with_capacity(self.joints.len());
        for (j, v) in self.joints.iter().zip(values) {
            t *= j.origin;
            frames.push(t);
            t *= motion(j, v);
        }
        (frames, t * self.tip_offset)
    }

    /// The point `at` of the tip link (its frame) in the root frame, at coordinates `q`.
    pub fn point(&self, q: &[f64], at: &Point3<f64>) -> Point3<f64> {
        self.frames(q).1 * at
    }

    /// The 3×N Jacobian `dp/dq` of the tip's point `at` (root frame): column `a × (p − o)`
    /// for a revolute joint, `a` for a prismatic one; a mimic joint adds its multiplier
    /// times its column to its master's.
    pub fn jacobian(&self, q: &[f64], at: &Point3<f64>) -> DMatrix<f64> {
        let (frames, tip) = self.frames(q);
        self.jacobian_at(&frames, &(tip * at), usize::MAX)
    }

    /// The coordinates that put the tip's point `at` on `target` (root frame): damped
    /// least squares from `reference`, each step clamped to the limits, and its answer
    /// if it reaches the target (the branch the reference is in); else from
    /// `settings.seeds` more seeds spread over the limits, and of those that reach the
    /// target the nearest `reference` (by the sum of squared differences: continuous
    /// joints are not wrapped; mimic joints follow their masters and their own limits
    /// are not checked).
    /// `limb` names the chain in the error when none reaches it.
    pub fn inverse(&self, limb: &str, target: &Point3<f64>, at: &Point3<f64>, reference: &[f64], settings: &IkSettings) -> Result<Vec<f64>, RobotError> {
        let limits: Vec<[f64; 2]> = self.coordinates().iter().map(|j| j.limits).collect();
        levenberg_marquardt(limb, &limits, target, &|q| self.point(q, at), &|q| self.jacobian(q, at), reference, settings)
    }

    /// The pose of each joint's child link (after the joint moves) in the root frame, at
    /// coordinates `q`.
    pub fn link_frames(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let values = self.joint_values(q);
        let mut t = Isometry3::identity();
        self.joints.iter().zip(values).map(|(j, v)| {
            t = t * j.origin * motion(j, v);
            t
        }).collect()
    }

    /// The 3×N Jacobian of the point `p` (root frame) moving with the chain's joints up
    /// to joint `upto` (an index into [`Chain::joints`]), at coordinates `q`.
    pub fn point_jacobian(&self, q: &[f64], p: &Point3<f64>, upto: usize) -> DMatrix<f64> {
        self.jacobian_at(&self.frames(q).0, p, upto)
    }

    /// As [`Chain::point_jacobian`], from the joints' `frames` ([`Chain::frames`]).
    pub fn jacobian_at(&self, frames: &[Isometry3<f64>], p: &Point3<f64>, upto: usize) -> DMatrix<f64> {
        let mut jac = DMatrix::zeros(3, self.dof());
        self.jacobian_columns(frames, p, upto, |c, col| {
            let mut dst = jac.column_mut(c);
            dst += col;
        });
        jac
    }

    /// The columns of [`Chain::jacobian_at`] as they are made, without a matrix: `add(c,
    /// column)` for each joint up to `upto`, `c` its coordinate (a mimic joint's column,
    /// times its multiplier, given to its master's), for callers that place them in a
    /// larger Jacobian (a linkage's tree coordinates).
    pub fn jacobian_columns(&self, frames: &[Isometry3<f64>], p: &Point3<f64>, upto: usize, mut add: impl FnMut(usize, Vector3<f64>)) {
        for (s, ((j, f), (c, m))) in self.joints.iter().zip(frames).zip(self.coordinate_each()).enumerate() {
            if s > upto {
                break;
            }
            let a = f.rotation * j.axis.into_inner();
            let col = match j.motion {
                Motion::Revolute => a.cross(&(p - f * Point3::origin())),
                Motion::Prismatic => a,
            };
            add(c, col * m);
        }
    }
}

/// The transform a joint adds when it moves by `v` (rad or m).
fn motion(j: &ChainJoint, v: f64) -> Isometry3<f64> {
    match j.motion {
        Motion::Revolute => Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&j.axis, v)),
        Motion::Prismatic => Isometry3::from_parts(Translation3::from(j.axis.into_inner() * v), UnitQuaternion::identity()),
    }
}

/// Levenberg-Marquardt on any limb whose point is `point(q)` with Jacobian `jacobian(q)`
/// (3×N), inside `limits`: [`Chain::inverse`]'s search, for serial chains and closed
/// linkages alike. A `point` that is not finite (a linkage that cannot close there) is a
/// miss.
pub(crate) fn levenberg_marquardt(
    limb: &str,
    limits: &[[f64; 2]],
    target: &Point3<f64>,
    point: &dyn Fn(&[f64]) -> Point3<f64>,
    jacobian: &dyn Fn(&[f64]) -> DMatrix<f64>,
    reference: &[f64],
    settings: &IkSettings,
) -> Result<Vec<f64>, RobotError> {
    let n = limits.len();
    if reference.len() != n {
        return Err(RobotError::Unreachable { limb: format!("{limb} (a reference of {} coordinates for {n} joints)", reference.len()), target: [target.x, target.y, target.z], miss: f64::INFINITY });
    }
    let clamp = |q: &mut [f64]| {
        for (v, l) in q.iter_mut().zip(limits) {
            *v = v.clamp(l[0], l[1]);
        }
    };
    let distance = |q: &[f64]| -> f64 {
        let d = (target - point(q)).norm();
        if d.is_finite() { d } else { f64::INFINITY }
    };
    let mut seeds = vec![reference.to_vec()];
    for s in 1..=settings.seeds {
        // A Halton sequence (base the k-th prime for joint k): seeds spread evenly over
        // the limits (continuous joints over ±π).
        let seed: Vec<f64> = limits.iter().enumerate().map(|(k, l)| {
            let f = radical_inverse(s, PRIMES[k % PRIMES.len()]);
            let (lo, hi) = (l[0].max(-std::f64::consts::PI), l[1].min(std::f64::consts::PI));
            lo + f * (hi - lo)
        }).collect();
        seeds.push(seed);
    }
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut closest = f64::INFINITY;
    let accept = settings.tolerance;
    for (seed_index, mut q) in seeds.into_iter().enumerate() {
        clamp(&mut q);
        // The damping grows while a step would not bring the point nearer (a limit, a
        // singular posture) and shrinks while it does.
        let mut lambda = settings.damping;
        let mut miss = distance(&q);
        for _ in 0..settings.iterations {
            if !(miss.is_finite()) || miss < accept {
                break;
            }
            let e = DVector::from_column_slice((target - point(&q)).as_slice());
            let j_full = jacobian(&q);
            let mut improved = false;
            for _ in 0..12 {
                // A coordinate at a limit that the step would push past is held there
                // (its column dropped), and the step solved again for the rest.
                let mut j = j_full.clone();
                let mut dq = DVector::zeros(n);
                for _ in 0..=n {
                    let Some(inv) = (&j * j.transpose() + DMatrix::identity(3, 3) * (lambda * lambda)).try_inverse() else { break };
                    dq = j.transpose() * inv * &e;
                    let mut held = false;
                    for k in 0..n {
                        let [lo, hi] = limits[k];
                        if j.column(k).norm() > 0.0 && ((q[k] <= lo && dq[k] < 0.0) || (q[k] >= hi && dq[k] > 0.0)) {
                            j.column_mut(k).fill(0.0);
                            held = true;
                        }
                    }
                    if !held {
                        break;
                    }
                }
                let mut next = q.clone();
                for k in 0..n {
                    next[k] += dq[k];
                }
                clamp(&mut next);
                let m = distance(&next);
                if m < miss {
                    (q, miss, improved) = (next, m, true);
                    lambda = (lambda / 3.0).max(1e-9);
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        closest = closest.min(miss);
        if miss < accept && best.is_none() && closest == miss && seed_index == 0 {
            // The reference's own branch: Levenberg-Marquardt moved continuously from it.
            // The spread seeds are for when it does not reach.
            return Ok(q);
        }
        if miss < accept {
            let d: f64 = q.iter().zip(reference).map(|(a, b)| (a - b).powi(2)).sum();
            if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                best = Some((d, q));
            }
        }
    }
    best.map(|(_, q)| q).ok_or(RobotError::Unreachable { limb: limb.into(), target: [target.x, target.y, target.z], miss: closest })
}
