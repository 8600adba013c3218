//! The coupled position-force planner of dissertation section 5.2: the posture plan of
//! [`crate::posture`] made knowing the forces, so that it does not put a foot where no
//! force plan exists (a patch of μ = 0, section 5.2.4.2).
//!
//! Problem P (5.2.1) adds to the posture program the statics of every critical instant
//! of the gait (section 5.1.4: each limb's lift, with the others holding, and the push
//! after it): per instant and foot down a force `f` in the friction cone of the region
//! the foot stands on (5.15, as the hull of its candidate regions' cones, each shrunk by
//! S_μ), the force balance (5.10), and the moment balance (5.11) about the body point,
//! the centre of mass as the text assumes, written with the moment variables
//! `m_ab = p_a f_b` of (5.13) for the toe's arm `p = p_toe − p_B` and the force, both in
//! the body frame of the start (`R₀ᵀ(p × f) = (R₀ᵀp) × (R₀ᵀf)`, so any turned start is
//! written in its own axes):
//!
//! ```text
//! Σ f + R₀ᵀ G = 0,   Σ (m_yz − m_zy, m_zx − m_xz, m_xy − m_yx) = 0          (5.10, 5.14)
//! ```
//!
//! P is bilinear. The 2-stage convex planner P1 → P2 (the theorem of 5.2.2):
//! - **P1** replaces each `m_ab = p_a f_b` by its McCormick envelope over the box
//!   `B_S = [p_L, p_U] × [f_L, f_U]` of an [`Envelope`] (and keeps `(p, f)` in the box):
//!   `m ≥ p_L f + f_L p − p_L f_L`, `m ≥ p_U f + f_U p − p_U f_U`,
//!   `m ≤ p_U f + f_L p − p_U f_L`, `m ≤ p_L f + f_U p − p_L f_U`. With the region
//!   binaries of the posture program it is a mixed-integer convex program, solved by
//!   [`crate::mip`]; without patches to choose among, one convex program.
//! - **P2** keeps one set of the bilinear variables and projects the other, which makes
//!   (5.13) linear ([`Projection`]): keep P1's toe and body positions and plan the forces
//!   (the force planner of section 5.1.4 on every instant, which also has the torque
//!   limits and the limbs' compliance: [`crate::control::gait::schedule`]), or keep P1's
//!   forces and regions and plan the positions with the moment balance exact
//!   ([`CoupledProblem::project_positions`]). The second rarely projects here: the gait's
//!   instants share footholds (a round's 6 lifts give 18 moment equations over a body and
//!   six footholds on their walls, 15 unknowns), so forces kept at every instant
//!   over-determine the positions.
//! - When P2 fails (condition 3 of the theorem does not hold for the envelope), P itself
//!   is solved by sequential convex programming from P1's solution
//!   ([`CoupledProblem::refine`]): the moments linearised about the last solution until it
//!   is a fixed point, where they are exact.
//!
//! With [`CoupledSettings::fallback`] `Accurate`, the accurate formulation
//! ([`CoupledProblem::solve_accurate`]) is the fallback instead.
//!
//! **Two modes** (section 5.2.4.3): an envelope of two or more [`EnvelopeMode`]s (ground,
//! wall) gives P1 a binary a mode for each posture ([`ModeBinary::Posture`], the text's)
//! or each limb and posture ([`ModeBinary::Limb`]), exactly one on, and puts each limb's
//! (p, f) at each instant in the chosen mode's box of its foothold's round, the moments in
//! that box's envelope ([`mccormick::cross_modes`]): the trajectory switches from walking
//! to climbing by itself, and [`CoupledPlan::modes`] says where.
//!
//! P1's box is where the safety margins the text suggests go: the cones are shrunk by
//! S_μ, and the force box bounds how hard a foot may push (the torque limits are not in
//! P; the box stands in for them). [`CoupledPlan::moment_residual`] reports how far P1's
//! own (p, f) are from the moment balance: what the envelope relaxed.

mod envelope;
pub mod mccormick;
mod refine;
pub mod learning;
pub mod stance;

pub use envelope::{heuristic_envelope, hull, Envelope, EnvelopeMode, LimbEnvelope};
use mccormick::Affine;
use refine::Reference;
pub use refine::{REFINE_SOLVES, REFINE_TOLERANCE};

use crate::mip::{self, BranchSettings, MipSolution, Program, Sense};
use crate::posture::{Layout, PosturePlan, PostureProblem, PostureSettings};
use crate::torque_map::TorqueMap;
use crate::PlannerError;
use nalgebra::{Matrix3, Vector3};
use robots::RobotModel;

