//! The transition planner of dissertation section 5.3: rounds of body position and toe
//! positions from a start posture (standing on the ground) to a goal posture (braced on
//! the walls), with the contact sequence chosen by the program itself through the
//! complementarity between each toe's contact distance and its normal force (eq 5.17a-b).
//!
//! A round `i = 1..=M` lifts a group of legs, swings them to their next footholds, places
//! them, then moves the body from `p_B[i−1]` to `p_B[i]` with every foot on a surface (the
//! gait of [`crate::control::transition_gait`]). Its critical instant is the lift: the body
//! at `p_B[i−1]`, the legs that stay down at `p_j[i−1]` carrying it. For each leg `j` and
//! round `i` the binary `c_ij` says whether the leg swings (its contact distance
//! `(p_ij)_z > 0`) or stays (`(p_ij)_z = 0`); the force `f_ij` of the lift instant and the
//! distance are complementary (eq 5.17b), written exactly with the binary and big-M:
//!
//! ```text
//! minimize   w_lift Σ c_ij + w_foot Σ ‖p_j[i] − p_j[i−1]‖² + w_body Σ ‖p_B[i] − p_B[i−1]‖² + w_force Σ ‖f_ij‖²
//! subject to |f_ij,k| ≤ F (1 − c_ij)                         (no force off the surface, 5.17)
//!            |p_j[i] − p_j[i−1]|_k ≤ ΔP_k c_ij                (a foot in contact stays: distance 0)
//!            (f_ij)_n ≥ 0, friction pyramid of μ/S_μ          (on the region of p_j[i−1], 5.15)
//!            Σ_j f_ij = −m g,  Σ_j (p̄_j[i−1] − c̄[i−1]) × f_ij = 0   (statics, 5.8 and 5.10)
//!            ‖p_j[i] − p_B[i] − R₀v_j‖ ≤ ΔFK_j, ‖p_j[i] − p_B[i−1] − R₀v_j‖ ≤ ΔFK_j (5.16)
//!            |p_B[i] − p_B[i−1]|_k ≤ Δp_k,  H_jir ⇒ p_j[i] ∈ region r, Σ_r H_jir = 1
//!            p[0] = start, p[M] = goal
//! ```
//!
//! Choice of formulation: the complementarity is a disjunction per leg and round (in
//! contact and loaded, or lifted and unloaded), so one binary per pair with big-M bounds
//! on the force and on the step is exact (the bounds `F` and `ΔP` are physical: the most
//! a foot may push and the longest swing), keeps the program a mixed-integer SOCP that
//! [`crate::mip`] solves and any MIP solver reads from its MPS export, and branches on the
//! contact sequence directly. SOS1 would need branching our branch-and-bound does not do;
//! a relaxed penalty (as in [64]) would not be exact. The moment balance is bilinear in the
//! toe positions and the forces (eq 5.11), and the torques `Jᵀf + τ_g` depend on the
//! posture: both are written about a reference posture (its arms `p̄ − c̄` to the centre
//! of mass `c̄`, its legs' Jacobians and gravity torques by inverse kinematics), the
//! straight line from the start to the goal for the search; the search's contact
//! sequence and regions are then kept and the continuous program solved again about its
//! own solution until the toes move less than [`TransitionSettings::tolerance`]: at that
//! fixed point moments and torques are exact, and [`TransitionPlan::moment_residual`]
//! reports what is left. The search's proof (gap, bound) is about its reference; the
//! force planner ([`crate::force`], the limbs' compliance) checks every instant of the
//! plan ([`TransitionPlan::check_forces`]).

use crate::contact::{Contact, Posture};
use crate::force::{plan_forces, ForcePlan, ForceSettings};
use crate::mip::{self, BranchSettings, MipSolution, Program, Sense};
use crate::posture::Region;
use crate::torque_map::TorqueMap;
use crate::PlannerError;
use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use robots::RobotModel;

/// Settings of the transition planner.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransitionSettings {
    /// Rounds M (each lifts a group of legs, possibly none).
    pub rounds: usize,
    /// Friction safety factor of the lift instants' cones (section 5.3: 1.1).
    pub s_mu: f64,
    /// Torque safety factor the force planner must find at every instant (section 5.3: 1.8).
    pub s_tau: f64,
    /// Largest body step per round along x, y, z, m.
    pub body_step: [f64; 3],
    /// Largest swing per round along x, y, z, m (also the big-M of "a foot in contact stays").
    pub foot_step: [f64; 3],
    /// Radius ΔFK of each foot's workspace ball about its nominal place, m.
    pub workspace_radius: f64,
    /// Per leg name, its own radius (the bricks case of Fig 5.15 reduces the left legs').
    pub leg_workspace: std::collections::BTreeMap<String, f64>,
    /// The most a foot may push, N (the big-M of the complementarity on the force).
    pub max_force: f64,
    /// Least normal force of a foot in contact at a lift instant, N: with at least
    /// `min_support` feet down, the centre of mass stays that far inside their polygon.
    pub min_normal_force: f64,
    /// Least number of feet down at a lift instant (3: never a line of two).
    pub min_support: usize,
    /// Weights: a lift, a squared foot step (1/m²), a squared body step (1/m²), a squared force (1/N²).
    pub w_lift: f64,
    pub w_foot: f64,
    pub w_body: f64,
    pub w_force: f64,
    /// Regions shrink by this much on every edge, m.
    pub margin: f64,
    /// Solves about the previous solution's moment arms, at most.
    pub iterations: usize,
    /// The toes moving less than this between two solves ends them, m.
    pub tolerance: f64,
    /// Relative optimality gap at which the search stops (1 %: many contact sequences
    /// differ by less, and proving which of them is best costs thousands of nodes).
    pub gap: f64,
    pub max_nodes: usize,
}

impl Default for TransitionSettings {
    fn default() -> Self {
        TransitionSettings {
            rounds: 3,
            s_mu: 1.1,
            s_tau: 1.8,
            body_step: [0.05, 0.05, 0.12],
            foot_step: [0.15, 0.35, 0.35],
            workspace_radius: 0.16,
            leg_workspace: Default::default(),
            max_force: 150.0,
            min_normal_force: 10.0,
            min_support: 3,
            w_lift: 1.0,
            w_foot: 1.0,
            w_body: 1.0,
            w_force: 1e-5,
            margin: 0.03,
            iterations: 6,
            tolerance: 1e-3,
            gap: 1e-2,
            max_nodes: 5_000,
        }
    }
}

