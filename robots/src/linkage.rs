//! Closed linkages inside a leg (issue #12 item 2): SCALER's legs are 5-bar linkages,
//! two servos driving a parallel linkage (dissertation section 3.1, Fig 3.2: "a
//! 5-bar-linkage to increase the leg strength"). A URDF is a tree, so robot.toml names
//! each loop closure: two links and the point on each that coincide. The leg is then a
//! tree of chains from the body (one to the foot, two to each closure) whose coordinates
//! `u` are the leg's actuated joints `a` and its passive joints `p`, tied by the closure
//! constraints `φ(u) = 0` (one 3-vector a closure: the two points' distance).
//!
//! Everything the planners use is in the actuated coordinates. With `Φ = ∂φ/∂u` split
//! into `Φ_a` and `Φ_p`, a motion of the servos `δa` moves the passive joints by
//! `δp = −Φ_p⁺ Φ_a δa`, so `δu = S δa` with the actuation map `S = [I; −Φ_p⁺ Φ_a]`:
//! the foot's Jacobian is `J_a = J_u S` (eq 4.2 through the linkage), the servos'
//! torques for a foot force are `τ_a = J_aᵀ f` (eq 4.3, the closure's internal forces
//! doing no work), gravity's is `Sᵀ τ_g,u`, and the foot's compliance is
//! `J_a K_a⁻¹ J_aᵀ` (eq 4.7): the servos' stiffness mapped through the linkage. The
//! pseudo-inverse also takes the closure rows that are satisfied identically (a planar
//! 5-bar's out-of-plane row).

use crate::chain::Chain;
use nalgebra::{DMatrix, DVector, Point3, Vector3};

/// One loop closure: the point `points[0]` of link `links[0]` and `points[1]` of
/// `links[1]` (each in its link's frame, m) coincide.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopClosure {
    pub links: [String; 2],
    pub points: [Point3<f64>; 2],
    /// A planar loop's axis in `links[0]`'s frame (robot.toml `loops[].axis`).
    pub axis: Option<nalgebra::Unit<Vector3<f64>>>,
}

/// A leg with loop closures: its chains, coordinates and closures (module docs).
#[derive(Debug, Clone)]
pub struct Linkage {
    /// `chains[0]` runs from the body to the foot link; `chains[1 + 2c]` and
    /// `chains[2 + 2c]` from the body to closure `c`'s two links.
    pub chains: Vec<Chain>,
    /// The tree's coordinates: every moving joint of any chain but the mimic ones, the
    /// foot chain's first, then each closure's chains' new ones, in order from the body.
    pub coordinates: Vec<String>,
    /// The actuated coordinates (indices into `coordinates`), in order; and the passive.
    pub actuated: Vec<usize>,
    pub passive: Vec<usize>,
    pub closures: Vec<LoopClosure>,
    /// The tree's coordinates assembled at the leg's reference posture: every assembly
    /// starts from it, so a linkage keeps the assembly mode (elbow in or out) it has there.
    pub reference: Vec<f64>,
    /// For each chain, the index in `coordinates` of each of its coordinates.
    slots: Vec<Vec<usize>>,
    /// Each moving joint of the tree once: (chain, joint index in the chain, the mass it
    /// moves in kg, that mass's centre in its child link's frame in m).
    masses: Vec<(usize, usize, f64, Vector3<f64>)>,
    /// The last few assemblies, by their exact actuated posture.
    memo: Memo,
    /// The closed form, where the linkage is a planar loop of two passive joints.
    pub planar: Option<Planar>,
}

/// A planar loop in closed form (a 5-bar): one closure, each of its two chains ending in
/// a passive revolute joint, the two joints' axes parallel. The actuated joints place
/// the passive joints; each passive joint's link swings the closure point on a circle
/// about it, and the loop closes where the two circles meet, on the side it closes at
/// the reference (the assembly mode). Used in place of Gauss-Newton where
/// robots/tests/linkage.rs shows the two equal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar {
    /// Each side's passive joint: its index in `coordinates`, and in its chain's joints.
    side: [(usize, usize); 2],
    /// Which of the two intersections: +1 or −1 (`(n × d̂) · (C − base)` at the reference).
    mode: f64,
}