/// Which bilinear variables P2 keeps from P1 (section 5.2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Projection {
    /// Keep the positions (and regions), plan the forces.
    Forces,
    /// Keep the forces (and regions), plan the positions.
    Positions,
}

/// Settings of the coupled planner (`[task.coupled]`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoupledSettings {
    /// Friction safety factor of P1's cones (the force planner's S_μ, 1.8).
    pub s_mu: f64,
    /// Torque safety factor of P1's torque limits, written at the start posture's joints
    /// (the legs' postures in the body change little along a climb; the margin covers it).
    pub s_tau: f64,
    /// Least normal force of a foot down, N.
    pub min_normal: f64,
    /// The heuristic envelope's most normal force of a foot, N.
    pub max_normal: f64,
    /// The heuristic envelope's most shear along each tangent, N (`None`: the weight).
    pub max_shear: Option<f64>,
    /// Weight of `Σ‖f‖²` in P1's objective, 1/N² (keeps P1's forces central).
    pub w_force: f64,
    /// What P2 projects.
    pub projection: Projection,
    /// Which instants P1 holds the statics of.
    pub instants: Instants,
    /// Relative optimality gap and node limit of P1's branch-and-bound.
    pub gap: f64,
    pub max_nodes: usize,
    /// With a multi-mode envelope: what one mode binary chooses for.
    pub mode_binary: ModeBinary,
    /// What solves P when P2 cannot project P1's postures.
    pub fallback: Fallback,
    /// Cells an arm axis of the accurate formulation when it is the fallback.
    pub accurate_cells: usize,
}

/// What solves P when P2 fails (condition 3 of the theorem does not hold for the envelope).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fallback {
    /// Sequential convex programming from P1's solution ([`CoupledProblem::refine`]):
    /// exact at its fixed point, seconds (the default: the accurate formulation of a
    /// climb's 4 rounds does not close within 300 nodes, 94 s).
    Refine,
    /// The accurate formulation ([`CoupledProblem::solve_accurate`], `accurate_cells`
    /// cells an arm axis, within `gap` and `max_nodes`), its postures then projected by
    /// P2 as P1's are.
    Accurate,
}

/// What a mode binary of a multi-mode envelope (section 5.2.4.3) chooses for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeBinary {
    /// Each limb at each posture: a posture may have feet walking and feet climbing (the
    /// climbing gait moves one limb at a time from the ground onto the walls).
    Limb,
    /// Each posture, all its limbs in one mode (the text's "one binary per posture"; a
    /// lift instant of the gait may still have feet of two postures, in two modes).
    Posture,
}

/// The instants of a round whose statics P1 writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Instants {
    /// Each limb's lift (the others holding): the instants a foothold must carry.
    Lifts,
    /// The lifts and the push after each (every foot down, the body its share further).
    All,
}

impl Default for CoupledSettings {
    fn default() -> Self {
        CoupledSettings {
            s_mu: 1.8,
            s_tau: 1.2,
            min_normal: 10.0,
            max_normal: 120.0,
            max_shear: None,
            w_force: 1e-7,
            projection: Projection::Forces,
            instants: Instants::Lifts,
            gap: 1e-2,
            max_nodes: 500,
            mode_binary: ModeBinary::Posture,
            fallback: Fallback::Refine,
            accurate_cells: 2,
        }
    }
}

/// What to plan: the posture problem, the gait's order, the weight and the envelope.
#[derive(Debug, Clone)]
pub struct CoupledProblem {
    pub posture: PostureProblem,
    /// Per contact (in the order of `posture.start.contacts`): its place in the gait's
    /// order each round (0 moves first).
    pub order: Vec<usize>,
    /// The robot's weight, N (along world −z).
    pub weight: f64,
    /// Per contact, in the same order (with `modes`, the hull of the modes' boxes).
    pub envelope: Vec<LimbEnvelope>,
    /// Two or more modes of boxes, per contact in the same order (section 5.2.4.3;
    /// empty: the one `envelope`): P1 puts each limb at each posture in one of them.
    pub modes: Vec<EnvelopeMode>,
    /// Per contact: its leg's torques as a map of its force at the start posture (eq 4.3;
    /// `None`: no torque rows), for P1's torque limits.
    pub torques: Vec<Option<TorqueMap>>,
    /// Shear kept back in every cone for the controller's force tracking, N (the force
    /// planner's [`crate::force::ForceSettings::tracking`]): `‖f_t‖ + tracking ≤ (μ/S_μ) nᵀf`.
    /// No foot stands where even `max_normal` cannot hold that much, nor where μ = 0.
    pub tracking: f64,
}