/// What to plan: from `start` to `goal` (both with every leg in contact, same legs in
/// the same order) over `regions`.
#[derive(Debug, Clone)]
pub struct TransitionProblem {
    pub start: Posture,
    pub goal: Posture,
    /// Nominal place of each foot in the body frame (its workspace ball's centre), in
    /// the order of `start.contacts`.
    pub nominal: Vec<Point3<f64>>,
    pub regions: Vec<Region>,
    /// A contact sequence given by hand: per round, the legs that lift (and, if named,
    /// the surface each lands on); `None`: the planner chooses.
    pub sequence: Option<Vec<Vec<Lift>>>,
    /// Friction the planner assumes on every surface instead of the regions' own (the
    /// hardware planner of Fig 5.15 did not know how slick the bricks were); `None`: the
    /// regions' μ.
    pub assumed_mu: Option<f64>,
}

/// A leg lifted in a round of a sequence given by hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Lift {
    /// Robot leg index.
    pub leg: usize,
    /// The surface it lands on: a region's name, or the name of what it is part of
    /// (`left` for `left/3`); `None`: the planner chooses.
    pub surface: Option<String>,
}

impl Lift {
    /// Whether region `name` is (part of) this lift's surface.
    pub fn lands_on(&self, name: &str) -> bool {
        self.surface.as_ref().is_none_or(|s| name == s || name.starts_with(&format!("{s}/")))
    }
}

/// One planned round: where the body and the feet are at its end, which legs lifted in
/// it, and the forces of its lift instant.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TransitionRound {
    pub body_position: [f64; 3],
    pub feet: Vec<[f64; 3]>,
    /// Index into `TransitionPlan::regions` of each foot's region.
    pub regions: Vec<usize>,
    /// Per foot: whether it lifted in this round (round 0: none).
    pub lifted: Vec<bool>,
    /// Per foot: the surface's force on it at the lift instant, N (0 for a lifted foot).
    pub forces: Vec<[f64; 3]>,
    /// Per foot: contact distance × normal force at the lift instant (eq 5.17b), N·m.
    pub complementarity: Vec<f64>,
}

/// The plan and what the solver proved.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TransitionPlan {
    /// Round 0 is the start; rounds 1..=M are planned, M ends at the goal.
    pub rounds: Vec<TransitionRound>,
    /// Robot leg index of each foot.
    pub legs: Vec<usize>,
    pub leg_names: Vec<String>,
    #[serde(skip)]
    pub start_rotation: nalgebra::UnitQuaternion<f64>,
    pub region_names: Vec<String>,
    #[serde(skip)]
    pub region_data: Vec<Region>,
    /// The branch-and-bound's search for the contact sequence and regions, about the
    /// moment arms and torque maps of the straight line from the start to the goal: its
    /// objective, bound and gap are that program's.
    pub solution: MipSolution,
    /// The plan's objective with its sequence and regions kept and the continuous part
    /// solved about its own arms, to their fixed point.
    pub objective: f64,
    /// Solves of the program: the search, then the continuous ones.
    pub iterations: usize,
    /// Largest moment imbalance of any lift instant at the plan's own toes and centre of
    /// mass, N·m (what the fixed point of the arms leaves).
    pub moment_residual: f64,
    /// Wall time of all solves, s (not serialized: results are deterministic).
    #[serde(skip)]
    pub time: f64,
    pub variables: usize,
    pub binaries: usize,
    pub constraints: usize,
}

/// Indices of the program's variables.
struct Layout {
    /// Per round 1..M−1 (index i − 1): body position.
    body: Vec<[usize; 3]>,
    /// Per round 1..M−1, per foot.
    feet: Vec<Vec<[usize; 3]>>,
    /// Per round 1..M, per foot: the lift binary (None: fixed by a given sequence, with its value).
    lift: Vec<Vec<Result<usize, bool>>>,
    /// Per round 1..M, per foot: the lift instant's force.
    force: Vec<Vec<[usize; 3]>>,
    /// Per round 1..M−1, per foot: (region, binary or None if it is the only one).
    choice: Vec<Vec<Vec<(usize, Option<usize>)>>>,
}

/// What a lift instant's program is written about, per foot.
struct Reference {
    /// Toe less centre of mass, world, m.
    arm: Vector3<f64>,
    /// `None` where the reference toe is out of the leg's reach (no torque rows then).
    torque: Option<TorqueMap>,
}

/// A point of the program: a constant or three variables.
#[derive(Clone, Copy)]
enum At {
    Fixed(Vector3<f64>),
    Var([usize; 3]),
}

impl At {
    /// `Σ coef · this_k` as terms and a constant, along axis `k`.
    fn axis(&self, k: usize, coef: f64, terms: &mut Vec<(usize, f64)>) -> f64 {
        match self {
            At::Fixed(v) => coef * v[k],
            At::Var(x) => {
                terms.push((x[k], coef));
                0.0
            }
        }
    }

    fn value(&self, x: &[f64]) -> Vector3<f64> {
        match self {
            At::Fixed(v) => *v,
            At::Var(i) => Vector3::new(x[i[0]], x[i[1]], x[i[2]]),
        }
    }
}

/// The regions a transition's feet may stand on: the ground's cells, the walls' and
/// steps' faces, and the tops of obstacles (faces turned up), each shrunk by `margin`
/// (m). An obstacle's sides are left out: a foot pushing on a brick's side is not a
/// foothold the transition plans.
pub fn transition_regions(world: &worlds::World, margin: f64) -> Vec<Region> {
    use worlds::SurfaceKind;
    world
        .contact_surfaces()
        .iter()
        .filter(|s| match s.kind {
            SurfaceKind::Ground | SurfaceKind::Wall | SurfaceKind::Step => true,
            SurfaceKind::Obstacle => s.normal.z > 0.5,
            SurfaceKind::Hold => false,
        })
        .filter_map(|s| Region::from_surface(s, margin))
        .collect()
}