/// A closed posture and its actuation map.
pub type Assembly = std::sync::Arc<(Vec<f64>, DMatrix<f64>)>;

/// The last [`MEMO`] assemblies, keyed by the actuated angles' exact bits: a planner asks
/// for the foot, its Jacobian and gravity's torque at one posture, and the loops are
/// solved once. A pure function's memo: the answers are the same with or without it.
#[derive(Debug, Default)]
struct Memo(std::sync::Mutex<Vec<(Vec<u64>, Assembly)>>);

const MEMO: usize = 8;

impl Clone for Memo {
    fn clone(&self) -> Self {
        Memo::default()
    }
}

/// Largest step of the actuated coordinates between two assemblies, rad: a linkage is
/// followed from its reference in steps this small so Newton's method keeps the mode.
const ASSEMBLY_STEP: f64 = 0.5;
/// Closure error taken as closed, m.
const CLOSED: f64 = 1e-12;
/// The largest gap a closed linkage may keep where its passive joints cannot move the
/// points together any further, m: 10 µm (SCALER's ClimbSim model keeps 2 µm, its
/// 5-bars' frames rounded by its CAD export).
pub const GAP: f64 = 1e-5;

/// `A⁺ b` by the singular value decomposition, singular values below `1e-9` of the
/// largest taken as zero (the rows a linkage satisfies identically).
fn pseudo_solve(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    // The normal equations where `A` has full column rank and is well conditioned (the
    // passive joints of a linkage away from its singular postures), else the SVD.
    let ata = a.tr_mul(a);
    let hi = (0..ata.nrows()).map(|i| ata[(i, i)]).fold(0.0, f64::max);
    if let Some(chol) = ata.cholesky() {
        let lo = (0..chol.l_dirty().nrows()).map(|i| chol.l_dirty()[(i, i)].powi(2)).fold(f64::INFINITY, f64::min);
        if lo > 1e-8 * hi {
            return Some(chol.solve(&a.tr_mul(b)));
        }
    }
    let svd = a.clone().svd(true, true);
    let eps = 1e-9 * svd.singular_values.max();
    svd.solve(b, eps).ok()
}