/// A critical instant of round `round`: the body `sigma` of the way from the round
/// before's, contact `lifted` off its surface (none: every foot down), each other contact
/// on its foothold of round `at[i]` (j − 1 or j).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Instant {
    pub round: usize,
    pub sigma: f64,
    pub lifted: Option<usize>,
    pub at: Vec<usize>,
}

/// P1's forces at one instant: per contact, world frame, N (zero for the lifted one).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InstantForces {
    pub instant: Instant,
    pub forces: Vec<[f64; 3]>,
}

/// What the coupled planner made.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CoupledPlan {
    /// The postures: P1's (projection of the forces), or P2's (of the positions).
    pub plan: PosturePlan,
    /// P1's search: objective, bound, gap, nodes.
    pub p1: MipSolution,
    pub variables: usize,
    pub binaries: usize,
    pub constraints: usize,
    pub projection: Projection,
    /// P1's forces at every instant.
    pub forces: Vec<InstantForces>,
    /// The largest moment imbalance `‖Σ p × f‖` of P1's own positions and forces over the
    /// instants, N·m: how much the envelope relaxed (5.13).
    pub moment_residual: f64,
    /// The same of the returned postures with the returned forces (0 up to the solver's
    /// tolerance after a projection of the positions or a refinement).
    pub projected_residual: f64,
    /// Solves of the refinement ([`CoupledProblem::refine`]; 0: none).
    pub refinements: usize,
    /// With a multi-mode envelope: per round (0 the start), per contact, the mode P1 chose
    /// (an index into [`CoupledProblem::modes`]; `None` where no instant has the contact
    /// down on that round's foothold); empty without.
    pub modes: Vec<Vec<Option<usize>>>,
}

/// Nodes the decoupled search for P1's first incumbent may take.
pub const INCUMBENT_NODES: usize = 50;

impl CoupledPlan {
    /// P1's forces in the start's body frame, per instant, per contact.
    pub fn body_forces(&self) -> Vec<Vec<Vector3<f64>>> {
        let r = self.plan.start_rotation.inverse();
        self.forces.iter().map(|i| i.forces.iter().map(|f| r * Vector3::from(*f)).collect()).collect()
    }
}