impl TransitionProblem {
    fn mu(&self, r: usize) -> f64 {
        self.assumed_mu.unwrap_or(self.regions[r].mu)
    }

    /// The region holding `p` (within 2 mm), the first of them.
    fn region_of(&self, p: &Point3<f64>) -> Option<usize> {
        (0..self.regions.len()).find(|&r| self.regions[r].contains(p, 2e-3))
    }

    fn radius(&self, robot: &RobotModel, s: &TransitionSettings, i: usize) -> f64 {
        let name = &robot.legs[self.start.contacts[i].leg].name;
        s.leg_workspace.get(name).copied().unwrap_or(s.workspace_radius)
    }

    /// Checks the problem and the settings: the message names what is wrong.
    pub fn check(&self, robot: &RobotModel, s: &TransitionSettings) -> Result<(), PlannerError> {
        let bad = |m: String| Err(PlannerError::Transition(m));
        if s.rounds == 0 {
            return bad("rounds must be at least 1".into());
        }
        let nf = self.start.contacts.len();
        if self.goal.contacts.len() != nf || self.start.contacts.iter().zip(&self.goal.contacts).any(|(a, b)| a.leg != b.leg) {
            return bad("the goal must hold the same legs as the start, in the same order".into());
        }
        if self.nominal.len() != nf {
            return bad(format!("{} nominal places for {nf} feet", self.nominal.len()));
        }
        for (i, (a, b)) in self.start.contacts.iter().zip(&self.goal.contacts).enumerate() {
            let name = &robot.legs[a.leg].name;
            if self.region_of(&a.point).is_none() {
                return bad(format!("the start foot of {name} at {:?} is on no region", <[f64; 3]>::from(a.point)));
            }
            if self.region_of(&b.point).is_none() {
                return bad(format!("the goal foot of {name} at {:?} is on no region (a margin of {} m is kept from every edge)", <[f64; 3]>::from(b.point), s.margin));
            }
            let rho = self.radius(robot, s, i);
            for (what, p, body) in [("start", a.point, &self.start.body), ("goal", b.point, &self.goal.body)] {
                let d = (p - body * self.nominal[i]).norm();
                if d > rho + 1e-6 {
                    return bad(format!("the {what} foot of {name} is {d:.3} m from its nominal place, beyond its workspace radius {rho:.3} m: the {what} posture is unreachable"));
                }
            }
            let span = b.point - a.point;
            for k in 0..3 {
                if span[k].abs() > s.foot_step[k] * s.rounds as f64 + 1e-9 {
                    return bad(format!("{name} must travel {:.3} m along axis {k}, more than {} rounds of foot_step {} m: the goal is unreachable", span[k].abs(), s.rounds, s.foot_step[k]));
                }
            }
        }
        let span = self.goal.body.translation.vector - self.start.body.translation.vector;
        for k in 0..3 {
            if span[k].abs() > s.body_step[k] * s.rounds as f64 + 1e-9 {
                return bad(format!("the body must travel {:.3} m along axis {k}, more than {} rounds of body_step {} m: the goal is unreachable", span[k].abs(), s.rounds, s.body_step[k]));
            }
        }
        if let Some(seq) = &self.sequence {
            if seq.len() != s.rounds {
                return bad(format!("the sequence has {} rounds, the plan {}", seq.len(), s.rounds));
            }
            for (i, group) in seq.iter().enumerate() {
                for l in group {
                    let Some(f) = self.start.contacts.iter().position(|c| c.leg == l.leg) else {
                        return bad(format!("round {}: leg index {} is not one of the robot's feet", i + 1, l.leg));
                    };
                    if let Some(name) = &l.surface {
                        if !self.regions.iter().any(|r| l.lands_on(&r.name)) {
                            return bad(format!("round {}: {} lands on `{name}`, which is no surface of the world", i + 1, robot.legs[l.leg].name));
                        }
                        let goal = self.region_of(&self.goal.contacts[f].point).expect("checked");
                        if i + 1 == s.rounds && !l.lands_on(&self.regions[goal].name) {
                            return bad(format!("round {}: {} lands on `{name}`, but its goal is on `{}`", i + 1, robot.legs[l.leg].name, self.regions[goal].name));
                        }
                    }
                }
            }
        }
        for (k, v) in [("s_mu", s.s_mu), ("s_tau", s.s_tau)] {
            if !(v >= 1.0 && v.is_finite()) {
                return bad(format!("{k} = {v}: a safety factor must be >= 1"));
            }
        }
        if !(s.max_force > 0.0 && s.max_force.is_finite()) {
            return bad(format!("max_force = {}: must be a positive force, N", s.max_force));
        }
        Ok(())
    }