impl Linkage {
    /// The linkage of `chains` (as [`Linkage::chains`]) with `closures`, `actuated` and
    /// `passive` naming its coordinates, `mass_of(joint)` the mass a joint moves and its
    /// centre, assembled at the actuated posture `reference` from the URDF's zero.
    /// Errors say what is wrong in words (the caller names the file and field).
    pub fn new(
        chains: Vec<Chain>,
        closures: Vec<LoopClosure>,
        actuated: &[String],
        passive: &[String],
        mass_of: impl Fn(&str) -> (f64, Vector3<f64>),
        reference: &[f64],
    ) -> Result<Linkage, String> {
        let mut coordinates: Vec<String> = Vec::new();
        let mut slots = Vec::new();
        for c in &chains {
            let s = c.coordinates().iter().map(|j| match coordinates.iter().position(|n| n == &j.name) {
                Some(k) => k,
                None => {
                    coordinates.push(j.name.clone());
                    coordinates.len() - 1
                }
            }).collect();
            slots.push(s);
        }
        let index = |n: &String| coordinates.iter().position(|c| c == n);
        let actuated_idx: Vec<usize> = actuated.iter().map(|n| index(n).ok_or_else(|| format!("`{n}` is not a joint of the leg's chains (to the foot and to its loop closures)"))).collect::<Result<_, _>>()?;
        let passive_idx: Vec<usize> = passive.iter().map(|n| index(n).ok_or_else(|| format!("passive joint `{n}` is not a joint of the leg's chains (to the foot and to its loop closures)"))).collect::<Result<_, _>>()?;
        let expected: Vec<&String> = coordinates.iter().filter(|c| !passive.contains(c)).collect();
        if actuated.iter().collect::<Vec<_>>() != expected {
            return Err(format!(
                "lists {actuated:?}, but with passive joints {passive:?} the leg's linkage is actuated by {expected:?} (every revolute, continuous or prismatic joint of the chains to the foot and to the loop closures, in that order, but the mimic and the passive ones)"
            ));
        }
        let mut masses = Vec::new();
        let mut seen: Vec<&str> = Vec::new();
        for (ci, c) in chains.iter().enumerate() {
            for (ji, j) in c.joints.iter().enumerate() {
                if !seen.contains(&j.name.as_str()) {
                    seen.push(&j.name);
                    let (m, com) = mass_of(&j.name);
                    masses.push((ci, ji, m, com));
                }
            }
        }
        let mut linkage = Linkage { chains, coordinates, actuated: actuated_idx, passive: passive_idx, closures, reference: Vec::new(), slots, masses, memo: Memo::default(), planar: None };
        linkage.reference = vec![0.0; linkage.coordinates.len()];
        let mut zero = linkage.reference.clone();
        let gap = linkage.residual(&zero).norm();
        if linkage.close(&mut zero).is_none() {
            return Err(format!(
                "the loop closures cannot close with the actuated joints at zero (they are {:.3} mm open with every joint at the URDF's zero, {:.3} mm after moving the passive joints): check the links and points",
                gap * 1e3,
                linkage.residual(&zero).norm() * 1e3
            ));
        }
        let closed = linkage.follow(&zero, reference).ok_or("the linkage cannot close at the leg's reference posture (`reference`, else `rest`)")?;
        let phi_p = linkage.constraint_jacobian(&closed).select_columns(&linkage.passive);
        let rank = phi_p.clone().svd(false, false).rank(1e-9 * phi_p.norm().max(1e-300));
        if rank < linkage.passive.len() {
            return Err(format!(
                "the loop closures fix {rank} of its {} passive joints: the others would swing freely (add a closure, or give them servos)",
                linkage.passive.len()
            ));
        }
        linkage.reference = closed;
        linkage.planar = linkage.recognise_planar();
        Ok(linkage)
    }

    /// Chain `c`'s coordinates out of the tree's `u`.
    pub fn chain_coordinates(&self, c: usize, u: &[f64]) -> Vec<f64> {
        self.slots[c].iter().map(|&k| u[k]).collect()
    }

    /// The closures' gaps `φ(u)`: for each, its second point minus its first, root frame, m.
    pub fn residual(&self, u: &[f64]) -> DVector<f64> {
        self.closure_state(u).0
    }

    /// `Φ = ∂φ/∂u`, `3·closures × coordinates`.
    pub fn constraint_jacobian(&self, u: &[f64]) -> DMatrix<f64> {
        self.closure_state(u).1
    }

    /// `φ(u)` and `Φ(u)` together, each chain's frames computed once.
    fn closure_state(&self, u: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let mut r = DVector::zeros(3 * self.closures.len());
        let mut phi = DMatrix::zeros(3 * self.closures.len(), self.coordinates.len());
        for (k, cl) in self.closures.iter().enumerate() {
            // The second end's point and Jacobian minus the first's, straight into place.
            for (e, sign) in [(0, -1.0), (1, 1.0)] {
                let c = 1 + 2 * k + e;
                let (frames, tip) = self.chains[c].frames(&self.chain_coordinates(c, u));
                let p = tip * cl.points[e];
                let mut gap = r.fixed_rows_mut::<3>(3 * k);
                gap += p.coords * sign;
                self.chains[c].jacobian_columns(&frames, &p, usize::MAX, |col, v| {
                    let mut dst = phi.fixed_view_mut::<3, 1>(3 * k, self.slots[c][col]);
                    dst += v * sign;
                });
            }
        }
        (r, phi)
    }

