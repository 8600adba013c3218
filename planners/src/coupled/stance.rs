//! Problem P of one posture (M = 1), the problem the envelopes are learned on (section
//! 5.2.2: "since trajectory optimization solves a series of postures with identical
//! mathematical formulation, it is sufficient to learn the constraints on a single
//! posture"). Each foot down stands on a terrain plane of its own (θ: its place, normal
//! and μ, section 5.2.3); the body point moves within a box about its nominal place, the
//! body's orientation is kept, and the statics are those of the coupled planner:
//!
//! ```text
//! min  Σ ‖p_i − v_i‖² + ‖c − c₀‖² + w Σ ‖f_i‖²
//! s.t. n_iᵀ(c + R₀ p_i) = n_iᵀ o_i,  |t_iᵀ(c + R₀ p_i − o_i)| ≤ patch      (on its terrain)
//!      ‖p_i − v_i‖ ≤ ΔFK                                                 (5.16's sphere)
//!      R₀ f_i in the pyramid of μ_i/S_μ about n_i, f_min ≤ n_iᵀR₀ f_i ≤ f_max   (5.15)
//!      Σ f_i = R₀ᵀ(0, 0, W)                                               (5.10)
//!      Σ p_i × f_i = 0, with m_iab = p_ia f_ib                            (5.13, 5.14)
//! ```
//!
//! in the body frame of R₀ (`p_i` the toe's arm from the body point, `f_i` its force):
//! the frame and the variables of [`super::LimbEnvelope`], so that boxes learned here are
//! boxes of the coupled planner. [`Moments`] says how (5.13) is written: P1's envelope,
//! the accurate grid, dropped (P̄ of Algorithm 1), or linear with one side kept (P2).

use super::mccormick::{self, Affine};
use super::{CoupledSettings, LimbEnvelope};
use crate::mip::{self, BranchSettings, Program, Sense};
use crate::PlannerError;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// A foot's terrain: a plane through `point` with unit `normal` (out of it, toward the
/// robot) and friction `mu`, world frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Terrain {
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub mu: f64,
}

/// A foot down: its leg, the centre of its workspace ball (body frame, m) and its terrain.
#[derive(Debug, Clone, PartialEq)]
pub struct StanceLimb {
    pub leg: String,
    pub nominal: Vector3<f64>,
    pub terrain: Terrain,
}

/// One posture's problem P(θ).
#[derive(Debug, Clone, PartialEq)]
pub struct StanceProblem {
    /// The nominal body pose: the body point moves about it, its rotation is kept.
    pub body: Isometry3<f64>,
    pub limbs: Vec<StanceLimb>,
    /// The robot's weight, N (along world −z).
    pub weight: f64,
    /// ΔFK, m.
    pub workspace_radius: f64,
    /// How far the body point may move from its nominal place along each axis, m.
    pub body_travel: f64,
    /// Half-size of each terrain's patch about its point, m.
    pub patch: f64,
}