    /// The program about the references `refs[i][f]` (round i + 1's lift instant, foot f).
    fn build(&self, robot: &RobotModel, s: &TransitionSettings, refs: &[Vec<Reference>]) -> (Program, Layout) {
        let m = s.rounds;
        let nf = self.start.contacts.len();
        let mut p = Program::default();
        let start_regions: Vec<usize> = self.start.contacts.iter().map(|c| self.region_of(&c.point).expect("checked")).collect();
        let goal_regions: Vec<usize> = self.goal.contacts.iter().map(|c| self.region_of(&c.point).expect("checked")).collect();
        let (b0, bm) = (self.start.body.translation.vector, self.goal.body.translation.vector);
        let mut lay = Layout { body: vec![], feet: vec![], lift: vec![], force: vec![], choice: vec![] };
        for i in 1..m {
            lay.body.push([0, 1, 2].map(|k| {
                let (lo, hi) = ((b0[k] - s.body_step[k] * i as f64).max(bm[k] - s.body_step[k] * (m - i) as f64), (b0[k] + s.body_step[k] * i as f64).min(bm[k] + s.body_step[k] * (m - i) as f64));
                p.var(format!("body{i}_{k}"), lo.min(hi), hi.max(lo))
            }));
            let body_bounds: Vec<(f64, f64)> = lay.body[i - 1].iter().map(|&v| (p.lower[v], p.upper[v])).collect();
            let feet = (0..nf)
                .map(|f| {
                    let (a, g) = (self.start.contacts[f].point, self.goal.contacts[f].point);
                    let v = self.start.body.rotation * self.nominal[f].coords;
                    let rho = self.radius(robot, s, f);
                    [0, 1, 2].map(|k| {
                        // Reached by the steps from the start and to the goal, and inside
                        // the workspace ball about any body position of this round.
                        let lo = (a[k] - s.foot_step[k] * i as f64).max(g[k] - s.foot_step[k] * (m - i) as f64).max(body_bounds[k].0 + v[k] - rho);
                        let hi = (a[k] + s.foot_step[k] * i as f64).min(g[k] + s.foot_step[k] * (m - i) as f64).min(body_bounds[k].1 + v[k] + rho);
                        p.var(format!("foot{i}_{f}_{k}"), lo.min(hi), hi.max(lo))
                    })
                })
                .collect();
            lay.feet.push(feet);
        }
        let body = |i: usize| -> At {
            if i == 0 {
                At::Fixed(b0)
            } else if i == m {
                At::Fixed(bm)
            } else {
                At::Var(lay.body[i - 1])
            }
        };
        let foot = |i: usize, f: usize| -> At {
            if i == 0 {
                At::Fixed(self.start.contacts[f].point.coords)
            } else if i == m {
                At::Fixed(self.goal.contacts[f].point.coords)
            } else {
                At::Var(lay.feet[i - 1][f])
            }
        };
        // Regions of the intermediate rounds.
        for i in 1..m {
            let mut per_foot = Vec::new();
            for f in 0..nf {
                let x = lay.feet[i - 1][f];
                let (lo, hi) = ([0, 1, 2].map(|k| p.lower[x[k]]), [0, 1, 2].map(|k| p.upper[x[k]]));
                let leg = self.start.contacts[f].leg;
                let given = self.sequence.as_ref().and_then(|seq| seq[i - 1].iter().find(|l| l.leg == leg));
                let reachable: Vec<usize> = (0..self.regions.len())
                    .filter(|&r| (0..3).all(|k| self.regions[r].min[k] <= hi[k] + 1e-9 && self.regions[r].max[k] >= lo[k] - 1e-9))
                    .filter(|&r| given.is_none_or(|l| l.lands_on(&self.regions[r].name)))
                    .collect();
                let forced = reachable.len() == 1;
                let mut group = Vec::new();
                for &r in &reachable {
                    let reg = &self.regions[r];
                    let h = (!forced).then(|| p.binary_var(format!("H{i}_{f}_{}", reg.name)));
                    let mut rows: Vec<(Vector3<f64>, f64)> = reg.edges.clone();
                    rows.push((reg.normal, reg.offset));
                    rows.push((-reg.normal, -reg.offset));
                    for (e, (a, bb)) in rows.into_iter().enumerate() {
                        let terms: Vec<(usize, f64)> = (0..3).map(|k| (x[k], a[k])).collect();
                        match h {
                            Some(h) => {
                                let big = (0..3).map(|k| (a[k] * lo[k]).max(a[k] * hi[k])).sum::<f64>() - bb;
                                if big > 0.0 {
                                    let mut terms = terms;
                                    terms.push((h, big));
                                    p.row(format!("reg{i}_{f}_{r}_{e}"), terms, Sense::Le, bb + big);
                                }
                            }
                            None => p.row(format!("reg{i}_{f}_{r}_{e}"), terms, Sense::Le, bb),
                        }
                    }
                    group.push((r, h));
                }
                let hs: Vec<usize> = group.iter().filter_map(|g| g.1).collect();
                if !hs.is_empty() {
                    p.row(format!("one{i}_{f}"), hs.iter().map(|&h| (h, 1.0)).collect(), Sense::Eq, 1.0);
                    p.one_hot.push(hs);
                }
                per_foot.push(group);
            }
            lay.choice.push(per_foot);
        }
        // The region of foot f at round i, as (region, binary) pairs (a fixed one: None).
        let regions_at = |i: usize, f: usize| -> Vec<(usize, Option<usize>)> {
            if i == 0 {
                vec![(start_regions[f], None)]
            } else if i == m {
                vec![(goal_regions[f], None)]
            } else {
                lay.choice[i - 1][f].clone()
            }
        };
        let weight = robot.total_mass * crate::force::ForceSettings::default().gravity;
        let fmax = s.max_force;
        for i in 1..=m {
            let mut lifts = Vec::new();
            let mut forces = Vec::new();
            for f in 0..nf {
                let leg = self.start.contacts[f].leg;
                let lift = match &self.sequence {
                    Some(seq) => Err(seq[i - 1].iter().any(|l| l.leg == leg)),
                    None => Ok(p.binary_var(format!("lift{i}_{f}"))),
                };
                if let Ok(c) = lift {
                    p.branch_first.push(c);
                }
                let fv = [0, 1, 2].map(|k| p.var(format!("f{i}_{f}_{k}"), -fmax, fmax));
                // Complementarity (5.17): |f_k| ≤ F (1 − c).
                for k in 0..3 {
                    match lift {
                        Ok(c) => {
                            p.row(format!("comp{i}_{f}_{k}+"), vec![(fv[k], 1.0), (c, fmax)], Sense::Le, fmax);
                            p.row(format!("comp{i}_{f}_{k}-"), vec![(fv[k], -1.0), (c, fmax)], Sense::Le, fmax);
                        }
                        Err(true) => {
                            (p.lower[fv[k]], p.upper[fv[k]]) = (0.0, 0.0);
                        }
                        Err(false) => {}
                    }
                }
                // A foot in contact stays: |p[i] − p[i−1]|_k ≤ ΔP_k c; a lifted one steps
                // at most ΔP_k.
                let (now, before) = (foot(i, f), foot(i - 1, f));
                for k in 0..3 {
                    let mut terms = Vec::new();
                    let c = now.axis(k, 1.0, &mut terms) + before.axis(k, -1.0, &mut terms);
                    let (mut up, mut down) = (terms.clone(), terms);
                    let bound = match lift {
                        Ok(l) => {
                            up.push((l, -s.foot_step[k]));
                            down.push((l, s.foot_step[k]));
                            0.0
                        }
                        Err(true) => s.foot_step[k],
                        Err(false) => 0.0,
                    };
                    if up.is_empty() {
                        continue; // start to goal in one round: checked against the bounds below
                    }
                    p.row(format!("stay{i}_{f}_{k}+"), up, Sense::Le, bound - c);
                    p.row(format!("stay{i}_{f}_{k}-"), down, Sense::Ge, -bound - c);
                }
                // The swing's cost: w_foot ‖Δp‖², in perspective form ‖Δp‖²/c ≤ t where
                // the lift is the program's (a fractional lift pays for its whole step).
                let step: Vec<(Vec<(usize, f64)>, f64)> = (0..3)
                    .map(|k| {
                        let mut t = Vec::new();
                        let c = now.axis(k, 1.0, &mut t) + before.axis(k, -1.0, &mut t);
                        (t, c)
                    })
                    .collect();
                if s.w_foot > 0.0 && step.iter().any(|(t, _)| !t.is_empty()) {
                    match lift {
                        Ok(c) => {
                            let t = p.var(format!("swing{i}_{f}"), 0.0, f64::INFINITY);
                            p.rotated_cone(format!("swing{i}_{f}"), t, c, step);
                            p.linear[t] += s.w_foot;
                        }
                        Err(true) => {
                            for (t, c) in &step {
                                p.add_square(t, *c, s.w_foot);
                            }
                        }
                        Err(false) => {}
                    }
                }
                if let Ok(c) = lift {
                    p.linear[c] += s.w_lift;
                }
                if s.w_force > 0.0 {
                    for k in 0..3 {
                        p.add_square(&[(fv[k], 1.0)], 0.0, s.w_force);
                    }
                }
                // Friction pyramid on the region the foot stands on at the lift (round i − 1),
                // as the hull of the regions' cones: f = Σ_r f_r, each f_r in region r's
                // cone and zero unless H_r (|f_r,k| ≤ F H_r), its normal part at least
                // f_min (H_r − c): the relaxation is the cones' convex hull, not big-M's.
                let choices = regions_at(i - 1, f);
                let single = choices.len() == 1;
                let mut parts = Vec::new();
                for &(r, h) in &choices {
                    let fr = if single { fv } else { [0, 1, 2].map(|k| p.var(format!("f{i}_{f}_{r}_{k}"), -fmax, fmax)) };
                    parts.push(fr);
                    if let (Some(h), false) = (h, single) {
                        for k in 0..3 {
                            p.row(format!("fr{i}_{f}_{r}_{k}+"), vec![(fr[k], 1.0), (h, -fmax)], Sense::Le, 0.0);
                            p.row(format!("fr{i}_{f}_{r}_{k}-"), vec![(fr[k], -1.0), (h, -fmax)], Sense::Le, 0.0);
                        }
                    }
                    let reg = &self.regions[r];
                    let n = reg.normal;
                    for (q, a) in crate::friction::pyramid(&n, self.mu(r) / s.s_mu).iter().enumerate() {
                        p.row(format!("cone{i}_{f}_{r}_{q}"), (0..3).map(|k| (fr[k], a[k])).collect(), Sense::Le, 0.0);
                    }
                    // −nᵀf_r ≤ −f_min (H_r − c)
                    let mut terms: Vec<(usize, f64)> = (0..3).map(|k| (fr[k], -n[k])).collect();
                    let mut rhs = 0.0;
                    match h {
                        Some(h) => terms.push((h, s.min_normal_force)),
                        None => rhs -= s.min_normal_force,
                    }
                    match lift {
                        Ok(c) => terms.push((c, -s.min_normal_force)),
                        Err(true) => rhs += s.min_normal_force,
                        Err(false) => {}
                    }
                    p.row(format!("press{i}_{f}_{r}"), terms, Sense::Le, rhs);
                }
                if !single {
                    for k in 0..3 {
                        let mut terms = vec![(fv[k], 1.0)];
                        terms.extend(parts.iter().map(|fr| (fr[k], -1.0)));
                        p.row(format!("fsum{i}_{f}_{k}"), terms, Sense::Eq, 0.0);
                    }
                }
                lifts.push(lift);
                forces.push(fv);
            }
            // Enough feet down: Σ (1 − c) ≥ min_support.
            let fixed_down = lifts.iter().filter(|l| matches!(l, Err(false))).count() as f64;
            let free: Vec<(usize, f64)> = lifts.iter().filter_map(|l| l.ok().map(|c| (c, -1.0))).collect();
            if !free.is_empty() {
                let down_free = free.len() as f64;
                p.row(format!("support{i}"), free, Sense::Ge, s.min_support as f64 - fixed_down - down_free);
            }
            // Statics of the lift instant (5.8, 5.10, 5.14): the surfaces carry the weight,
            // and their moments about the centre of mass cancel.
            for k in 0..3 {
                let terms: Vec<(usize, f64)> = forces.iter().map(|fv| (fv[k], 1.0)).collect();
                p.row(format!("force{i}_{k}"), terms, Sense::Eq, if k == 2 { weight } else { 0.0 });
            }
            for k in 0..3 {
                let mut terms = Vec::new();
                for (f, fv) in forces.iter().enumerate() {
                    let r = crate::compliance::cross_matrix(&refs[i - 1][f].arm);
                    terms.extend((0..3).map(|l| (fv[l], r[(k, l)])));
                }
                p.row(format!("moment{i}_{k}"), terms, Sense::Eq, 0.0);
            }
            // Torque limits with S_τ (eq 4.3, τ = Jᵀf + τ_g at the reference posture) for
            // a foot down: |τ_k| ≤ τ_max/S_τ, relaxed by M c for a lifted one.
            for (f, fv) in forces.iter().enumerate() {
                let Some(t) = &refs[i - 1][f].torque else { continue };
                for k in 0..t.gravity.len() {
                    let limit = t.limit[k] / s.s_tau;
                    let terms: Vec<(usize, f64)> = (0..3).map(|l| (fv[l], t.jacobian[(l, k)])).collect();
                    let big = (0..3).map(|l| t.jacobian[(l, k)].abs()).sum::<f64>() * fmax + t.gravity[k].abs();
                    for (sign, tag) in [(1.0, "+"), (-1.0, "-")] {
                        let mut terms: Vec<(usize, f64)> = terms.iter().map(|&(v, a)| (v, sign * a)).collect();
                        match lifts[f] {
                            Ok(c) => terms.push((c, -big)),
                            Err(true) => continue,
                            Err(false) => {}
                        }
                        let rhs = limit - sign * t.gravity[k];
                        p.row(format!("torque{i}_{f}_{k}{tag}"), terms, Sense::Le, rhs);
                    }
                }
            }
            lay.lift.push(lifts);
            lay.force.push(forces);
        }
        // Valid cuts: a foot whose start and goal differ lifts at least once, and at
        // least as often as its longest axis needs swings of ΔP (the relaxation's
        // fractional lifts otherwise pay for a fraction of each).
        for f in 0..nf {
            let d = self.goal.contacts[f].point - self.start.contacts[f].point;
            // (Two footholds of one swing are both within ΔFK of the same body's nominal place.)
            let rho = self.radius(robot, s, f);
            let swings = (0..3).map(|k| (d[k].abs() / s.foot_step[k] - 1e-9).ceil()).fold((d.norm() / (2.0 * rho) - 1e-9).ceil(), f64::max).max(if d.norm() > 1e-9 { 1.0 } else { 0.0 });
            let free: Vec<(usize, f64)> = lay.lift.iter().filter_map(|l| l[f].ok().map(|c| (c, 1.0))).collect();
            let fixed = lay.lift.iter().filter(|l| matches!(l[f], Err(true))).count() as f64;
            if !free.is_empty() && swings > fixed {
                p.row(format!("lifts{f}"), free, Sense::Ge, swings - fixed);
            }
        }
        // A foot changes region only in a round it lifts: |H_ir − H_(i−1)r| ≤ c_i (the
        // relaxation may otherwise blend regions across a round it stands still).
        for f in 0..nf {
            for i in 1..=m {
                let Ok(c) = lay.lift[i - 1][f] else { continue };
                let (now, before) = (regions_at(i, f), regions_at(i - 1, f));
                let mut all: Vec<usize> = now.iter().chain(&before).map(|g| g.0).collect();
                all.sort_unstable();
                all.dedup();
                for r in all {
                    // H as terms and a constant: a fixed region is 1, a missing one 0.
                    let h = |list: &[(usize, Option<usize>)], sign: f64, terms: &mut Vec<(usize, f64)>| -> f64 {
                        match list.iter().find(|g| g.0 == r) {
                            Some((_, Some(v))) => {
                                terms.push((*v, sign));
                                0.0
                            }
                            Some((_, None)) => sign,
                            None => 0.0,
                        }
                    };
                    for sign in [1.0, -1.0] {
                        let mut terms = vec![(c, -1.0)];
                        let k = h(&now, sign, &mut terms) + h(&before, -sign, &mut terms);
                        if terms.len() > 1 || k > 0.0 {
                            p.row(format!("switch{i}_{f}_{r}_{sign}"), terms, Sense::Le, -k);
                        }
                    }
                }
            }
        }
        // Body steps.
        for i in 1..=m {
            for k in 0..3 {
                let mut terms = Vec::new();
                let c = body(i).axis(k, 1.0, &mut terms) + body(i - 1).axis(k, -1.0, &mut terms);
                if terms.is_empty() {
                    continue;
                }
                p.row(format!("bstep{i}_{k}+"), terms.clone(), Sense::Le, s.body_step[k] - c);
                p.row(format!("bstep{i}_{k}-"), terms.clone(), Sense::Ge, -s.body_step[k] - c);
                if s.w_body > 0.0 {
                    p.add_square(&terms, c, s.w_body);
                }
            }
        }
        // Workspace balls (5.16): each foot of round i from the body of rounds i and i − 1.
        let r0 = self.start.body.rotation;
        for i in 1..=m {
            for f in 0..nf {
                let v = r0 * self.nominal[f].coords;
                let rho = self.radius(robot, s, f);
                for (tag, bi) in [("now", i), ("before", i - 1)] {
                    let mut components = Vec::new();
                    let mut free = false;
                    for k in 0..3 {
                        let mut terms = Vec::new();
                        let c = foot(i, f).axis(k, 1.0, &mut terms) + body(bi).axis(k, -1.0, &mut terms) - v[k];
                        free |= !terms.is_empty();
                        components.push((terms, c));
                    }
                    if free {
                        p.cone(format!("ws{i}_{f}_{tag}"), components, rho);
                    }
                }
            }
        }
        (p, lay)
    }