    /// Gauss-Newton on the passive coordinates of `u` (the actuated ones held) until the
    /// closures close, or, where what is left is a gap no passive joint can move (a loop
    /// whose URDF frames are not exactly planar, from rounded CAD exports), until the
    /// steps vanish with it under [`GAP`]; `None` otherwise within 40 steps.
    fn close(&self, u: &mut [f64]) -> Option<()> {
        for _ in 0..40 {
            let (r, phi) = self.closure_state(u);
            if r.norm() < CLOSED {
                return Some(());
            }
            let phi_p = phi.select_columns(&self.passive);
            let dp = pseudo_solve(&phi_p, &DMatrix::from_column_slice(r.len(), 1, r.as_slice()))?;
            for (i, &k) in self.passive.iter().enumerate() {
                u[k] -= dp[(i, 0)];
            }
            if !u.iter().all(|v| v.is_finite()) {
                return None;
            }
            if dp.norm() < 1e-14 {
                break;
            }
        }
        (self.residual(u).norm() < GAP).then_some(())
    }

    /// The tree's coordinates with the actuated ones at `a`, closed by moving the
    /// passive ones continuously from `start` (a closed posture), `None` where the
    /// linkage cannot close (beyond its workspace).
    fn follow(&self, start: &[f64], a: &[f64]) -> Option<Vec<f64>> {
        let a0: Vec<f64> = self.actuated.iter().map(|&k| start[k]).collect();
        let span = a.iter().zip(&a0).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        let steps = (span / ASSEMBLY_STEP).ceil().max(1.0) as usize;
        let mut u = start.to_vec();
        for s in 1..=steps {
            let t = s as f64 / steps as f64;
            for (i, &k) in self.actuated.iter().enumerate() {
                u[k] = a0[i] + t * (a[i] - a0[i]);
            }
            self.close(&mut u)?;
        }
        Some(u)
    }

    /// The tree's coordinates at the actuated posture `a` (the passive joints solved,
    /// in the reference's assembly mode); `None` beyond the linkage's workspace.
    pub fn assemble(&self, a: &[f64]) -> Option<Vec<f64>> {
        self.assembly(a).map(|x| x.0.clone())
    }

    /// [`Self::assemble`] with the actuation map there ([`Self::actuation`]), memoised.
    pub fn assembly(&self, a: &[f64]) -> Option<Assembly> {
        let key: Vec<u64> = a.iter().map(|v| v.to_bits()).collect();
        if let Ok(memo) = self.memo.0.lock() {
            if let Some((_, x)) = memo.iter().find(|(k, _)| *k == key) {
                return Some(x.clone());
            }
        }
        let (u, s) = match self.planar {
            Some(p) => self.solve_planar(&p, a).map(|(u, phi)| (u, self.actuation_from(&phi)))?,
            None => {
                let u = self.follow(&self.reference, a)?;
                let s = self.actuation(&u);
                (u, s)
            }
        };
        let x: Assembly = std::sync::Arc::new((u, s));
        if let Ok(mut memo) = self.memo.0.lock() {
            if memo.len() >= MEMO {
                memo.remove(0);
            }
            memo.push((key, x.clone()));
        }
        Some(x)
    }

    /// The tree's coordinates at actuated `a` by Gauss-Newton, followed from the
    /// reference (the general path, whatever the loops).
    pub fn assemble_general(&self, a: &[f64]) -> Option<Vec<f64>> {
        self.follow(&self.reference, a)
    }