/// How the statics are written.
enum Statics<'a> {
    /// P1: forces free in the envelope, moments by McCormick.
    Relaxed,
    /// The accurate formulation: as P1, each arm axis's range in the envelope cut into
    /// this many cells, the moments' envelopes piecewise (binaries of their own).
    Gridded(usize),
    /// P2 of the positions: these forces (per instant, per contact, body frame).
    Fixed(&'a [Vec<Vector3<f64>>]),
    /// The refinement: moments linearised about a reference (per instant, per contact).
    Linearized(&'a [Vec<Reference>]),
}

/// Where each instant's forces are in P1.
struct ForceVars {
    /// Per instant, per contact: the body-frame force's variables (None: lifted).
    f: Vec<Vec<Option<[usize; 3]>>>,
    /// With modes: per round, per contact, a binary a mode.
    modes: Vec<Vec<Vec<usize>>>,
}

impl CoupledProblem {
    /// The problem of `posture` for `robot`, its contacts moving in the gait's places
    /// `order`, under gravity `g` (m/s²), with these envelopes (one per contact).
    pub fn new(robot: &RobotModel, posture: PostureProblem, order: Vec<usize>, g: f64, envelope: Vec<LimbEnvelope>) -> Self {
        let torques = posture.start.contacts.iter().map(|c| TorqueMap::at(robot, c.leg, &posture.start.body, &c.point, &-c.normal, g)).collect();
        CoupledProblem { posture, order, weight: robot.total_mass * g, envelope, modes: Vec::new(), torques, tracking: 0.0 }
    }

    /// The problem with a multi-mode envelope (section 5.2.4.3): each limb's boxes per mode
    /// (contact order); `envelope` becomes their hull.
    pub fn with_modes(mut self, modes: Vec<EnvelopeMode>) -> Self {
        self.envelope = hull(&modes);
        self.modes = modes;
        self
    }

    /// The instants of every round: per limb in the gait's order, its lift and the push
    /// after it (as [`crate::force::critical_instants`] makes them).
    pub fn instants(&self, rounds: usize, which: Instants) -> Vec<Instant> {
        let n = self.order.len();
        let mut out = Vec::new();
        for j in 1..=rounds {
            for k in 0..n {
                let lifted = self.order.iter().position(|&o| o == k);
                out.push(Instant { round: j, sigma: k as f64 / n as f64, lifted, at: self.order.iter().map(|&o| if o < k { j } else { j - 1 }).collect() });
                if which == Instants::Lifts {
                    continue;
                }
                out.push(Instant { round: j, sigma: (k + 1) as f64 / n as f64, lifted: None, at: self.order.iter().map(|&o| if o <= k { j } else { j - 1 }).collect() });
            }
        }
        out
    }

    /// The start's orientation as a matrix.
    fn r0(&self) -> Matrix3<f64> {
        self.posture.start.body.rotation.to_rotation_matrix().into_inner()
    }

    /// Body-frame arm of contact `i` at `inst`: `R₀ᵀ(p_i[at] − p_B(σ))`, per axis.
    fn arm(&self, lay: &Layout, inst: &Instant, i: usize) -> [Affine; 3] {
        let r0 = self.r0();
        let body0 = self.posture.start.body.translation.vector;
        let world = |l: usize| {
            let mut e = Affine::default();
            match inst.at[i] {
                0 => e.c += self.posture.start.contacts[i].point[l],
                j => e.terms.push((lay.feet[j][i][l], 1.0)),
            }
            for (jb, w) in [(inst.round - 1, 1.0 - inst.sigma), (inst.round, inst.sigma)] {
                if w == 0.0 {
                    continue;
                }
                match jb {
                    0 => e.c -= w * body0[l],
                    j => e.terms.push((lay.body[j - 1][l], -w)),
                }
            }
            e
        };
        let w = [world(0), world(1), world(2)];
        std::array::from_fn(|a| {
            let mut e = Affine::default();
            for l in 0..3 {
                e.add(&w[l], r0[(l, a)]);
            }
            e
        })
    }

    /// Keeps every foot off the regions too slick to hold even the tracking margin at the
    /// most normal force, `(μ/S_μ) max_normal ≤ tracking`, and any frictionless patch (a
    /// foot there holds only with its shear exactly zero, which no controller tracks:
    /// measured, a middle foot planned on μ = 0 with zero shear slid 5 mm at 29 s).
    fn slick(&self, p: &mut Program, lay: &Layout, s: &CoupledSettings) -> Result<(), PlannerError> {
        for (j, round) in lay.choice.iter().enumerate() {
            for (i, group) in round.iter().enumerate() {
                for &(r, h) in group {
                    let reg = &self.posture.regions[r];
                    if reg.mu > 0.0 && reg.mu / s.s_mu * s.max_normal > self.tracking {
                        continue;
                    }
                    match h {
                        Some(h) => p.upper[h] = 0.0,
                        None => return Err(PlannerError::NoFoothold { round: j, leg: self.posture.start.contacts[i].leg, region: reg.name.clone(), mu: reg.mu, tracking: self.tracking }),
                    }
                }
            }
        }
        Ok(())
    }

    /// The statics of every instant, added to the posture program `p` of `lay`.
    fn statics(&self, p: &mut Program, lay: &Layout, ps: &PostureSettings, s: &CoupledSettings, how: &Statics) -> ForceVars {
        let instants = self.instants(ps.rounds, s.instants);
        let r0 = self.r0();
        let start_regions = self.posture.start_regions(ps);
        let g = r0.transpose() * Vector3::new(0.0, 0.0, self.weight);
        let fcap = self.envelope.iter().flat_map(|e| e.force.iter().flatten()).fold(0.0_f64, |a, v| a.max(v.abs()));
        let mut vars = ForceVars { f: Vec::new(), modes: Vec::new() };
        // A multi-mode envelope (P1 only): a binary a mode per round and contact (or per
        // round, shared by its contacts), exactly one on.
        // Only where some instant has the contact down on that round's foothold (the first
        // limb to move never stands on its start foothold at an instant).
        if self.modes.len() >= 2 && matches!(how, Statics::Relaxed) {
            let mut used = vec![vec![false; self.order.len()]; ps.rounds + 1];
            for inst in &instants {
                for (i, &j) in inst.at.iter().enumerate() {
                    used[j][i] |= inst.lifted != Some(i);
                }
            }
            for (j, used) in used.iter().enumerate() {
                let mut round: Vec<Vec<usize>> = Vec::new();
                for i in 0..self.order.len() {
                    if !used[i] {
                        round.push(Vec::new());
                        continue;
                    }
                    if s.mode_binary == ModeBinary::Posture {
                        if let Some(z) = round.iter().find(|z| !z.is_empty()) {
                            round.push(z.clone());
                            continue;
                        }
                    }
                    let name = if s.mode_binary == ModeBinary::Posture { format!("mode{j}") } else { format!("mode{j}_{i}") };
                    let z: Vec<usize> = self.modes.iter().map(|m| p.binary_var(format!("{name}_{}", m.name))).collect();
                    p.row(format!("{name}_one"), z.iter().map(|&v| (v, 1.0)).collect(), Sense::Eq, 1.0);
                    p.one_hot.push(z.clone());
                    round.push(z);
                }
                vars.modes.push(round);
            }
        }
        for (q, inst) in instants.iter().enumerate() {
            let mut row_f = Vec::new();
            let mut moment: [Affine; 3] = Default::default();
            for i in 0..self.order.len() {
                if inst.lifted == Some(i) {
                    row_f.push(None);
                    continue;
                }
                let arm = self.arm(lay, inst, i);
                let env = &self.envelope[i];
                // (p × f)_a = p_b f_c − p_c f_b, for (a, b, c) cyclic.
                const CYCLIC: [(usize, usize, usize); 3] = [(0, 1, 2), (1, 2, 0), (2, 0, 1)];
                if let Statics::Fixed(forces) = how {
                    let f = forces[q][i];
                    for (a, b, c) in CYCLIC {
                        moment[a].add(&arm[b], f[c]);
                        moment[a].add(&arm[c], -f[b]);
                    }
                    row_f.push(None);
                    continue;
                }
                let fv = [0, 1, 2].map(|k| p.var(format!("f{q}_{i}_{k}"), env.force[0][k], env.force[1][k]));
                if s.w_force > 0.0 {
                    for k in 0..3 {
                        p.add_square(&[(fv[k], 1.0)], 0.0, s.w_force);
                    }
                }
                self.cones(p, lay, s, q, i, inst.at[i], start_regions[i], &fv, &r0, fcap);
                // Torque limits |Jᵀ R₀ f + τ_g| ≤ τ_max / S_τ (eq 4.3): at the start
                // posture in P1, at the reference's in the refinement.
                let torque = match how {
                    Statics::Linearized(refs) => refs[q][i].torque.as_ref(),
                    _ => self.torques[i].as_ref(),
                };
                if let Some(t) = torque {
                    for k in 0..t.limit.len() {
                        let terms: Vec<(usize, f64)> = (0..3).map(|m| (fv[m], (0..3).map(|l| t.jacobian[(l, k)] * r0[(l, m)]).sum::<f64>())).collect();
                        let limit = t.limit[k] / s.s_tau;
                        p.row(format!("tau{q}_{i}_{k}+"), terms.clone(), Sense::Le, limit - t.gravity[k]);
                        p.row(format!("tau{q}_{i}_{k}-"), terms, Sense::Ge, -limit - t.gravity[k]);
                    }
                }
                match how {
                    Statics::Linearized(refs) => {
                        // p × f ≈ p̄ × f + p × f̄ − p̄ × f̄ about the reference (p̄, f̄): exact
                        // there, off by (p − p̄) × (f − f̄).
                        let (pr, fr) = (refs[q][i].arm, refs[q][i].force);
                        for (a, b, c) in CYCLIC {
                            moment[a].terms.push((fv[c], pr[b]));
                            moment[a].terms.push((fv[b], -pr[c]));
                            moment[a].add(&arm[b], fr[c]);
                            moment[a].add(&arm[c], -fr[b]);
                            moment[a].c -= pr[b] * fr[c] - pr[c] * fr[b];
                        }
                    }
                    Statics::Relaxed if !vars.modes.is_empty() => {
                        // (p, f) in the box of the mode its foothold's round chose.
                        let boxes: Vec<_> = self.modes.iter().map(|m| (m.limbs[i].position, m.limbs[i].force)).collect();
                        let refs: Vec<_> = boxes.iter().collect();
                        for (x, e) in mccormick::cross_modes(p, &format!("{q}_{i}"), &arm, &fv, &refs, &vars.modes[inst.at[i]][i]).iter().enumerate() {
                            moment[x].add(e, 1.0);
                        }
                    }
                    _ => {
                        // The toe's arm inside the box (Mc(B) ≤ 0 ⇒ (p, f) ∈ B).
                        for a in 0..3 {
                            p.row(format!("arm{q}_{i}_{a}_hi"), arm[a].terms.clone(), Sense::Le, env.position[1][a] - arm[a].c);
                            p.row(format!("arm{q}_{i}_{a}_lo"), arm[a].terms.clone(), Sense::Ge, env.position[0][a] - arm[a].c);
                        }
                        // McCormick envelopes of m_ab = p_a f_b (5.13), a ≠ b.
                        let cells = if let Statics::Gridded(count) = how { Some(*count) } else { None };
                        for (x, e) in mccormick::cross(p, &format!("{q}_{i}"), &arm, &fv, &env.position, &env.force, cells).iter().enumerate() {
                            moment[x].add(e, 1.0);
                        }
                    }
                }
                row_f.push(Some(fv));
            }
            // Force balance (5.10): Σ f = R₀ᵀ(0, 0, W).
            if !matches!(how, Statics::Fixed(_)) {
                for k in 0..3 {
                    let terms = row_f.iter().flatten().map(|fv| (fv[k], 1.0)).collect();
                    p.row(format!("force{q}_{k}"), terms, Sense::Eq, g[k]);
                }
            }
            // Moment balance about the body point (5.14).
            for (a, e) in moment.iter().enumerate() {
                p.row(format!("moment{q}_{a}"), e.terms.clone(), Sense::Eq, -e.c);
            }
            vars.f.push(row_f);
        }
        vars
    }

    /// Contact `i`'s force (body frame `fv`) at instant `q` in the friction cone of the
    /// region it stands on at round `at`: the hull of its candidate regions' cones,
    /// `R₀f = Σ_r f_r`, each `f_r` in region r's pyramid (μ_r/S_μ), zero unless `H_r`,
    /// pressing at least `min_normal` if it is the one.
    fn cones(&self, p: &mut Program, lay: &Layout, s: &CoupledSettings, q: usize, i: usize, at: usize, start_region: usize, fv: &[usize; 3], r0: &Matrix3<f64>, fcap: f64) {
        let choices: Vec<(usize, Option<usize>)> = if at == 0 { vec![(start_region, None)] } else { lay.choice[at][i].clone() };
        // Regions of one plane and one μ have one cone: one part for them all, on when
        // any of their binaries is (Σ H_r).
        let mut cones: Vec<(usize, Vec<usize>, bool)> = Vec::new();
        for &(r, h) in &choices {
            let reg = &self.posture.regions[r];
            let same = cones.iter_mut().find(|(c, ..)| {
                let o = &self.posture.regions[*c];
                o.mu == reg.mu && (o.normal - reg.normal).norm() < 1e-9 && (o.offset - reg.offset).abs() < 1e-9
            });
            match same {
                Some((_, hs, forced)) => {
                    hs.extend(h);
                    *forced |= h.is_none();
                }
                None => cones.push((r, h.into_iter().collect(), h.is_none())),
            }
        }
        let mut parts = Vec::new();
        for (r, hs, forced) in cones {
            let reg = &self.posture.regions[r];
            let fr = [0, 1, 2].map(|k| p.var(format!("f{q}_{i}_r{r}_{k}"), -fcap, fcap));
            let on: Vec<(usize, f64)> = if forced { Vec::new() } else { hs.iter().map(|&h| (h, 1.0)).collect() };
            if !forced {
                for k in 0..3 {
                    for (sign, tag) in [(1.0, "+"), (-1.0, "-")] {
                        let mut terms = vec![(fr[k], sign)];
                        terms.extend(on.iter().map(|&(h, _)| (h, -fcap)));
                        p.row(format!("fr{q}_{i}_{r}_{k}{tag}"), terms, Sense::Le, 0.0);
                    }
                }
            }
            // aᵀf_r + tracking Σ H ≤ 0 (the margin only where the part is the foot's).
            for (k, a) in crate::friction::pyramid(&reg.normal, reg.mu / s.s_mu).iter().enumerate() {
                let mut terms: Vec<(usize, f64)> = (0..3).map(|l| (fr[l], a[l])).collect();
                terms.extend(on.iter().map(|&(h, _)| (h, self.tracking)));
                p.row(format!("cone{q}_{i}_{r}_{k}"), terms, Sense::Le, if forced { -self.tracking } else { 0.0 });
            }
            // nᵀf_r ≥ f_min Σ H_r
            let mut terms: Vec<(usize, f64)> = (0..3).map(|l| (fr[l], -reg.normal[l])).collect();
            let rhs = if forced { -s.min_normal } else { 0.0 };
            terms.extend(on.iter().map(|&(h, _)| (h, s.min_normal)));
            p.row(format!("press{q}_{i}_{r}"), terms, Sense::Le, rhs);
            parts.push(fr);
        }
        for k in 0..3 {
            let mut terms: Vec<(usize, f64)> = (0..3).map(|l| (fv[l], r0[(k, l)])).collect();
            terms.extend(parts.iter().map(|fr| (fr[k], -1.0)));
            p.row(format!("fsum{q}_{i}_{k}"), terms, Sense::Eq, 0.0);
        }
    }

    /// Checks the problem fits its envelope: one per contact, boxes ordered, finite.
    fn check(&self, s: &CoupledSettings) -> Result<(), PlannerError> {
        let bad = |m: String| Err(PlannerError::Coupled(m));
        if self.envelope.len() != self.order.len() || self.order.len() != self.posture.start.contacts.len() || self.torques.len() != self.order.len() {
            return bad(format!("{} envelopes and {} places in the order for {} contacts", self.envelope.len(), self.order.len(), self.posture.start.contacts.len()));
        }
        if self.modes.len() == 1 || self.modes.iter().any(|m| m.limbs.len() != self.order.len() || m.limbs.iter().zip(&self.envelope).any(|(l, e)| l.leg != e.leg)) {
            return bad(format!("{} modes: a multi-mode envelope has two or more, each a box for every contact ({}), in the same order", self.modes.len(), self.order.len()));
        }
        for e in self.envelope.iter().chain(self.modes.iter().flat_map(|m| &m.limbs)) {
            for (what, b) in [("position", &e.position), ("force", &e.force)] {
                if (0..3).any(|k| !(b[0][k].is_finite() && b[1][k].is_finite() && b[0][k] < b[1][k])) {
                    return bad(format!("leg {}: its {what} box {b:?} is not [lower, upper] with lower < upper, finite", e.leg));
                }
            }
        }
        if !(s.s_mu >= 1.0 && s.s_mu.is_finite() && s.s_tau >= 1.0 && s.s_tau.is_finite())
            || !(s.min_normal >= 0.0 && s.min_normal < s.max_normal)
            || !(s.w_force >= 0.0)
            || !(s.gap > 0.0)
            || s.max_nodes == 0
        {
            return bad(format!("settings out of range: {s:?}"));
        }
        Ok(())
    }

    /// P1: the posture program with the instants' statics under the envelope.
    pub fn program(&self, ps: &PostureSettings, s: &CoupledSettings) -> Result<Program, PlannerError> {
        self.check(s)?;
        let (mut p, lay) = self.posture.build(ps)?;
        self.slick(&mut p, &lay, s)?;
        self.statics(&mut p, &lay, ps, s, &Statics::Relaxed);
        Ok(p)
    }

    /// P1 → P2: P1 solved, then, for [`Projection::Positions`], the positions projected
    /// (for [`Projection::Forces`] the force planner is P2: the plan's schedule).
    pub fn solve(&self, ps: &PostureSettings, s: &CoupledSettings) -> Result<CoupledPlan, PlannerError> {
        let p1 = self.solve_p1(ps, s)?;
        match s.projection {
            Projection::Forces => Ok(p1),
            Projection::Positions => self.projected(ps, s, &p1),
        }
    }

    /// P1 alone: its postures and forces (`projection` is [`Projection::Forces`]: the
    /// force planner projects them when the plan is scheduled).
    pub fn solve_p1(&self, ps: &PostureSettings, s: &CoupledSettings) -> Result<CoupledPlan, PlannerError> {
        self.solve_statics(ps, s, &Statics::Relaxed)
    }

    /// The accurate formulation the text compares P1 with ("MICP without envelope",
    /// Table 5.3): P1 with each moment's envelope piecewise over `cells` cells of each arm
    /// axis's range in the envelope (the wide, heuristic boxes make it a formulation of P
    /// itself, exact as the cells shrink), a binary a cell.
    pub fn solve_accurate(&self, ps: &PostureSettings, s: &CoupledSettings, cells: usize) -> Result<CoupledPlan, PlannerError> {
        self.solve_statics(ps, s, &Statics::Gridded(cells.max(1)))
    }

    fn solve_statics(&self, ps: &PostureSettings, s: &CoupledSettings, how: &Statics) -> Result<CoupledPlan, PlannerError> {
        self.check(s)?;
        let (mut p, lay) = self.posture.build(ps)?;
        self.slick(&mut p, &lay, s)?;
        let posture_only = p.clone();
        let vars = self.statics(&mut p, &lay, ps, s, how);
        let branch = BranchSettings { gap: s.gap, max_nodes: s.max_nodes, ..BranchSettings::default() };
        let incumbent = if p.binaries() > 0 { self.incumbent(&posture_only, &p, &lay, ps) } else { None };
        let sol = mip::solve_from(&p, &branch, incumbent).map_err(|e| PlannerError::PosturePlan(Box::new(e)))?;
        let x = sol.x.clone();
        let r0 = self.r0();
        let instants = self.instants(ps.rounds, s.instants);
        let body: Vec<Vec<Vector3<f64>>> = vars.f.iter().map(|row| row.iter().map(|fv| fv.map_or(Vector3::zeros(), |v| Vector3::new(x[v[0]], x[v[1]], x[v[2]]))).collect()).collect();
        let moment_residual = self.residual(&lay, &x, &instants, &body);
        let (variables, binaries, constraints) = (p.names.len(), p.binaries(), p.rows.len() + p.cones.len());
        let plan = self.posture.plan_of(ps, &p, &lay, sol.clone());
        let forces = instants.iter().zip(&body).map(|(inst, row)| InstantForces { instant: inst.clone(), forces: row.iter().map(|f| (r0 * f).into()).collect() }).collect();
        let modes = vars.modes.iter().map(|round| round.iter().map(|z| (0..z.len()).max_by(|&a, &b| x[z[a]].total_cmp(&x[z[b]]))).collect()).collect();
        let p1 = MipSolution { x: Vec::new(), ..sol };
        Ok(CoupledPlan { plan, p1, variables, binaries, constraints, projection: Projection::Forces, forces, moment_residual, projected_residual: moment_residual, refinements: 0, modes })
    }

    /// P2 of the positions from P1's plan `p1` ([`CoupledProblem::project_positions`]
    /// with its forces): the plan with the projected postures.
    pub fn projected(&self, ps: &PostureSettings, s: &CoupledSettings, p1: &CoupledPlan) -> Result<CoupledPlan, PlannerError> {
        let (plan, projected_residual) = self.project_positions(ps, s, &p1.plan, &p1.body_forces())?;
        Ok(CoupledPlan { plan, projection: Projection::Positions, projected_residual, ..p1.clone() })
    }

    /// A first incumbent for P1: the decoupled posture plan (the posture program alone,
    /// off the slippery regions), its regions kept in P1 with the statics (one convex
    /// solve); `None` if its regions have no forces.
    fn incumbent(&self, posture_only: &Program, p1: &Program, lay: &Layout, ps: &PostureSettings) -> Option<(f64, Vec<f64>)> {
        let branch = BranchSettings { gap: ps.gap.max(1e-3), max_nodes: ps.max_nodes.min(INCUMBENT_NODES), ..BranchSettings::default() };
        let decoupled = mip::solve(posture_only, &branch).ok()?;
        let strategy = self.posture.plan_of(ps, posture_only, lay, decoupled).strategy();
        let mut fixed = p1.clone();
        self.posture.fix_strategy(&mut fixed, lay, ps, &strategy).ok()?;
        // (The modes' binaries are left to a short search.)
        let nodes = if self.modes.is_empty() { 1 } else { INCUMBENT_NODES };
        let sol = mip::solve(&fixed, &BranchSettings { max_nodes: nodes, ..BranchSettings::default() }).ok()?;
        Some((sol.objective, sol.x))
    }

    /// P2 keeping P1's forces `forces` (per instant, per contact, body frame) and regions:
    /// the posture program with the moment balance (5.11) exact, linear in the positions.
    /// Its plan and moment residual; [`PlannerError::Projection`] when no positions balance
    /// those forces.
    pub fn project_positions(&self, ps: &PostureSettings, s: &CoupledSettings, p1: &PosturePlan, forces: &[Vec<Vector3<f64>>]) -> Result<(PosturePlan, f64), PlannerError> {
        let (mut p, lay) = self.posture.build(ps)?;
        self.posture.fix_strategy(&mut p, &lay, ps, &p1.strategy())?;
        self.statics(&mut p, &lay, ps, s, &Statics::Fixed(forces));
        let branch = BranchSettings { gap: s.gap, max_nodes: 1, ..BranchSettings::default() };
        match mip::solve(&p, &branch) {
            Ok(sol) => {
                let residual = self.residual(&lay, &sol.x, &self.instants(ps.rounds, s.instants), forces);
                Ok((self.posture.plan_of(ps, &p, &lay, sol), residual))
            }
            Err(PlannerError::ProgramInfeasible) => Err(PlannerError::Projection("no positions balance P1's forces' moments in P1's regions (condition 3 of the theorem fails: the envelope over-relaxed, and the instants share footholds, so that forces kept at every instant over-determine the positions)".into())),
            Err(e) => Err(PlannerError::PosturePlan(Box::new(e))),
        }
    }

    /// The largest `‖Σ_i p_i × f_i‖` over the instants, N·m (positions from `x`).
    fn residual(&self, lay: &Layout, x: &[f64], instants: &[Instant], forces: &[Vec<Vector3<f64>>]) -> f64 {
        instants
            .iter()
            .zip(forces)
            .map(|(inst, row)| {
                let mut m = Vector3::zeros();
                for (i, f) in row.iter().enumerate() {
                    if inst.lifted == Some(i) {
                        continue;
                    }
                    let arm = self.arm(lay, inst, i);
                    m += Vector3::new(arm[0].value(x), arm[1].value(x), arm[2].value(x)).cross(f);
                }
                m.norm()
            })
            .fold(0.0, f64::max)
    }
}