    /// Plans the transition with `robot`'s mass and legs (its centre of mass from the
    /// reference postures' inverse kinematics).
    pub fn solve(&self, robot: &RobotModel, s: &TransitionSettings) -> Result<TransitionPlan, PlannerError> {
        self.check(robot, s)?;
        let started = std::time::Instant::now();
        let m = s.rounds;
        let mut rounds = self.straight_line(m);
        let mut total_nodes = 0;
        let mut total_ip_iterations = 0;
        let mut last: Option<(Program, Layout, MipSolution)> = None;
        let mut proof: Option<MipSolution> = None;
        let mut iterations = 0;
        for it in 0..s.iterations.max(1) {
            let refs = self.references(robot, &rounds);
            let (mut prog, lay) = self.build(robot, s, &refs);
            // One branch-and-bound, about the straight line; then its contact sequence and
            // regions are kept and only the continuous part is solved again about its own
            // arms, to their fixed point (a sequence that changed with every solve would
            // never settle its arms; a second search about the first plan's arms doubled
            // the time and changed no sequence of our scenarios).
            let search = it < 1;
            if !search {
                let (_, _, prev) = last.as_ref().expect("searched before");
                for v in 0..prog.names.len() {
                    if prog.binary[v] {
                        let x = prev.x[v].round();
                        (prog.lower[v], prog.upper[v]) = (x, x);
                    }
                }
            }
            let branch = BranchSettings { gap: s.gap, max_nodes: if search { s.max_nodes } else { 1 }, ..BranchSettings::default() };
            let sol = mip::solve(&prog, &branch).map_err(|e| match e {
                PlannerError::ProgramInfeasible => PlannerError::Transition(format!(
                    "no {m}-round transition{} meets the statics (friction at S_mu {}), the reach and the step bounds",
                    if self.sequence.is_some() { " with the given sequence" } else { "" },
                    s.s_mu
                )),
                e => PlannerError::PosturePlan(Box::new(e)),
            })?;
            total_nodes += sol.nodes;
            total_ip_iterations += sol.iterations;
            iterations += 1;
            if search {
                proof = Some(sol.clone());
            }
            let next: Vec<(Vector3<f64>, Vec<Point3<f64>>)> = (0..=m).map(|i| self.round_points(&lay, &sol.x, m, i)).collect();
            let moved = rounds.iter().zip(&next).flat_map(|(a, b)| a.1.iter().zip(&b.1).map(|(p, q)| (p - q).norm()).chain([(a.0 - b.0).norm()])).fold(0.0, f64::max);
            rounds = next;
            last = Some((prog, lay, sol));
            if moved < s.tolerance && iterations > 1 {
                break;
            }
        }
        let (prog, lay, sol) = last.expect("solved at least once");
        let objective = sol.objective;
        let mut plan = self.plan_of(robot, s, &prog, &lay, sol, iterations);
        // What the search proved (about the arms it was written about), with every
        // solve's nodes; the plan's own objective at its fixed point beside it.
        let mut proof = proof.expect("searched at least once");
        proof.nodes = total_nodes;
        proof.iterations = total_ip_iterations;
        proof.time = started.elapsed().as_secs_f64();
        proof.x.clear();
        plan.solution = proof;
        plan.objective = objective;
        plan.time = started.elapsed().as_secs_f64();
        Ok(plan)
    }