    /// Each side's circle at `u` (its passive joints' own angles do not move it): the
    /// passive joint's origin, its axis, and the closure point relative to the origin
    /// with the joint at zero, all in the root frame; and the chain's joint frames
    /// ([`Chain::frames`]: the same at any passive angle, its joint being the last).
    fn circles(&self, p: &Planar, u: &[f64]) -> [(Point3<f64>, Vector3<f64>, Vector3<f64>, Vec<nalgebra::Isometry3<f64>>); 2] {
        [0, 1].map(|e| {
            let c = 1 + e;
            let chain = &self.chains[c];
            let mut q = self.chain_coordinates(c, u);
            let (_, ji) = p.side[e];
            let col = chain.coordinate_each().nth(ji).expect("a joint of the chain").0;
            q[col] = 0.0;
            let (frames, tip) = chain.frames(&q);
            let f = frames[ji];
            let o = f * Point3::origin();
            let n = f.rotation * chain.joints[ji].axis.into_inner();
            (o, n, tip * self.closures[0].points[e] - o, frames)
        })
    }

    /// The planar closed form, if this linkage is one (see [`Planar`]).
    fn recognise_planar(&self) -> Option<Planar> {
        if self.closures.len() != 1 || self.passive.len() != 2 {
            return None;
        }
        let mut side = [(0, 0); 2];
        for e in 0..2 {
            let chain = &self.chains[1 + e];
            let ji = chain.joints.len().checked_sub(1)?;
            let j = &chain.joints[ji];
            if j.motion != crate::chain::Motion::Revolute || j.mimic.is_some() {
                return None;
            }
            let k = self.slots[1 + e][chain.coordinate_of()[ji].0];
            if !self.passive.contains(&k) {
                return None;
            }
            side[e] = (k, ji);
        }
        if side[0].0 == side[1].0 {
            return None;
        }
        let mut p = Planar { side, mode: 1.0 };
        let [(o1, n1, _, _), (o2, n2, _, _)] = self.circles(&p, &self.reference);
        if n1.cross(&n2).norm() > 1e-9 || self.residual(&self.reference).norm() > CLOSED {
            return None;
        }
        let closed = self.chains[1].point(&self.chain_coordinates(1, &self.reference), &self.closures[0].points[0]);
        let n = n1.normalize();
        let d = (o2 - o1) - n * (o2 - o1).dot(&n);
        p.mode = if n.cross(&d).dot(&(closed - o1)) >= 0.0 { 1.0 } else { -1.0 };
        // The closed form must reproduce the reference.
        let (u, _) = self.solve_planar(&p, &self.actuated.iter().map(|&k| self.reference[k]).collect::<Vec<_>>())?;
        (self.residual(&u).norm() < 1e-10).then_some(p)
    }

    /// The planar closed form at actuated `a` (`None` where the circles do not meet),
    /// with the closure's Jacobian `Φ` there ([`Self::constraint_jacobian`]) from the
    /// frames the circles were found with (a passive joint, the last of its chain,
    /// moves no joint frame of it: only the closure point, `o + R(n, θ) w`).
    fn solve_planar(&self, p: &Planar, a: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)> {
        let mut u = self.reference.clone();
        for (i, &k) in self.actuated.iter().enumerate() {
            u[k] = a[i];
        }
        let sides = self.circles(p, &u);
        let [(o1, n1, w1, _), (o2, _, w2, _)] = &sides;
        let n = n1.normalize();
        let flat = |v: Vector3<f64>| v - n * v.dot(&n);
        let (r1, r2) = (flat(*w1).norm(), flat(*w2).norm());
        let d = flat(o2 - o1);
        let dist = d.norm();
        if !(dist > 0.0) || dist > r1 + r2 || dist < (r1 - r2).abs() {
            return None;
        }
        let along = (r1 * r1 - r2 * r2 + dist * dist) / (2.0 * dist);
        let h = (r1 * r1 - along * along).max(0.0).sqrt();
        let dh = d / dist;
        let c = o1 + dh * along + n.cross(&dh) * (p.mode * h);
        let mut phi = DMatrix::zeros(3, self.coordinates.len());
        for (e, (o, axis, w, frames)) in sides.iter().enumerate() {
            let axis = nalgebra::Unit::new_normalize(*axis);
            let (from, to) = (flat(*w), flat(c - o));
            let mut theta = axis.dot(&from.cross(&to)).atan2(from.dot(&to));
            let k = p.side[e].0;
            theta += std::f64::consts::TAU * ((self.reference[k] - theta) / std::f64::consts::TAU).round();
            u[k] = theta;
            // This side's closure point, and its Jacobian into Φ (the second side's minus
            // the first's, as `closure_state`).
            let at = o + nalgebra::UnitQuaternion::from_axis_angle(&axis, theta) * w;
            let sign = if e == 0 { -1.0 } else { 1.0 };
            self.chains[1 + e].jacobian_columns(frames, &at, usize::MAX, |col, v| {
                let mut dst = phi.fixed_view_mut::<3, 1>(0, self.slots[1 + e][col]);
                dst += v * sign;
            });
        }
        Some((u, phi))
    }