/// How the bilinear moments (5.13) are written.
#[derive(Debug, Clone)]
pub enum Moments<'a> {
    /// P1: McCormick envelopes over the box of each limb (by leg name); the limb's arm and
    /// force kept in its box.
    Envelope(&'a [LimbEnvelope]),
    /// The accurate formulation: each arm's axis cut into `cells` cells with a binary
    /// each, the moments' piecewise envelopes exact as the cells shrink.
    Grid(usize),
    /// No moment balance (P̄ of Algorithm 1).
    Dropped,
    /// P2 keeping these arms (per limb, body frame) and this body point (a solution's:
    /// its feet on their terrains already): the moments linear in the forces.
    Arms(&'a [Vector3<f64>], Point3<f64>),
    /// P2 keeping these forces: the moments linear in the arms.
    Forces(&'a [Vector3<f64>]),
    /// Linearised about these arms and forces, `p × f ≈ p̄ × f + p × f̄ − p̄ × f̄`, each
    /// arm within `trust` of its reference (m), the moment balance's error allowed at a
    /// price of [`SLACK_PRICE`] per N·m (a sequential convex step: always feasible where
    /// the rest is).
    Linearized { refs: &'a [(Vector3<f64>, Vector3<f64>)], trust: f64 },
}

/// A solution: per limb its arm and force (body frame), the body point (world).
#[derive(Debug, Clone, PartialEq)]
pub struct StanceSolution {
    pub body: Point3<f64>,
    pub arms: Vec<Vector3<f64>>,
    pub forces: Vec<Vector3<f64>>,
    pub objective: f64,
    /// Branch-and-bound nodes.
    pub nodes: usize,
}

impl StanceSolution {
    /// `‖Σ p_i × f_i‖`, N·m: 0 where (5.13) holds exactly.
    pub fn moment_residual(&self) -> f64 {
        self.arms.iter().zip(&self.forces).map(|(p, f)| p.cross(f)).sum::<Vector3<f64>>().norm()
    }
}

/// What the accurate formulation decides of P(θ) (Algorithm 1, lines 4-11).
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// A solution of P itself (the grid's arms kept, the forces with the moments exact;
    /// or refined until the moments are).
    Feasible(StanceSolution),
    /// The grid, a relaxation of P, has no solution: P has none. With P̄'s solution (the
    /// moments dropped) if P̄ has one.
    Infeasible(Option<StanceSolution>),
    /// Neither: why (the grid has a solution but no exact one was found near it, or the
    /// search met its node limit).
    Undecided(String),
}

/// The objective's price of a unit of moment imbalance in a linearised step, per N·m.
pub const SLACK_PRICE: f64 = 10.0;

/// Moment residual below which a solution counts as exact, N·m.
pub const EXACT: f64 = 1e-5;
/// Linearised solves at most, from a start, to make the moments exact.
pub const REFINE_SOLVES: usize = 10;
/// How many times the accurate formulation's grid is refined (its cells doubled) when
/// its solution does not project onto P.
pub const REFINEMENTS: usize = 2;
/// The first trust region of a linearised step: how far an arm may move, m.
pub const TRUST: f64 = 0.05;

/// The box of a foot's forces in the body frame: the pyramid of its terrain (μ/S_μ)
/// between the least and the most normal force is the hull of its 16 corners.
fn force_box(t: &Terrain, s: &CoupledSettings, r0: &Matrix3<f64>) -> [[f64; 3]; 2] {
    let n = Vector3::from(t.normal);
    let (t1, t2) = crate::friction::tangents(&n);
    let mu = t.mu / s.s_mu;
    let mut b = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
    for q in 0..crate::friction::FACETS {
        let a = std::f64::consts::TAU * q as f64 / crate::friction::FACETS as f64;
        let edge = n + (t1 * a.cos() + t2 * a.sin()) * mu;
        for fnorm in [s.min_normal, s.max_normal] {
            let f = r0.transpose() * edge * fnorm;
            for k in 0..3 {
                b[0][k] = b[0][k].min(f[k]);
                b[1][k] = b[1][k].max(f[k]);
            }
        }
    }
    b
}

impl StanceProblem {
    fn r0(&self) -> Matrix3<f64> {
        self.body.rotation.to_rotation_matrix().into_inner()
    }

    /// The wide box of each limb, where P's arms and forces can be at all: its ball's box
    /// and its pyramid's (the grid's cells cut it).
    pub fn wide_box(&self, s: &CoupledSettings) -> Vec<LimbEnvelope> {
        let r0 = self.r0();
        self.limbs
            .iter()
            .map(|l| {
                let r = self.workspace_radius;
                LimbEnvelope {
                    leg: l.leg.clone(),
                    position: [[l.nominal.x - r, l.nominal.y - r, l.nominal.z - r], [l.nominal.x + r, l.nominal.y + r, l.nominal.z + r]],
                    force: force_box(&l.terrain, s, &r0),
                }
            })
            .collect()
    }

    /// The program of P(θ) with its moments written as `how`. `None` when a box leaves a
    /// limb nothing (P1 is then infeasible without a solve).
    pub fn program(&self, s: &CoupledSettings, how: &Moments) -> Result<Option<Program>, PlannerError> {
        let r0 = self.r0();
        let mut p = Program::default();
        let c0 = self.body.translation.vector;
        let c: [usize; 3] = std::array::from_fn(|k| match how {
            Moments::Arms(_, body) => p.var(format!("c{k}"), body[k], body[k]),
            _ => p.var(format!("c{k}"), c0[k] - self.body_travel, c0[k] + self.body_travel),
        });
        for k in 0..3 {
            p.add_square(&[(c[k], 1.0)], -c0[k], 1.0);
        }
        let wide = self.wide_box(s);
        let mut moment: [Affine; 3] = Default::default();
        let mut force_sum: [Vec<(usize, f64)>; 3] = Default::default();
        for (i, l) in self.limbs.iter().enumerate() {
            let mut bx = wide[i].clone();
            if let Moments::Envelope(env) = how {
                let e = env.iter().find(|e| e.leg == l.leg).ok_or_else(|| PlannerError::Coupled(format!("the envelope has no box for leg {}", l.leg)))?;
                for k in 0..3 {
                    for (b, w) in [(&mut bx.position, &e.position), (&mut bx.force, &e.force)] {
                        b[0][k] = b[0][k].max(w[0][k]);
                        b[1][k] = b[1][k].min(w[1][k]);
                    }
                }
                if (0..3).any(|k| bx.position[0][k] > bx.position[1][k] || bx.force[0][k] > bx.force[1][k]) {
                    return Ok(None);
                }
            }
            let pv: [usize; 3] = std::array::from_fn(|k| match how {
                Moments::Arms(a, _) => p.var(format!("p{i}_{k}"), a[i][k], a[i][k]),
                Moments::Linearized { refs, trust } => {
                    let r = refs[i].0[k];
                    p.var(format!("p{i}_{k}"), bx.position[0][k].max(r - trust), bx.position[1][k].min(r + trust).max(bx.position[0][k].max(r - trust)))
                }
                _ => p.var(format!("p{i}_{k}"), bx.position[0][k], bx.position[1][k]),
            });
            let fv: [usize; 3] = std::array::from_fn(|k| match how {
                Moments::Forces(f) => p.var(format!("f{i}_{k}"), f[i][k], f[i][k]),
                _ => p.var(format!("f{i}_{k}"), bx.force[0][k], bx.force[1][k]),
            });
            for k in 0..3 {
                p.add_square(&[(pv[k], 1.0)], -l.nominal[k], 1.0);
                if s.w_force > 0.0 {
                    p.add_square(&[(fv[k], 1.0)], 0.0, s.w_force);
                }
                force_sum[k].push((fv[k], 1.0));
            }
            // On its terrain: the foot c + R₀p on the plane, within the patch (kept positions
            // met these already: written again, they over-determine c and p by rounding).
            let n = Vector3::from(l.terrain.normal);
            let o = Vector3::from(l.terrain.point);
            if !matches!(how, Moments::Arms(..)) {
                let along = |d: &Vector3<f64>| -> Vec<(usize, f64)> {
                    let db = r0.transpose() * d;
                    (0..3).map(|k| (c[k], d[k])).chain((0..3).map(|k| (pv[k], db[k]))).collect()
                };
                p.row(format!("plane{i}"), along(&n), Sense::Eq, n.dot(&o));
                let (t1, t2) = crate::friction::tangents(&n);
                for (t, tag) in [(t1, "t1"), (t2, "t2")] {
                    p.row(format!("patch{i}_{tag}_hi"), along(&t), Sense::Le, t.dot(&o) + self.patch);
                    p.row(format!("patch{i}_{tag}_lo"), along(&t), Sense::Ge, t.dot(&o) - self.patch);
                }
                p.cone(format!("ws{i}"), (0..3).map(|k| (vec![(pv[k], 1.0)], -l.nominal[k])).collect(), self.workspace_radius);
            }
            // The friction pyramid and the pressing bounds, on R₀f.
            let nb = r0.transpose() * n;
            for (k, a) in crate::friction::pyramid(&n, l.terrain.mu / s.s_mu).iter().enumerate() {
                let ab = r0.transpose() * a;
                p.row(format!("cone{i}_{k}"), (0..3).map(|m| (fv[m], ab[m])).collect(), Sense::Le, 0.0);
            }
            p.row(format!("press{i}_lo"), (0..3).map(|m| (fv[m], nb[m])).collect(), Sense::Ge, s.min_normal);
            p.row(format!("press{i}_hi"), (0..3).map(|m| (fv[m], nb[m])).collect(), Sense::Le, s.max_normal);
            // (p × f)_a = p_b f_c − p_c f_b, for (a, b, c) cyclic.
            const CYCLIC: [(usize, usize, usize); 3] = [(0, 1, 2), (1, 2, 0), (2, 0, 1)];
            match how {
                Moments::Dropped => {}
                Moments::Arms(a, _) => {
                    for (x, y, z) in CYCLIC {
                        moment[x].terms.push((fv[z], a[i][y]));
                        moment[x].terms.push((fv[y], -a[i][z]));
                    }
                }
                Moments::Forces(f) => {
                    for (x, y, z) in CYCLIC {
                        moment[x].terms.push((pv[y], f[i][z]));
                        moment[x].terms.push((pv[z], -f[i][y]));
                    }
                }
                Moments::Linearized { refs, .. } => {
                    let (pr, fr) = refs[i];
                    for (x, y, z) in CYCLIC {
                        moment[x].terms.extend([(fv[z], pr[y]), (fv[y], -pr[z]), (pv[y], fr[z]), (pv[z], -fr[y])]);
                        moment[x].c -= pr[y] * fr[z] - pr[z] * fr[y];
                    }
                }
                Moments::Envelope(_) | Moments::Grid(_) => {
                    let cells = if let Moments::Grid(count) = how { Some(*count) } else { None };
                    let arms = pv.map(Affine::var);
                    for (x, e) in mccormick::cross(&mut p, &i.to_string(), &arms, &fv, &bx.position, &bx.force, cells).iter().enumerate() {
                        moment[x].add(e, 1.0);
                    }
                }
            }
        }
        let g = r0.transpose() * Vector3::new(0.0, 0.0, self.weight);
        for k in 0..3 {
            p.row(format!("force{k}"), force_sum[k].clone(), Sense::Eq, g[k]);
        }
        if !matches!(how, Moments::Dropped) {
            for (a, e) in moment.iter().enumerate() {
                let mut terms = e.terms.clone();
                if let Moments::Linearized { .. } = how {
                    // e + s⁺ − s⁻ = 0, the slacks priced in the objective.
                    for (sign, tag) in [(1.0, "+"), (-1.0, "-")] {
                        let v = p.var(format!("slack{a}{tag}"), 0.0, f64::INFINITY);
                        p.linear[v] = SLACK_PRICE;
                        terms.push((v, sign));
                    }
                }
                p.row(format!("moment{a}"), terms, Sense::Eq, -e.c);
            }
        }
        Ok(Some(p))
    }

    /// P(θ) with its moments as `how`, solved (`Ok(None)`: infeasible).
    pub fn solve(&self, s: &CoupledSettings, how: &Moments) -> Result<Option<StanceSolution>, PlannerError> {
        self.solve_within(s, how, s.gap)
    }

    /// [`StanceProblem::solve`] to a relative gap of `gap` (infinite: the first solution).
    fn solve_within(&self, s: &CoupledSettings, how: &Moments, gap: f64) -> Result<Option<StanceSolution>, PlannerError> {
        let Some(p) = self.program(s, how)? else { return Ok(None) };
        let branch = BranchSettings { gap, max_nodes: s.max_nodes, ..BranchSettings::default() };
        match mip::solve(&p, &branch) {
            Ok(sol) => {
                let x = &sol.x;
                let at = |name: &str| p.names.iter().position(|n| n == name).map(|k| x[k]).expect("named");
                let vec3 = |tag: &str, i: usize| Vector3::new(at(&format!("{tag}{i}_0")), at(&format!("{tag}{i}_1")), at(&format!("{tag}{i}_2")));
                Ok(Some(StanceSolution {
                    body: Point3::new(x[0], x[1], x[2]),
                    arms: (0..self.limbs.len()).map(|i| vec3("p", i)).collect(),
                    forces: (0..self.limbs.len()).map(|i| vec3("f", i)).collect(),
                    objective: sol.objective,
                    nodes: sol.nodes,
                }))
            }
            Err(PlannerError::ProgramInfeasible) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// A solution of P itself near `from`: the arms kept and the forces solved with the
    /// moments exact (P2 of the positions); failing that, the moments linearised about
    /// the last solution until they are exact (at most [`REFINE_SOLVES`] solves), the
    /// "NLP" projection of Table 5.2 (the arms and forces solved together).
    pub fn project(&self, s: &CoupledSettings, from: &StanceSolution) -> Result<Option<StanceSolution>, PlannerError> {
        if let Some(sol) = self.solve(s, &Moments::Arms(&from.arms, from.body))? {
            return Ok(Some(sol));
        }
        self.refine(s, from)
    }

    /// Sequential convex programming from `from`: the moments linearised about the last
    /// solution, the arms within a trust region of it and the imbalance priced, until a
    /// step's arms project exactly (its forces solved with the moments exact) or
    /// [`REFINE_SOLVES`] steps. The trust region ([`TRUST`] at first) halves when a step
    /// leaves the true imbalance no smaller.
    pub fn refine(&self, s: &CoupledSettings, from: &StanceSolution) -> Result<Option<StanceSolution>, PlannerError> {
        let mut at = from.clone();
        let mut trust = TRUST;
        for _ in 0..REFINE_SOLVES {
            let refs: Vec<(Vector3<f64>, Vector3<f64>)> = at.arms.iter().copied().zip(at.forces.iter().copied()).collect();
            let Some(next) = self.solve(s, &Moments::Linearized { refs: &refs, trust })? else { return Ok(None) };
            if let Some(exact) = self.solve(s, &Moments::Arms(&next.arms, next.body))? {
                return Ok(Some(exact));
            }
            if next.moment_residual() >= at.moment_residual() {
                trust *= 0.5;
            }
            at = next;
        }
        Ok(None)
    }

    /// Algorithm 1's lines 4-11 for this θ: the accurate formulation decides P(θ), its
    /// grid of `cells` cells an axis refined (the cells doubled) while its solution does
    /// not project onto P, up to [`REFINEMENTS`] times. Its first solution is taken
    /// (feasibility is the question, not the optimum), projected onto P (exact moments);
    /// no grid solution proves P infeasible, and P̄'s solution is the infeasible set's point.
    pub fn decide(&self, s: &CoupledSettings, cells: usize) -> Result<Verdict, PlannerError> {
        let mut why = String::new();
        for k in 0..=REFINEMENTS {
            let count = cells << k;
            match self.solve_within(s, &Moments::Grid(count), f64::INFINITY) {
                Ok(Some(grid)) => match self.project(s, &grid)? {
                    Some(exact) => return Ok(Verdict::Feasible(StanceSolution { nodes: grid.nodes, ..exact })),
                    None => why = format!("the grid's solution ({count} cells an axis, moments off by {:.1} N·m) does not project onto P", grid.moment_residual()),
                },
                Ok(None) => return Ok(Verdict::Infeasible(self.solve(s, &Moments::Dropped)?)),
                // No solution and no proof within the node limit.
                Err(PlannerError::NodeLimit { nodes, .. }) => return Ok(Verdict::Undecided(format!("no grid solution nor proof in {nodes} nodes ({count} cells an axis)"))),
                Err(e) => return Err(e),
            }
        }
        Ok(Verdict::Undecided(why))
    }
}