    /// The program about the straight-line reference (for export and inspection).
    pub fn program(&self, robot: &RobotModel, s: &TransitionSettings) -> Result<Program, PlannerError> {
        self.check(robot, s)?;
        Ok(self.build(robot, s, &self.references(robot, &self.straight_line(s.rounds))).0)
    }

    /// The first reference: body and toes of each of `m` rounds on the straight line from
    /// the start to the goal.
    fn straight_line(&self, m: usize) -> Vec<(Vector3<f64>, Vec<Point3<f64>>)> {
        (0..=m)
            .map(|i| {
                let t = i as f64 / m as f64;
                let body = self.start.body.translation.vector.lerp(&self.goal.body.translation.vector, t);
                (body, self.start.contacts.iter().zip(&self.goal.contacts).map(|(a, b)| a.point + (b.point - a.point) * t).collect())
            })
            .collect()
    }

    /// Body and toes of round `i` in solution `x`.
    fn round_points(&self, lay: &Layout, x: &[f64], m: usize, i: usize) -> (Vector3<f64>, Vec<Point3<f64>>) {
        let nf = self.start.contacts.len();
        if i == 0 {
            return (self.start.body.translation.vector, self.start.contacts.iter().map(|c| c.point).collect());
        }
        if i == m {
            return (self.goal.body.translation.vector, self.goal.contacts.iter().map(|c| c.point).collect());
        }
        let b = At::Var(lay.body[i - 1]).value(x);
        (b, (0..nf).map(|f| Point3::from(At::Var(lay.feet[i - 1][f]).value(x))).collect())
    }