    /// The actuation map `S = ∂u/∂a` at the closed posture `u` (module docs).
    pub fn actuation(&self, u: &[f64]) -> DMatrix<f64> {
        self.actuation_from(&self.constraint_jacobian(u))
    }

    /// The actuation map from the closures' Jacobian `phi` at a closed posture.
    fn actuation_from(&self, phi: &DMatrix<f64>) -> DMatrix<f64> {
        let (phi_a, phi_p) = (phi.select_columns(&self.actuated), phi.select_columns(&self.passive));
        let dp = pseudo_solve(&phi_p, &phi_a).unwrap_or_else(|| DMatrix::from_element(self.passive.len(), self.actuated.len(), f64::NAN));
        let mut s = DMatrix::zeros(self.coordinates.len(), self.actuated.len());
        for (i, &k) in self.actuated.iter().enumerate() {
            s[(k, i)] = 1.0;
        }
        for (i, &k) in self.passive.iter().enumerate() {
            for c in 0..self.actuated.len() {
                s[(k, c)] = -dp[(i, c)];
            }
        }
        s
    }

    /// The rows of `S` for chain `c`'s coordinates: `∂(chain c's coordinates)/∂a`.
    pub fn chain_actuation(&self, c: usize, s: &DMatrix<f64>) -> DMatrix<f64> {
        s.select_rows(&self.slots[c])
    }

    /// Each mass of the linkage (kg) with its centre (root frame, m) at the closed `u`.
    pub fn mass_points(&self, u: &[f64]) -> Vec<(f64, Point3<f64>)> {
        let frames: Vec<_> = (0..self.chains.len()).map(|c| self.chains[c].link_frames(&self.chain_coordinates(c, u))).collect();
        self.masses.iter().map(|&(c, j, m, com)| (m, frames[c][j] * Point3::from(com))).collect()
    }

    /// Generalized gravity force on the actuated joints (N·m, or N), gravity `g` in the
    /// root frame: `Sᵀ Σ_l J_lᵀ m_l g` over every moving link of the linkage.
    pub fn gravity_torque(&self, u: &[f64], g: &Vector3<f64>) -> DVector<f64> {
        self.gravity_torque_with(u, &self.actuation(u), g)
    }

    /// [`Self::gravity_torque`] with the actuation map `s` at `u` given.
    pub fn gravity_torque_with(&self, u: &[f64], s: &DMatrix<f64>, g: &Vector3<f64>) -> DVector<f64> {
        let points = self.mass_points(u);
        // Each chain's joint frames once, every mass's Jacobian from them.
        let frames: Vec<Vec<nalgebra::Isometry3<f64>>> = (0..self.chains.len()).map(|c| self.chains[c].frames(&self.chain_coordinates(c, u)).0).collect();
        let mut tau_u = DVector::zeros(self.coordinates.len());
        for (&(c, j, m, _), (_, p)) in self.masses.iter().zip(&points) {
            let f = g * m;
            self.chains[c].jacobian_columns(&frames[c], p, j, |col, v| tau_u[self.slots[c][col]] += v.dot(&f));
        }
        s.transpose() * tau_u
    }
}