    /// Each lift instant's references: per foot, its arm from the centre of mass of the
    /// posture (legs by inverse kinematics; a foot it cannot reach keeps its rest angles)
    /// and its leg's torque map there.
    fn references(&self, robot: &RobotModel, rounds: &[(Vector3<f64>, Vec<Point3<f64>>)]) -> Vec<Vec<Reference>> {
        let g = ForceSettings::default().gravity;
        let r0 = self.start.body.rotation;
        (1..rounds.len())
            .map(|i| {
                let (body, feet) = &rounds[i - 1];
                let com = self.center_of_mass(robot, body, feet);
                let pose = Isometry3::from_parts(Translation3::from(*body), r0);
                feet.iter()
                    .enumerate()
                    .map(|(f, p)| {
                        let toward = self.region_of(p).map_or(-self.start.contacts[f].normal, |r| -self.regions[r].normal);
                        let torque = TorqueMap::at(robot, self.start.contacts[f].leg, &pose, p, &toward, g);
                        Reference { arm: p.coords - com, torque }
                    })
                    .collect()
            })
            .collect()
    }

    /// The robot's centre of mass with the body at `body` and the toes at `feet`, world.
    fn center_of_mass(&self, robot: &RobotModel, body: &Vector3<f64>, feet: &[Point3<f64>]) -> Vector3<f64> {
        let pose = Isometry3::from_parts(Translation3::from(*body), self.start.body.rotation);
        let mut q = vec![0.0; robot.joints.len()];
        for leg in &robot.legs {
            for (&j, r) in leg.joints.iter().zip(&leg.rest) {
                q[j] = *r;
            }
        }
        for (f, p) in feet.iter().enumerate() {
            let c = &self.start.contacts[f];
            let toward = self.region_of(p).map_or(-c.normal, |r| -self.regions[r].normal);
            if let Ok(ql) = robot.legs[c.leg].kinematics.reach_in(&pose, p, &toward) {
                for (&j, v) in robot.legs[c.leg].joints.iter().zip(&ql) {
                    q[j] = *v;
                }
            }
        }
        (pose * robot.center_of_mass(&q)).coords
    }

    fn plan_of(&self, robot: &RobotModel, s: &TransitionSettings, prog: &Program, lay: &Layout, sol: MipSolution, iterations: usize) -> TransitionPlan {
        let m = s.rounds;
        let nf = self.start.contacts.len();
        let x = &sol.x;
        let region_at = |i: usize, f: usize| -> usize {
            if i == 0 {
                self.region_of(&self.start.contacts[f].point).expect("checked")
            } else if i == m {
                self.region_of(&self.goal.contacts[f].point).expect("checked")
            } else {
                let g = &lay.choice[i - 1][f];
                g.iter().max_by(|a, b| a.1.map_or(1.0, |h| x[h]).total_cmp(&b.1.map_or(1.0, |h| x[h]))).expect("a foot has a region").0
            }
        };
        let mut rounds = Vec::new();
        let mut residual: f64 = 0.0;
        for i in 0..=m {
            let (body, feet) = self.round_points(lay, x, m, i);
            let regions: Vec<usize> = (0..nf).map(|f| region_at(i, f)).collect();
            let (lifted, forces) = if i == 0 {
                (vec![false; nf], vec![[0.0; 3]; nf])
            } else {
                let lifted = lay.lift[i - 1].iter().map(|l| match l {
                    Ok(c) => x[*c] > 0.5,
                    Err(v) => *v,
                });
                let forces = lay.force[i - 1].iter().map(|fv| [x[fv[0]], x[fv[1]], x[fv[2]]]);
                (lifted.collect(), forces.collect())
            };
            rounds.push(TransitionRound { body_position: body.into(), feet: feet.iter().map(|p| (*p).into()).collect(), regions, lifted, forces, complementarity: vec![0.0; nf] });
        }
        // Exact moments at the plan's own toes and centre of mass; the complementarity
        // residual: a lifted foot's contact distance (its swing's lift, at least the
        // distance between its footholds' planes) times its normal force.
        for i in 1..=m {
            let (before, after) = (&rounds[i - 1], &rounds[i]);
            let feet: Vec<Point3<f64>> = before.feet.iter().map(|p| Point3::from(*p)).collect();
            let com = self.center_of_mass(robot, &Vector3::from(before.body_position), &feet);
            let mut moment = Vector3::zeros();
            let mut comp = Vec::new();
            for f in 0..nf {
                let force = Vector3::from(after.forces[f]);
                moment += (feet[f].coords - com).cross(&force);
                let n = self.regions[before.regions[f]].normal;
                let distance = if after.lifted[f] { (Point3::from(after.feet[f]) - feet[f]).norm().max(1e-3) } else { 0.0 };
                comp.push(distance * n.dot(&force).max(0.0));
            }
            residual = residual.max(moment.norm());
            rounds[i].complementarity = comp;
        }
        TransitionPlan {
            rounds,
            legs: self.start.contacts.iter().map(|c| c.leg).collect(),
            leg_names: self.start.contacts.iter().map(|c| robot.legs[c.leg].name.clone()).collect(),
            start_rotation: self.start.body.rotation,
            region_names: self.regions.iter().map(|r| r.name.clone()).collect(),
            region_data: self.regions.clone(),
            variables: prog.names.len(),
            binaries: prog.binaries(),
            constraints: prog.rows.len() + prog.cones.len(),
            objective: sol.objective,
            solution: sol,
            iterations,
            moment_residual: residual,
            time: 0.0,
        }
    }
}

impl TransitionPlan {
    /// The legs (robot leg indices) lifted in round `i` (1-based).
    pub fn lifted(&self, i: usize) -> Vec<usize> {
        self.rounds[i].lifted.iter().zip(&self.legs).filter(|(l, _)| **l).map(|(_, &leg)| leg).collect()
    }

    /// The contact sequence as the dissertation writes it: legs lifted per round, e.g.
    /// `3-1-2-2` (a round that lifts none is 0).
    pub fn sequence(&self) -> String {
        (1..self.rounds.len()).map(|i| self.lifted(i).len().to_string()).collect::<Vec<_>>().join("-")
    }

    /// Per round, the lifted legs by name, e.g. `LF LR RM | LM | RF RR | LF LR RM`.
    pub fn groups(&self) -> String {
        (1..self.rounds.len()).map(|i| self.rounds[i].lifted.iter().zip(&self.leg_names).filter(|(l, _)| **l).map(|(_, n)| n.as_str()).collect::<Vec<_>>().join(" ")).collect::<Vec<_>>().join(" | ")
    }

    /// The body pose of round `i`.
    pub fn body(&self, i: usize) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(Vector3::from(self.rounds[i].body_position)), self.start_rotation)
    }

    /// Round `i`'s posture, every foot on its region (μ as planned).
    pub fn posture(&self, i: usize, assumed_mu: Option<f64>) -> Posture {
        let r = &self.rounds[i];
        Posture {
            body: self.body(i),
            contacts: r
                .feet
                .iter()
                .zip(&r.regions)
                .zip(&self.legs)
                .map(|((p, &g), &leg)| {
                    let reg = &self.region_data[g];
                    Contact { leg, point: Point3::from(*p), normal: reg.normal, mu: assumed_mu.unwrap_or(reg.mu), adhesion: 0.0, pull_off: 0.0 }
                })
                .collect(),
        }
    }

    /// The lift instant of round `i`: the body of round `i − 1`, the legs that stay down
    /// on their footholds of round `i − 1`.
    pub fn lift_instant(&self, i: usize, assumed_mu: Option<f64>) -> Posture {
        let mut p = self.posture(i - 1, assumed_mu);
        let lifted = self.lifted(i);
        p.contacts.retain(|c| !lifted.contains(&c.leg));
        p
    }

    /// The region name of foot `f` at round `i`.
    pub fn region_name(&self, i: usize, f: usize) -> &str {
        &self.region_names[self.rounds[i].regions[f]]
    }

    /// The force planner (S_μ of `settings`, the limbs' compliance and torque limits) on
    /// every lift instant and every round's posture: the first that has no force plan or
    /// falls short of `s_tau`, as an error naming the round, or the plans.
    pub fn check_forces(&self, robot: &RobotModel, force: &ForceSettings, s_tau: f64, assumed_mu: Option<f64>) -> Result<Vec<ForcePlan>, PlannerError> {
        let mut plans = Vec::new();
        for i in 1..self.rounds.len() {
            for (label, posture) in [(format!("lift {}", self.groups_of(i)), self.lift_instant(i, assumed_mu)), (format!("end of round {i}"), self.posture(i, assumed_mu))] {
                let plan = plan_forces(robot, &posture, force).map_err(|e| PlannerError::Instant { round: i, label: label.clone(), source: Box::new(e) })?;
                if plan.s_tau < s_tau {
                    return Err(PlannerError::Round { round: i, message: format!("instant `{label}`: S_tau {:.2} < {s_tau}", plan.s_tau) });
                }
                plans.push(plan);
            }
        }
        Ok(plans)
    }

    fn groups_of(&self, i: usize) -> String {
        let names: Vec<&str> = self.rounds[i].lifted.iter().zip(&self.leg_names).filter(|(l, _)| **l).map(|(_, n)| n.as_str()).collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(" ")
        }
    }
}
