//! The posture planner of dissertation section 5.1.3: M rounds of body pose and six
//! footholds from a start posture toward a goal, each foot in one convex contact region
//! per round, as a mixed-integer convex program (solved by [`crate::mip`]).
//!
//! ```text
//! minimize   Σᵢ (pᵢ[M] − gᵢ)ᵀ W_g (pᵢ[M] − gᵢ) + Σⱼ (J_COM + J_ROT + J_S)
//! subject to Δp_min ≤ p_B[j] − p_B[j−1] ≤ Δp_max            (body step, per axis)
//!            ΔP_min ≤ pᵢ[j] − pᵢ[j−1] ≤ ΔP_max              (foot step, per axis)
//!            ΔΘ_min ≤ Θ[j] − Θ[j−1] ≤ ΔΘ_max                (rotation step)
//!            ‖pᵢ[j] − p_B[j] − R(Θ[j]) vᵢ‖ ≤ ΔFK            (workspace ball)
//!            H_r,i[j] ⇒ pᵢ[j] ∈ region r (big-M),  Σ_r H_r,i[j] = 1
//! ```
//!
//! with `R(Θ) = I + [Θ]×`, the linearised rotation of eq 5.5 (valid for the small turns of
//! climbing: under 3 % error below 10°), taken about the start's orientation `R₀` (Θ is
//! the turn from it, world axes, so `R(Θ) vᵢ ≈ R₀vᵢ + Θ × R₀vᵢ`: a robot that starts
//! turned, SCALER facing its wall, is linearised where it is), `J_COM = w_B ‖Δp_B‖²`, `J_ROT = w_R ‖ΔΘ‖²`,
//! `J_S = w_S Σᵢ ‖Δpᵢ‖²`. The step bounds are the dissertation's per-axis vectors; the
//! body point is the body frame's origin (SiLVIA's centre of mass is within 1 mm of it
//! in the braced postures) and `vᵢ` the foot's nominal place in the body frame. The goal
//! `gᵢ = goal_body · vᵢ`. Regions are the wall-like faces of
//! [`worlds::World::contact_surfaces`] shrunk by a margin, each foot choosing among the
//! faces turned toward it, and for a robot that starts on the ground the faces turned up
//! too ([`ground_regions`]: the ground, treads, box tops; any foot on any of them), or the grasp faces of holds ([`hold_regions`]), each foot
//! choosing among the holds its workspace ball passes along the climb: a gripper grasps
//! one hold a round, and as one limb moves the others keep theirs.

use crate::contact::{Contact, Posture};
use crate::mip::{self, BranchSettings, MipSolution, Program, Row, Sense};
use crate::reach::ReachBox;
use crate::PlannerError;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use worlds::{ContactSurface, SurfaceKind, World};

/// How far a strategy's padding rows (a region's last edge repeated) are loosened, m:
/// never binding, a foot being within a step of a metre of nothing.
const PAD: f64 = 1.0;

/// A convex contact region: a polygon on a plane `nᵀp = d`, as half-planes `aᵀp ≤ b`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Region {
    pub name: String,
    pub normal: Vector3<f64>,
    pub offset: f64,
    /// Inward edge half-planes `aᵀp ≤ b` (already shrunk by the margin).
    pub edges: Vec<(Vector3<f64>, f64)>,
    pub mu: f64,
    /// Axis-aligned bounds of the shrunk polygon.
    pub min: Point3<f64>,
    pub max: Point3<f64>,
}

impl Region {
    /// `surface` shrunk by `margin` on every edge; `None` if nothing is left.
    pub fn from_surface(surface: &ContactSurface, margin: f64) -> Option<Region> {
        let n = surface.normal;
        let poly = &surface.polygon;
        let mut edges = Vec::new();
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let inward = n.cross(&(b - a)).normalize();
            // inwardᵀ(p − a) ≥ margin  ⇔  −inwardᵀp ≤ −inwardᵀa − margin
            edges.push((-inward, -inward.dot(&a.coords) - margin));
        }
        // Shrunk corners: each corner moves to where its two edges' lines, each moved in by
        // the margin, meet: `x·p = x·q = margin` for the edges' inward normals p, q, so
        // `x = margin (p + q) / (1 + p·q)` (a rectangle's corner moves by the margin
        // along both; a triangle's sharp corner further).
        let mut corners = Vec::new();
        for k in 0..poly.len() {
            let prev = -edges[(k + poly.len() - 1) % poly.len()].0;
            let next = -edges[k].0;
            corners.push(poly[k] + (prev + next) * (margin / (1.0 + prev.dot(&next))));
        }
        let inside = corners.iter().all(|c| edges.iter().all(|(a, b)| a.dot(&c.coords) <= b + 1e-9));
        if !inside {
            return None;
        }
        let mut min = corners[0];
        let mut max = corners[0];
        for c in &corners {
            min = min.inf(c);
            max = max.sup(c);
        }
        Some(Region { name: surface.name.clone(), normal: n, offset: n.dot(&poly[0].coords), edges, mu: surface.mu, min, max })
    }

    /// Whether `p` lies in the region (within `tol` of its plane and edges).
    pub fn contains(&self, p: &Point3<f64>, tol: f64) -> bool {
        (self.normal.dot(&p.coords) - self.offset).abs() <= tol && self.edges.iter().all(|(a, b)| a.dot(&p.coords) <= b + tol)
    }
}

/// The regions feet may stand on: faces of walls and steps that are close to vertical,
/// shrunk by `margin` (m) so that a foot is never planned on an edge.
pub fn wall_regions(world: &World, margin: f64) -> Vec<Region> {
    world
        .contact_surfaces()
        .iter()
        .filter(|s| matches!(s.kind, SurfaceKind::Wall | SurfaceKind::Step) && s.normal.z.abs() < 0.5)
        .filter_map(|s| Region::from_surface(s, margin))
        .collect()
}

/// The regions feet may walk on: faces turned up (normal within 60° of world up: the
/// ground's cells, the treads of stairs and the tops of boxes and steps), shrunk by
/// `margin` (m). Every foot may stand on any of them (section 5.2.4.1: walking).
pub fn ground_regions(world: &World, margin: f64) -> Vec<Region> {
    world
        .contact_surfaces()
        .iter()
        .filter(|s| s.kind != SurfaceKind::Hold && s.normal.z > 0.5)
        .filter_map(|s| Region::from_surface(s, margin))
        .collect()
}

impl Region {
    /// Whether feet walk on it ([`ground_regions`]) rather than brace against it.
    pub fn faces_up(&self) -> bool {
        self.normal.z > 0.5
    }
}

/// The regions grippers may grasp: the holds' grasp faces, shrunk by `margin` (m), or
/// to a point at their middle if they are smaller than that.
pub fn hold_regions(world: &World, margin: f64) -> Vec<Region> {
    world
        .contact_surfaces()
        .iter()
        .filter(|s| s.kind == SurfaceKind::Hold)
        .filter_map(|s| Region::from_surface(s, margin).or_else(|| Region::from_surface(s, 0.0).map(|r| r.shrunk_to_middle(s))))
        .collect()
}

impl Region {
    /// The region shrunk to the middle of its surface's polygon.
    fn shrunk_to_middle(mut self, surface: &ContactSurface) -> Region {
        let mid = Point3::from(surface.polygon.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / surface.polygon.len() as f64);
        self.edges = self.edges.iter().map(|(a, _)| (*a, a.dot(&mid.coords))).collect();
        (self.min, self.max) = (mid, mid);
        self
    }

    /// The middle of its bounds.
    pub fn middle(&self) -> Point3<f64> {
        Point3::from((self.min.coords + self.max.coords) * 0.5)
    }
}

/// Settings of the posture planner: step bounds, workspace, weights.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PostureSettings {
    pub rounds: usize,
    /// Largest body step per round along x, y, z, m (the bound is symmetric).
    pub body_step: [f64; 3],
    /// Largest foot step per round along x, y, z, m.
    pub foot_step: [f64; 3],
    /// Largest change of roll, pitch, yaw per round, rad.
    pub rotation_step: [f64; 3],
    /// Largest roll, pitch, yaw at any round, rad (the linearisation needs them small).
    pub rotation_max: [f64; 3],
    /// Radius ΔFK of each foot's workspace ball about its nominal place, m.
    pub workspace_radius: f64,
    /// Weights: goal W_g, body step W_COM, rotation step W_ROT, foot step W_S.
    pub w_goal: f64,
    /// Weight of the body's own goal, `w_gB (‖p_B[M] − p_goal‖² + ‖Θ[M] − Θ_goal‖²)`
    /// (0, the default, is the dissertation's objective: the feet's goal only, and the
    /// body lags the feet by as much of its workspace as saves body motion; a limb whose
    /// reach is much smaller than its workspace ball, SCALER's squared gripper, needs the
    /// body kept with the feet).
    pub w_goal_body: f64,
    pub w_body: f64,
    pub w_rotation: f64,
    /// Foot step weight per world axis (W_s = diag): y, across the chimney, is 0 by
    /// default, as every swing lifts the foot off its wall anyway.
    pub w_foot: [f64; 3],
    /// Regions shrink by this much on every edge, m.
    pub margin: f64,
    /// Holds' grasp faces shrink by this much, m (they are small: a gripper needs their
    /// middle, not a margin off a wall's edge).
    pub hold_margin: f64,
    /// Relative optimality gap at which branch-and-bound stops.
    pub gap: f64,
    pub max_nodes: usize,
    /// How "foot i is in region r" is written: big-M (the dissertation's) or the convex
    /// hull of the regions (tighter relaxations, far fewer branch-and-bound nodes).
    pub formulation: RegionFormulation,
    /// The limbs' reachable boxes (`[task.posture.reach]`, see [`crate::reach`]).
    pub reach: crate::reach::ReachSettings,
    /// Rounds per program when a climb is planned in segments ([`crate::horizon`]);
    /// `None` (the default): the whole climb in one program.
    pub segment_rounds: Option<usize>,
    /// How the branch-and-bound solves its nodes' relaxations: `"kept"` (the default: a
    /// solver a thread, kept across nodes) or `"rebuilt"` (one set up a node, the
    /// benchmark's baseline).
    pub node_solver: mip::NodeSolver,
    /// Which fractional binary a node branches on: `"nearest-one"` (the default) or
    /// `"pseudo-cost"`.
    pub branching: mip::Branching,
}

/// The disjunctive constraint "foot in one of its regions".
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RegionFormulation {
    /// `H ⇒ Ap ≤ b` as `Ap ≤ b + M(1 − H)`, M from the foot's bounds.
    BigM,
    /// `p = Σ q_r`, `A_r q_r ≤ b_r H_r` (Balas): the relaxation is the regions' convex hull.
    Hull,
    /// Hull, plus each foot's region sequence as a path through a graph of convex sets
    /// (Marcucci, Petersen, von Wrangel, Tedrake, "Motion planning around obstacles with
    /// convex optimization", 2023): per pair of rounds and pair of regions one step apart,
    /// a flow `y`, copies of the two positions scaled by it, and the step cost in
    /// perspective form `‖Δ‖²_W / y ≤ t`, each copy within `y` times the foot's bounds at
    /// its round. The same integer program; a relaxation that cannot mix positions of
    /// sequences the foot could not walk.
    Gcs,
}

impl Default for PostureSettings {
    fn default() -> Self {
        PostureSettings {
            rounds: 6,
            body_step: [0.08, 0.03, 0.12],
            foot_step: [0.12, 0.06, 0.15],
            rotation_step: [0.03, 0.03, 0.06],
            rotation_max: [0.1, 0.1, 0.25],
            workspace_radius: 0.09,
            w_goal: 100.0,
            w_goal_body: 0.0,
            w_body: 1.0,
            w_rotation: 1.0,
            w_foot: [1.0, 0.0, 1.0],
            margin: 0.03,
            hold_margin: 0.01,
            gap: 1e-4,
            max_nodes: 2_000,
            formulation: RegionFormulation::Gcs,
            reach: crate::reach::ReachSettings::default(),
            segment_rounds: None,
            node_solver: mip::NodeSolver::default(),
            branching: mip::Branching::default(),
        }
    }
}

/// What to plan: from a start posture (every foot in contact) toward a goal body pose.
#[derive(Debug, Clone)]
pub struct PostureProblem {
    pub start: Posture,
    pub goal_body: Isometry3<f64>,
    /// Nominal place of each contact foot in the body frame (centre of its workspace
    /// ball), in the order of `start.contacts`.
    pub nominal: Vec<Point3<f64>>,
    pub regions: Vec<Region>,
    /// Which of `regions` are holds' grasp faces (see [`hold_regions`]).
    pub holds: Vec<usize>,
    /// Per region, per contact (in the order of `start.contacts`): what a gripper
    /// grasping there may count on, `[adhesion, pull_off]` N (`Contact::adhesion`,
    /// `Contact::pull_off`); empty: nothing (feet).
    pub grips: Vec<Vec<[f64; 2]>>,
    /// The least adhesion a gripper must be able to count on at a hold (its `grips`
    /// entry, the GP's cautious bound, section 3.4) for the hold to be one of its
    /// candidates, N; 0: every hold (a gripper keeps its start hold regardless).
    pub min_adhesion: f64,
    /// Per contact (in the order of `start.contacts`): the limb's reachable box and the
    /// lift of its swing (see [`crate::reach`]); empty: the workspace balls alone.
    pub reach: Vec<LimbReach>,
}

/// What the planner keeps a limb inside: its contact points, and each lifted by `lift`
/// (world, m: the swing's clearance along the surface's normal), in `bounds` (body frame),
/// whenever it holds them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LimbReach {
    pub bounds: ReachBox,
    pub lift: Vector3<f64>,
    /// The fraction of each round's body motion made before this limb swings (the gait
    /// moves the body a share after each limb: its place in the order over the limbs).
    pub share: f64,
}

/// One planned round: body pose and the foothold of each foot (same order as the start).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlannedRound {
    pub body_position: [f64; 3],
    /// Roll, pitch, yaw `Θ = [α, β, γ]` of the body's turn from the start's orientation
    /// (world axes; the start's own orientation is `PosturePlan::start_rotation`), rad.
    pub rotation: [f64; 3],
    pub feet: Vec<[f64; 3]>,
    /// Index into `PosturePlan::regions` of each foot's region.
    pub regions: Vec<usize>,
}

/// The planned postures and what the solver proved.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PosturePlan {
    /// Round 0 is the start; rounds 1..=M are planned.
    pub rounds: Vec<PlannedRound>,
    pub legs: Vec<usize>,
    /// The start's body orientation, which every round's `rotation` turns from.
    #[serde(skip)]
    pub start_rotation: UnitQuaternion<f64>,
    pub region_names: Vec<String>,
    #[serde(skip)]
    pub region_data: Vec<Region>,
    /// As [`PostureProblem::grips`].
    #[serde(skip)]
    pub grips: Vec<Vec<[f64; 2]>>,
    pub solution: MipSolution,
    /// Size of the program.
    pub variables: usize,
    pub binaries: usize,
    pub constraints: usize,
    /// How many programs made it: 1, or its segments' count ([`crate::horizon`]: then
    /// `solution` is optimal per segment, not over the whole plan).
    pub segments: usize,
}

/// Indices of the program's variables.
pub(crate) struct Layout {
    /// Per round 1..=M (index j − 1): the body point and its turn Θ.
    pub(crate) body: Vec<[usize; 3]>,
    pub(crate) theta: Vec<[usize; 3]>,
    /// Per round 0..=M (round 0 empty: the start), per foot.
    pub(crate) feet: Vec<Vec<[usize; 3]>>,
    /// (round, foot) → [(region, binary variable or None if forced)]
    pub(crate) choice: Vec<Vec<Vec<(usize, Option<usize>)>>>,
    /// A strategy's program only: (round, foot) → where its region rows are
    /// ([`PostureProblem::write_strategy`]).
    pub(crate) region_rows: Vec<Vec<RegionRows>>,
}

/// Where a foot's region rows sit in a strategy's program, and what they may be.
#[derive(Debug, Clone)]
pub(crate) struct RegionRows {
    /// The first of its `width + 1` rows.
    first: usize,
    width: usize,
    /// The regions it can reach that round.
    reachable: Vec<usize>,
}

/// A region's rows in a strategy's program: its edges `aᵀp ≤ b` (the last repeated,
/// loosened by [`PAD`], to `width`), then its plane `nᵀp = d`, an equality (as two
/// opposite inequalities it took the interior-point solver more iterations:
/// measured on the step climb's family, see [`crate::strategies::StrategySolver`]).
/// They are foot `f`'s (variables) at round `j`, foot `i`, region `r`.
fn strategy_region_rows(reg: &Region, width: usize, (j, i, r): (usize, usize, usize), f: [usize; 3]) -> Vec<Row> {
    let mut rows: Vec<(Vector3<f64>, f64, Sense)> = reg.edges.iter().map(|&(a, b)| (a, b, Sense::Le)).collect();
    if let Some(&(a, b)) = reg.edges.last() {
        rows.resize(width, (a, b + PAD, Sense::Le));
    }
    rows.push((reg.normal, reg.offset, Sense::Eq));
    let row = |(e, (a, rhs, sense)): (usize, (Vector3<f64>, f64, Sense))| Row { name: format!("reg{j}_{i}_{r}_{e}"), terms: (0..3).map(|k| (f[k], a[k])).filter(|t| t.1 != 0.0).collect(), sense, rhs, lazy: false };
    rows.into_iter().enumerate().map(row).collect()
}

/// Whether foot `i`'s goal cost is written in perspective form on the last round's
/// regions (the hull and path formulations, when the foot chooses its last region).
fn perspective_goal(s: &PostureSettings, lay: &Layout, i: usize) -> bool {
    s.formulation != RegionFormulation::BigM && s.w_goal > 0.0 && lay.choice[s.rounds][i].iter().all(|c| c.1.is_some())
}

/// A foot's goal cost in one region of its last round, in perspective form:
/// `w ‖Σ q − h g‖² ≤ t h` (a rotated cone), `t` added to the objective; `copies` the
/// foot's position variables (summed) in that region, `h` the region's binary.
fn goal_cone(p: &mut Program, name: &str, copies: &[[usize; 3]], h: usize, g: &Point3<f64>, w_goal: f64) {
    let w = w_goal.sqrt();
    let t = p.var(format!("{name}_t"), 0.0, f64::INFINITY);
    let components = (0..3)
        .map(|k| {
            let mut terms: Vec<(usize, f64)> = copies.iter().map(|c| (c[k], w)).collect();
            terms.push((h, -w * g[k]));
            (terms, 0.0)
        })
        .collect();
    p.rotated_cone(name.to_string(), t, h, components);
    p.linear[t] += 1.0;
}

/// The body pose of a planned round turned from `start` (the exact rotation of its roll,
/// pitch, yaw).
pub fn body_pose(round: &PlannedRound, start: &UnitQuaternion<f64>) -> Isometry3<f64> {
    let [r, p, y] = round.rotation;
    Isometry3::from_parts(Translation3::from(Vector3::from(round.body_position)), UnitQuaternion::from_euler_angles(r, p, y) * start)
}

impl PostureProblem {
    /// The candidate regions of each foot: faces turned toward it (normal against the
    /// foot's horizontal offset from the body), any face turned up; holds turned toward the body whose
    /// middle the foot's workspace ball passes near (within its radius and `slack`) as
    /// the body goes straight from the start to the goal, offering at least
    /// `min_adhesion` ([`PostureProblem::weak`]) unless the foot starts on it.
    fn candidates(&self, s: &PostureSettings, min_adhesion: f64) -> Vec<Vec<usize>> {
        let slack = 0.05;
        let body0 = self.start.body.translation.vector;
        self.nominal
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let out = (self.start.body.rotation * Vector3::new(v.x, v.y, 0.0)).normalize();
                let (a, b) = (self.start.body * v, self.goal_body * v);
                (0..self.regions.len())
                    .filter(|&r| {
                        let reg = &self.regions[r];
                        if !self.holds.contains(&r) {
                            return reg.faces_up() || reg.normal.dot(&out) < -0.5;
                        }
                        let m = reg.middle();
                        let facing = reg.normal.dot(&(body0 - m.coords)) > 0.0;
                        let along = (b - a).dot(&(m - a)) / (b - a).norm_squared().max(1e-12);
                        let near = m - (a + (b - a) * along.clamp(0.0, 1.0));
                        let start_here = reg.contains(&self.start.contacts[i].point, 2e-3 + s.margin.max(s.hold_margin));
                        facing && (start_here || (near.norm() <= s.workspace_radius + slack && !self.offers_less(r, i, min_adhesion)))
                    })
                    .collect()
            })
            .collect()
    }

    /// Whether hold region `r` offers contact `i`'s gripper less than `min_adhesion`.
    pub fn weak(&self, r: usize, i: usize) -> bool {
        self.offers_less(r, i, self.min_adhesion)
    }

    fn offers_less(&self, r: usize, i: usize, adhesion: f64) -> bool {
        self.grips.get(r).and_then(|g| g.get(i)).is_some_and(|g| g[0] < adhesion)
    }

    /// The holds some gripper may not take for want of adhesion: (contact, region) pairs
    /// whose hold its workspace ball passes near, for reports.
    pub fn weak_holds(&self, s: &PostureSettings) -> Vec<(usize, usize)> {
        self.candidates(s, 0.0).iter().enumerate().flat_map(|(i, rs)| rs.iter().filter(move |&&r| self.weak(r, i)).map(move |&r| (i, r))).collect()
    }

    /// Builds the mixed-integer program.
    pub(crate) fn build(&self, s: &PostureSettings) -> Result<(Program, Layout), PlannerError> {
        self.build_for(s, None)
    }

    /// Builds the program, with every region choice fixed to `strategy`'s if given: then
    /// each foot's region rows sit on the foot itself and its step cost on its step, as
    /// for a foot with one region to choose, whatever `s.formulation` (with every choice
    /// made, the formulations are one program, and the paths' copies, flows and cones
    /// would only repeat the foot: the obstacle climb's 2,244 variables become 192). An
    /// error when the strategy does not fit (another number of rounds or feet, a region
    /// the foot cannot reach at that round).
    fn build_for(&self, s: &PostureSettings, strategy: Option<&Strategy>) -> Result<(Program, Layout), PlannerError> {
        let m = s.rounds;
        let nf = self.start.contacts.len();
        let mut p = Program::default();
        let inf = f64::INFINITY;
        let body0 = self.start.body.translation.vector;
        let theta0 = [0.0; 3];
        let candidates = self.candidates(s, self.min_adhesion);
        if let Some(st) = strategy {
            self.check_shape(s, st)?;
        }
        // The paths' edges, flows and copies: only while regions are chosen.
        let paths = s.formulation == RegionFormulation::Gcs && strategy.is_none();
        for (i, c) in candidates.iter().enumerate() {
            if c.is_empty() {
                return Err(PlannerError::NoRegion { leg: self.start.contacts[i].leg });
            }
            let p0 = self.start.contacts[i].point;
            if !c.iter().any(|&r| self.regions[r].contains(&p0, 2e-3 + s.margin.max(s.hold_margin))) {
                return Err(PlannerError::StartOutside { leg: self.start.contacts[i].leg, point: p0.into() });
            }
        }
        let mut lay = Layout { body: vec![], theta: vec![], feet: vec![vec![]; m + 1], choice: vec![vec![]; m + 1], region_rows: vec![vec![]; m + 1] };
        for j in 1..=m {
            lay.body.push([0, 1, 2].map(|k| p.var(format!("body{j}_{k}"), -inf, inf)));
            lay.theta.push([0, 1, 2].map(|k| p.var(format!("theta{j}_{k}"), -s.rotation_max[k], s.rotation_max[k])));
            for i in 0..nf {
                let p0 = self.start.contacts[i].point;
                // Bounds: reachable by the step bounds, and inside the union of its regions.
                let (mut lo, mut hi) = (Point3::from([inf; 3]), Point3::from([-inf; 3]));
                for &r in &candidates[i] {
                    lo = lo.inf(&self.regions[r].min);
                    hi = hi.sup(&self.regions[r].max);
                }
                let reach = Vector3::from(s.foot_step) * j as f64;
                let lo = lo.sup(&(p0 - reach));
                let hi = hi.inf(&(p0 + reach));
                let v = [0, 1, 2].map(|k| p.var(format!("foot{j}_{i}_{k}"), lo[k].min(hi[k]), hi[k].max(lo[k])));
                lay.feet[j].push(v);
            }
        }
        let b = |j: usize| if j == 0 { None } else { Some(lay.body[j - 1]) };
        let th = |j: usize| if j == 0 { None } else { Some(lay.theta[j - 1]) };
        let ft = |j: usize, i: usize| if j == 0 { None } else { Some(lay.feet[j][i]) };
        // Step bounds and step costs (the bounds lazy rows: a strategy's optimum meets none
        // of them on the step climb's family, see `mip::Resolver`).
        let step = |p: &mut Program, name: &str, cur: [usize; 3], prev: Option<[usize; 3]>, prev0: [f64; 3], bound: [f64; 3], w: [f64; 3]| {
            for k in 0..3 {
                let (terms, c) = match prev {
                    Some(pv) => (vec![(cur[k], 1.0), (pv[k], -1.0)], 0.0),
                    None => (vec![(cur[k], 1.0)], -prev0[k]),
                };
                p.lazy_row(format!("{name}_max{k}"), terms.clone(), Sense::Le, bound[k] - c);
                p.lazy_row(format!("{name}_min{k}"), terms.clone(), Sense::Ge, -bound[k] - c);
                if w[k] > 0.0 {
                    p.add_square(&terms, c, w[k]);
                }
            }
        };
        for j in 1..=m {
            step(&mut p, &format!("body{j}"), b(j).unwrap(), b(j - 1), body0.into(), s.body_step, [s.w_body; 3]);
            step(&mut p, &format!("rot{j}"), th(j).unwrap(), th(j - 1), theta0, s.rotation_step, [s.w_rotation; 3]);
            for i in 0..nf {
                let p0: [f64; 3] = self.start.contacts[i].point.into();
                // (With paths, the foot step cost is on the path edges instead.)
                let w = if paths { [0.0; 3] } else { s.w_foot };
                step(&mut p, &format!("foot{j}_{i}"), ft(j, i).unwrap(), ft(j - 1, i), p0, s.foot_step, w);
            }
        }
        // Workspace balls: u = pᵢ − p_B − R₀vᵢ + [R₀vᵢ]×Θ, ‖u‖ ≤ ΔFK.
        for j in 1..=m {
            let (bj, tj) = (b(j).unwrap(), th(j).unwrap());
            for i in 0..nf {
                let v = self.start.body.rotation * self.nominal[i].coords;
                let vx = crate::compliance::cross_matrix(&v);
                let f = ft(j, i).unwrap();
                let components = (0..3)
                    .map(|k| {
                        let mut terms = vec![(f[k], 1.0), (bj[k], -1.0)];
                        terms.extend((0..3).map(|l| (tj[l], vx[(k, l)])));
                        (terms, -v[k])
                    })
                    .collect();
                p.cone(format!("ws{j}_{i}"), components, s.workspace_radius);
            }
        }
        // Reachable boxes: v + R₀ᵀu ∈ [lo, hi] for u = pᵢ[j_f] + λ·lift − p_B(σ) − R₀vᵢ +
        // [R₀vᵢ]×Θ(σ), the body point of the foot (λ = 0) and of its swing's lifted point
        // (λ = 1), p_B(σ) and Θ(σ) the body a fraction σ of the way from round j − 1 to j.
        // The gait moves the body a share per limb (section 5.1.4): limb i swings at σ =
        // `share`; its old foothold is held from σ = 0 (the round before's stance) to
        // there, its new one from there to σ = 1, and the body between two ends is their
        // convex combination, inside too. Lazy rows: few hold with equality at a
        // strategy's optimum (`mip::Resolver`).
        for (i, limb) in self.reach.iter().enumerate() {
            let v = self.start.body.rotation * self.nominal[i].coords;
            let vx = crate::compliance::cross_matrix(&v);
            let r0 = self.start.body.rotation.to_rotation_matrix().into_inner();
            let p0 = self.start.contacts[i].point.coords;
            let sigma = limb.share;
            for j in 1..=m {
                for (case, (jf, lift, at)) in [(j - 1, 0.0, sigma), (j - 1, 1.0, sigma), (j, 1.0, sigma), (j, 0.0, sigma), (j, 0.0, 1.0)].into_iter().enumerate() {
                    // u_l as terms and a constant, per world axis l.
                    let u: Vec<(Vec<(usize, f64)>, f64)> = (0..3)
                        .map(|l| {
                            let mut terms = Vec::new();
                            let mut c = lift * limb.lift[l] - v[l];
                            match ft(jf, i) {
                                Some(f) => terms.push((f[l], 1.0)),
                                None => c += p0[l],
                            }
                            for (jb, w) in [(j - 1, 1.0 - at), (j, at)] {
                                if w == 0.0 {
                                    continue;
                                }
                                match (b(jb), th(jb)) {
                                    (Some(bb), Some(tt)) => {
                                        terms.push((bb[l], -w));
                                        terms.extend((0..3).map(|q| (tt[q], w * vx[(l, q)])));
                                    }
                                    _ => c -= w * body0[l],
                                }
                            }
                            (terms, c)
                        })
                        .collect();
                    for k in 0..3 {
                        let mut sum = std::collections::BTreeMap::<usize, f64>::new();
                        let mut c = 0.0;
                        for l in 0..3 {
                            for &(x, a) in &u[l].0 {
                                *sum.entry(x).or_default() += a * r0[(l, k)];
                            }
                            c += u[l].1 * r0[(l, k)];
                        }
                        let terms: Vec<(usize, f64)> = sum.into_iter().filter(|t| t.1.abs() > 1e-12).collect();
                        if terms.is_empty() {
                            continue; // the start's own foothold and body: not the planner's
                        }
                        let name = format!("reach{j}_{i}_c{case}_{k}"); // (case: which of the five)
                        let nk = self.nominal[i][k];
                        p.lazy_row(format!("{name}_hi"), terms.clone(), Sense::Le, limb.bounds.hi[k] - nk - c);
                        p.lazy_row(format!("{name}_lo"), terms, Sense::Ge, limb.bounds.lo[k] - nk - c);
                    }
                }
            }
        }
        // Regions (big-M over the foot's variable bounds).
        for j in 1..=m {
            for i in 0..nf {
                let f = ft(j, i).unwrap();
                let (lo, hi) = ([0, 1, 2].map(|k| p.lower[f[k]]), [0, 1, 2].map(|k| p.upper[f[k]]));
                let big_m = |a: &Vector3<f64>, b: f64| (0..3).map(|k| (a[k] * lo[k]).max(a[k] * hi[k])).sum::<f64>() - b;
                // Regions this foot can reach this round at all.
                let reachable: Vec<usize> = candidates[i]
                    .iter()
                    .copied()
                    .filter(|&r| (0..3).all(|k| self.regions[r].min[k] <= hi[k] + 1e-9 && self.regions[r].max[k] >= lo[k] - 1e-9))
                    .collect();
                if reachable.is_empty() {
                    return Err(PlannerError::NoRegion { leg: self.start.contacts[i].leg });
                }
                // With a strategy, each foot's region rows are as many as the most any of
                // its reachable regions needs (the last edge repeated, loosened by a
                // metre), so that every strategy's program has one structure and one
                // solver serves them all ([`crate::strategies::StrategySolver`]).
                let width = reachable.iter().map(|&r| self.regions[r].edges.len()).max().unwrap_or(0);
                let reachable = match strategy {
                    None => reachable,
                    Some(st) => {
                        let r = self.strategy_region(st, j, i, &reachable)?;
                        lay.region_rows[j].push(RegionRows { first: p.rows.len(), width, reachable });
                        vec![r]
                    }
                };
                let forced = reachable.len() == 1;
                let mut group = Vec::new();
                let hull = s.formulation == RegionFormulation::Hull && !forced;
                // Paths: the region rows sit on the path edges' copies (see `paths`).
                let on_paths = paths && !forced;
                // Hull: p = Σ_r q_r, each q_r in its region scaled by H_r.
                let mut parts = Vec::new();
                if hull {
                    for &r in &reachable {
                        let q = [0, 1, 2].map(|k| p.var(format!("q{j}_{i}_{r}_{k}"), lo[k].min(0.0), hi[k].max(0.0)));
                        parts.push(q);
                    }
                    for k in 0..3 {
                        let mut terms = vec![(f[k], 1.0)];
                        terms.extend(parts.iter().map(|q| (q[k], -1.0)));
                        p.row(format!("hull{j}_{i}_{k}"), terms, Sense::Eq, 0.0);
                    }
                }
                for (ri, &r) in reachable.iter().enumerate() {
                    let reg = &self.regions[r];
                    let h = (!forced).then(|| p.binary_var(format!("H{j}_{i}_{}", reg.name)));
                    if on_paths {
                        group.push((r, h));
                        continue;
                    }
                    if strategy.is_some() {
                        p.rows.extend(strategy_region_rows(reg, width, (j, i, r), f));
                        group.push((r, h));
                        continue;
                    }
                    let mut rows = reg.edges.clone();
                    rows.push((reg.normal, reg.offset));
                    rows.push((-reg.normal, -reg.offset));
                    for (e, (a, bb)) in rows.into_iter().enumerate() {
                        let name = format!("reg{j}_{i}_{r}_{e}");
                        match h {
                            Some(h) if hull => {
                                // aᵀq_r ≤ b H_r
                                let mut terms: Vec<(usize, f64)> = (0..3).map(|k| (parts[ri][k], a[k])).collect();
                                terms.push((h, -bb));
                                p.row(name, terms, Sense::Le, 0.0);
                            }
                            Some(h) => {
                                // aᵀp ≤ b + M(1 − H), M over the foot's bounds
                                let mm = big_m(&a, bb);
                                if mm > 0.0 {
                                    let mut terms: Vec<(usize, f64)> = (0..3).map(|k| (f[k], a[k])).collect();
                                    terms.push((h, mm));
                                    p.row(name, terms, Sense::Le, bb + mm);
                                }
                            }
                            None => p.row(name, (0..3).map(|k| (f[k], a[k])).collect(), Sense::Le, bb),
                        }
                    }
                    if let (Some(h), true) = (h, hull) {
                        // q_r within the foot's bounds scaled by H_r.
                        for k in 0..3 {
                            p.row(format!("qb{j}_{i}_{r}_{k}"), vec![(parts[ri][k], 1.0), (h, -hi[k])], Sense::Le, 0.0);
                            p.row(format!("qa{j}_{i}_{r}_{k}"), vec![(parts[ri][k], 1.0), (h, -lo[k])], Sense::Ge, 0.0);
                        }
                    }
                    group.push((r, h));
                }
                if hull && j == m && s.w_goal > 0.0 {
                    // The feet's goal cost in perspective form on the parts (see `paths`).
                    let g = self.goal_body * self.nominal[i];
                    for (q, &(_, h)) in parts.iter().zip(&group) {
                        let h = h.expect("a hull's regions are choices");
                        goal_cone(&mut p, &format!("goal{i}_{}", q[0]), std::slice::from_ref(q), h, &g, s.w_goal);
                    }
                }
                let hs: Vec<usize> = group.iter().filter_map(|g| g.1).collect();
                if !hs.is_empty() {
                    p.row(format!("one{j}_{i}"), hs.iter().map(|&h| (h, 1.0)).collect(), Sense::Eq, 1.0);
                    p.one_hot.push(hs);
                }
                lay.choice[j].push(group);
            }
        }
        if paths {
            self.paths(&mut p, s, &lay, &candidates);
        }
        // Goal: the body of the last round at the goal (if weighted) ...
        if s.w_goal_body > 0.0 {
            let (bm, tm) = (b(m).unwrap(), th(m).unwrap());
            let (r, pi, y) = (self.goal_body.rotation * self.start.body.rotation.inverse()).euler_angles();
            for k in 0..3 {
                p.add_square(&[(bm[k], 1.0)], -self.goal_body.translation.vector[k], s.w_goal_body);
                p.add_square(&[(tm[k], 1.0)], -[r, pi, y][k], s.w_goal_body);
            }
        }
        // ... and its feet at the goal body pose's nominal places.
        for i in 0..nf {
            if perspective_goal(s, &lay, i) {
                continue; // on the path edges' copies (see `paths`)
            }
            let g = self.goal_body * self.nominal[i];
            let f = ft(m, i).unwrap();
            for k in 0..3 {
                p.add_square(&[(f[k], 1.0)], -g[k], s.w_goal);
            }
        }
        if strategy.is_some() {
            // Each foot's bounds are implied once its region is chosen (its region's rows
            // keep it inside the region, its step rows within j steps of the start): rows
            // the solver need not carry.
            for v in lay.feet.iter().flatten().flatten() {
                (p.lower[*v], p.upper[*v]) = (f64::NEG_INFINITY, f64::INFINITY);
            }
        }
        Ok((p, lay))
    }

    /// The path formulation's edges (see [`RegionFormulation::Gcs`]).
    fn paths(&self, p: &mut Program, s: &PostureSettings, lay: &Layout, candidates: &[Vec<usize>]) {
        /// Where one side of an edge is: the start point, a hull part with its binary, or
        /// the foot itself (one region only).
        #[derive(Clone, Copy)]
        enum Side {
            Start,
            Choice(usize),
            Forced,
        }
        let in_region = |p: &mut Program, name: &str, v: [usize; 3], y: usize, reg: &Region| {
            for (e, (a, b)) in reg.edges.iter().enumerate() {
                let mut terms: Vec<(usize, f64)> = (0..3).map(|k| (v[k], a[k])).collect();
                terms.push((y, -b));
                p.row(format!("{name}_e{e}"), terms, Sense::Le, 0.0);
            }
            let mut terms: Vec<(usize, f64)> = (0..3).map(|k| (v[k], reg.normal[k])).collect();
            terms.push((y, -reg.offset));
            p.row(format!("{name}_n"), terms, Sense::Eq, 0.0);
        };
        // A copy `v` of the foot `f` (its share `y` of the flow) within `y` times the
        // foot's bounds (the step bounds from the start, the regions' extent), where they
        // are tighter than `reg`'s own extent: valid (for y = 1 the copy is the foot)
        // and, relaxed, a foot split between paths can no longer put one path's share
        // beyond where the foot itself can be at that round, its mixture still inside
        // (on the obstacle climb the root's gap falls from 9.4 % to 3.9 % and the proof
        // from 156 nodes to 97).
        let in_bounds = |p: &mut Program, name: &str, v: [usize; 3], y: usize, reg: &Region, f: [usize; 3]| {
            for k in 0..3 {
                let (lo, hi) = (p.lower[f[k]], p.upper[f[k]]);
                if hi < reg.max[k] - 1e-9 {
                    p.row(format!("{name}_hi{k}"), vec![(v[k], 1.0), (y, -hi)], Sense::Le, 0.0);
                }
                if lo > reg.min[k] + 1e-9 {
                    p.row(format!("{name}_lo{k}"), vec![(v[k], 1.0), (y, -lo)], Sense::Ge, 0.0);
                }
            }
        };
        let m = s.rounds;
        for i in 0..self.start.contacts.len() {
            let p0 = self.start.contacts[i].point;
            let r0 = candidates[i].iter().copied().find(|&r| self.regions[r].contains(&p0, 2e-3 + s.margin.max(s.hold_margin))).expect("checked in build");
            let side = |j: usize| -> Vec<(usize, Side)> {
                if j == 0 {
                    return vec![(r0, Side::Start)];
                }
                lay.choice[j][i].iter().map(|&(r, h)| (r, h.map_or(Side::Forced, Side::Choice))).collect()
            };
            // Per region of the current round: the copies of the edges that arrive there.
            let mut arriving: Vec<Vec<[usize; 3]>> = Vec::new();
            for j in 0..m {
                let (from, to) = (side(j), side(j + 1));
                let near = |a: usize, b: usize| {
                    let (ra, rb) = (&self.regions[a], &self.regions[b]);
                    (0..3).all(|k| (rb.min[k] - ra.max[k]).max(ra.min[k] - rb.max[k]) <= s.foot_step[k] + 1e-9)
                };
                // Edges: (from index, to index, y, a, b).
                let mut edges = Vec::new();
                for (fa, &(ra, sa)) in from.iter().enumerate() {
                    for (tb, &(rb, _)) in to.iter().enumerate() {
                        if !near(ra, rb) {
                            continue;
                        }
                        let name = format!("path{j}_{i}_{ra}_{rb}");
                        let y = p.var(format!("{name}_y"), 0.0, 1.0);
                        let a = [0, 1, 2].map(|k| p.var(format!("{name}_a{k}"), -f64::INFINITY, f64::INFINITY));
                        let b = [0, 1, 2].map(|k| p.var(format!("{name}_b{k}"), -f64::INFINITY, f64::INFINITY));
                        let t = p.var(format!("{name}_t"), 0.0, f64::INFINITY);
                        match sa {
                            Side::Start => {
                                for k in 0..3 {
                                    p.row(format!("{name}_a{k}"), vec![(a[k], 1.0), (y, -p0[k])], Sense::Eq, 0.0);
                                }
                            }
                            _ => {
                                in_region(p, &format!("{name}_a"), a, y, &self.regions[ra]);
                                in_bounds(p, &format!("{name}_a"), a, y, &self.regions[ra], lay.feet[j][i]);
                            }
                        }
                        in_region(p, &format!("{name}_b"), b, y, &self.regions[rb]);
                        in_bounds(p, &format!("{name}_b"), b, y, &self.regions[rb], lay.feet[j + 1][i]);
                        let mut components = Vec::new();
                        for k in 0..3 {
                            p.row(format!("{name}_max{k}"), vec![(b[k], 1.0), (a[k], -1.0), (y, -s.foot_step[k])], Sense::Le, 0.0);
                            p.row(format!("{name}_min{k}"), vec![(b[k], 1.0), (a[k], -1.0), (y, s.foot_step[k])], Sense::Ge, 0.0);
                            if s.w_foot[k] > 0.0 {
                                let w = s.w_foot[k].sqrt();
                                components.push((vec![(b[k], w), (a[k], -w)], 0.0));
                            }
                        }
                        p.rotated_cone(format!("{name}_cost"), t, y, components);
                        p.linear[t] += 1.0;
                        edges.push((fa, tb, y, a, b));
                    }
                }
                // Flow conservation per region (Σ y = H, or 1), and the foot at each end
                // is the sum of its edges' copies.
                for (end, list) in [(0, &from), (1, &to)] {
                    for (idx, &(_, sd)) in list.iter().enumerate() {
                        let mut flow: Vec<(usize, f64)> = edges.iter().filter(|e| if end == 0 { e.0 == idx } else { e.1 == idx }).map(|e| (e.2, 1.0)).collect();
                        let name = format!("flow{j}_{i}_{end}_{idx}");
                        match sd {
                            Side::Choice(h) => {
                                flow.push((h, -1.0));
                                p.row(name, flow, Sense::Eq, 0.0);
                            }
                            Side::Start | Side::Forced => p.row(name, flow, Sense::Eq, 1.0),
                        }
                    }
                    let round = j + end;
                    for k in 0..3 {
                        let mut terms: Vec<(usize, f64)> = edges.iter().map(|e| (if end == 0 { e.3[k] } else { e.4[k] }, 1.0)).collect();
                        if round == 0 {
                            p.row(format!("at{round}_{i}_{end}_{k}"), terms, Sense::Eq, p0[k]);
                        } else {
                            terms.push((lay.feet[round][i][k], -1.0));
                            p.row(format!("at{round}_{i}_{end}_{k}"), terms, Sense::Eq, 0.0);
                        }
                    }
                }
                // Each region's copies agree across a round: what arrives in region r at
                // round j is what leaves it (the graph-of-convex-sets vertex).
                if j > 0 {
                    for (idx, _) in from.iter().enumerate() {
                        for k in 0..3 {
                            let mut terms: Vec<(usize, f64)> = edges.iter().filter(|e| e.0 == idx).map(|e| (e.3[k], 1.0)).collect();
                            terms.extend(arriving[idx].iter().map(|b| (b[k], -1.0)));
                            p.row(format!("vertex{j}_{i}_{idx}_{k}"), terms, Sense::Eq, 0.0);
                        }
                    }
                }
                arriving = (0..to.len()).map(|idx| edges.iter().filter(|e| e.1 == idx).map(|e| e.4).collect()).collect();
            }
            // The feet's goal cost in perspective form, region by region of the last
            // round: `w ‖q_r − H_r g‖² ≤ t_r H_r`, q_r the copies arriving in region r (the
            // foot is Σ_r q_r). For integral H the same cost; relaxed, a foot split
            // between regions pays each part's distance, not its mixture's (Jensen).
            if perspective_goal(s, lay, i) {
                let g = self.goal_body * self.nominal[i];
                for (idx, &(_, sd)) in side(m).iter().enumerate() {
                    let Side::Choice(h) = sd else { unreachable!("perspective_goal: every region a choice") };
                    goal_cone(p, &format!("goal{i}_{idx}"), &arriving[idx], h, &g, s.w_goal);
                }
            }
        }
    }

    /// The program of this problem (for export and inspection).
    pub fn program(&self, settings: &PostureSettings) -> Result<Program, PlannerError> {
        Ok(self.build(settings)?.0)
    }

    /// Plans the rounds.
    pub fn solve(&self, settings: &PostureSettings) -> Result<PosturePlan, PlannerError> {
        let (prog, lay) = self.build(settings)?;
        let branch = BranchSettings { gap: settings.gap, max_nodes: settings.max_nodes, node_solver: settings.node_solver, branching: settings.branching, ..BranchSettings::default() };
        let sol = mip::solve(&prog, &branch).map_err(|e| PlannerError::PosturePlan(Box::new(e)))?;
        Ok(self.plan_of(settings, &prog, &lay, sol))
    }

    /// `strategy`'s own program ([`PostureProblem::build_for`]) and its layout.
    pub(crate) fn strategy_program(&self, settings: &PostureSettings, strategy: &Strategy) -> Result<(Program, Layout), PlannerError> {
        self.build_for(settings, Some(strategy))
    }

    /// The convex program of `strategy` (every region choice fixed), as
    /// [`PostureProblem::solve_strategy`] solves it: for export ([`crate::mip::to_mps`])
    /// or inspection.
    pub fn strategy_model(&self, settings: &PostureSettings, strategy: &Strategy) -> Result<Program, PlannerError> {
        self.build_for(settings, Some(strategy)).map(|(p, _)| p)
    }

    /// The plan of an integer strategy (each foot's region at each round, by name: see
    /// [`PosturePlan::strategy`]): the convex program left when every region choice is
    /// fixed (chapter 7's "convex formulation", section 7.2.2.2). `Ok(None)` when it has
    /// no solution here; an error when the strategy does not fit this problem (a region
    /// this foot cannot choose at that round, another number of rounds or feet). Its
    /// `solution.bound` is `bound` if given (the relaxation's, see
    /// [`PostureProblem::relaxation`]), else the plan's own objective. The program is the
    /// strategy's own ([`PostureProblem::build_for`]), not the search's with its binaries
    /// fixed: the same optimum, a tenth of the variables.
    pub fn solve_strategy(&self, settings: &PostureSettings, strategy: &Strategy, bound: Option<f64>) -> Result<Option<PosturePlan>, PlannerError> {
        let (prog, lay) = self.build_for(settings, Some(strategy))?;
        let branch = BranchSettings { gap: settings.gap, max_nodes: 1, ..BranchSettings::default() };
        match mip::solve(&prog, &branch) {
            Ok(mut sol) => {
                if let Some(b) = bound {
                    sol.against_bound(b, settings.gap);
                }
                Ok(Some(self.plan_of(settings, &prog, &lay, sol)))
            }
            Err(PlannerError::ProgramInfeasible) => Ok(None),
            Err(e) => Err(PlannerError::PosturePlan(Box::new(e))),
        }
    }

    /// That `strategy` has the problem's rounds and feet.
    fn check_shape(&self, settings: &PostureSettings, strategy: &Strategy) -> Result<(), PlannerError> {
        let nf = self.start.contacts.len();
        if strategy.regions.len() != settings.rounds || strategy.regions.iter().any(|r| r.len() != nf) {
            return Err(PlannerError::Strategy(format!("{} rounds of {} feet, the problem has {} of {nf}", strategy.regions.len(), strategy.regions.first().map_or(0, |r| r.len()), settings.rounds)));
        }
        Ok(())
    }

    /// The region `strategy` gives foot `i` at round `j`, one of those it can reach then.
    fn strategy_region(&self, strategy: &Strategy, j: usize, i: usize, reachable: &[usize]) -> Result<usize, PlannerError> {
        let name = &strategy.regions[j - 1][i];
        reachable.iter().copied().find(|&r| &self.regions[r].name == name).ok_or_else(|| PlannerError::Strategy(format!("round {j}, foot {i}: region `{name}` is not one it can reach")))
    }

    /// Rewrites a strategy's program (`prog`, `lay`: [`PostureProblem::strategy_program`]'s)
    /// into `strategy`'s: only the feet's region rows differ between two strategies, so
    /// this gives the program `strategy_program` builds for `strategy`, row for row
    /// (tested), without building the rest again (the reachable boxes, the step rows:
    /// most of a strategy's rows).
    pub(crate) fn write_strategy(&self, prog: &mut Program, lay: &mut Layout, settings: &PostureSettings, strategy: &Strategy) -> Result<(), PlannerError> {
        let nf = self.start.contacts.len();
        self.check_shape(settings, strategy)?;
        // Every region first, so that a strategy that does not fit leaves `prog` as it was.
        let mut chosen = vec![Vec::with_capacity(nf); settings.rounds + 1];
        for j in 1..=settings.rounds {
            for i in 0..nf {
                chosen[j].push(self.strategy_region(strategy, j, i, &lay.region_rows[j][i].reachable)?);
            }
        }
        for j in 1..=settings.rounds {
            for i in 0..nf {
                let (r, at) = (chosen[j][i], &lay.region_rows[j][i]);
                for (e, row) in strategy_region_rows(&self.regions[r], at.width, (j, i, r), lay.feet[j][i]).into_iter().enumerate() {
                    prog.rows[at.first + e] = row;
                }
                lay.choice[j][i] = vec![(r, None)];
            }
        }
        Ok(())
    }

    /// Fixes every region choice of `prog` (built by [`PostureProblem::build`]) to `strategy`.
    pub(crate) fn fix_strategy(&self, prog: &mut Program, lay: &Layout, settings: &PostureSettings, strategy: &Strategy) -> Result<(), PlannerError> {
        let nf = self.start.contacts.len();
        self.check_shape(settings, strategy)?;
        for j in 1..=settings.rounds {
            for i in 0..nf {
                let name = &strategy.regions[j - 1][i];
                let group = &lay.choice[j][i];
                let Some(&(_, h)) = group.iter().find(|(r, _)| &self.regions[*r].name == name) else {
                    return Err(PlannerError::Strategy(format!("round {j}, foot {i}: region `{name}` is not one it can reach")));
                };
                for &(_, other) in group {
                    if let Some(v) = other {
                        let x = if other == h { 1.0 } else { 0.0 };
                        (prog.lower[v], prog.upper[v]) = (x, x);
                    }
                }
            }
        }
        Ok(())
    }

    /// The region of each start contact (the first holding it).
    pub(crate) fn start_regions(&self, settings: &PostureSettings) -> Vec<usize> {
        self.start.contacts.iter().map(|c| (0..self.regions.len()).find(|&r| self.regions[r].contains(&c.point, 2e-3 + settings.margin.max(settings.hold_margin))).unwrap_or(0)).collect()
    }

    /// The continuous relaxation's value, a lower bound on every plan of this problem,
    /// and its rounding: each foot's region at each round the one of largest weight.
    pub fn relaxation(&self, settings: &PostureSettings) -> Result<(f64, Strategy), PlannerError> {
        let (prog, lay) = self.build(settings)?;
        let (value, x) = mip::relaxation(&prog).map_err(|e| PlannerError::PosturePlan(Box::new(e)))?;
        let regions = (1..=settings.rounds)
            .map(|j| {
                lay.choice[j]
                    .iter()
                    .map(|group| {
                        let &(r, _) = group.iter().max_by(|a, b| a.1.map_or(1.0, |h| x[h]).total_cmp(&b.1.map_or(1.0, |h| x[h]))).expect("a foot has a region");
                        self.regions[r].name.clone()
                    })
                    .collect()
            })
            .collect();
        Ok((value, Strategy { regions }))
    }

    pub(crate) fn plan_of(&self, settings: &PostureSettings, prog: &Program, lay: &Layout, sol: MipSolution) -> PosturePlan {
        let x = &sol.x;
        let nf = self.start.contacts.len();
        let mut rounds = vec![PlannedRound {
            body_position: self.start.body.translation.vector.into(),
            rotation: [0.0; 3],
            feet: self.start.contacts.iter().map(|c| c.point.into()).collect(),
            regions: self.start_regions(settings),
        }];
        for j in 1..=settings.rounds {
            let mut feet = Vec::new();
            let mut regions = Vec::new();
            for i in 0..nf {
                let group = &lay.choice[j][i];
                let (r, _) = *group.iter().max_by(|a, b| a.1.map_or(1.0, |h| x[h]).total_cmp(&b.1.map_or(1.0, |h| x[h]))).expect("a foot has a region");
                let reg = &self.regions[r];
                // On the region's plane exactly (the solver is within its tolerance).
                let f = Vector3::from(lay.feet[j][i].map(|v| x[v]));
                let on = f - reg.normal * (reg.normal.dot(&f) - reg.offset);
                feet.push(on.into());
                regions.push(r);
            }
            rounds.push(PlannedRound {
                body_position: lay.body[j - 1].map(|v| x[v]),
                rotation: lay.theta[j - 1].map(|v| x[v]),
                feet,
                regions,
            });
        }
        PosturePlan {
            rounds,
            legs: self.start.contacts.iter().map(|c| c.leg).collect(),
            start_rotation: self.start.body.rotation,
            region_names: self.regions.iter().map(|r| r.name.clone()).collect(),
            region_data: self.regions.clone(),
            grips: self.grips.clone(),
            variables: prog.names.len(),
            binaries: prog.binaries(),
            constraints: prog.rows.len() + prog.cones.len(),
            segments: 1,
            solution: sol,
        }
    }
}

/// An integer strategy of a posture plan (chapter 7): the region of each foot at each
/// round (rounds 1..=M, feet in the order of the start's contacts), by name, so that it
/// carries over to other terrains with the same regions.
#[derive(Debug, Clone, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Strategy {
    pub regions: Vec<Vec<String>>,
}

impl PosturePlan {
    /// The posture of round `j`, with each contact's normal and μ from its region.
    pub fn posture(&self, j: usize) -> Posture {
        let r = &self.rounds[j];
        Posture {
            body: body_pose(r, &self.start_rotation),
            contacts: self
                .legs
                .iter()
                .zip(&r.feet)
                .zip(&r.regions)
                .enumerate()
                .map(|(c, ((&leg, p), &reg))| {
                    let [adhesion, pull_off] = self.grips.get(reg).and_then(|g| g.get(c)).copied().unwrap_or([0.0; 2]);
                    Contact { leg, point: Point3::from(*p), normal: self.region_data[reg].normal, mu: self.region_data[reg].mu, adhesion, pull_off }
                })
                .collect(),
        }
    }

    /// Its integer strategy: each foot's region at each round, by name.
    pub fn strategy(&self) -> Strategy {
        Strategy { regions: self.rounds[1..].iter().map(|r| r.regions.iter().map(|&k| self.region_names[k].clone()).collect()).collect() }
    }

    /// Height the body gains from the start to the last round, m.
    pub fn climb(&self) -> f64 {
        self.rounds.last().map_or(0.0, |r| r.body_position[2]) - self.rounds[0].body_position[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle shrunk by a margin: its corners move to where the moved-in edges meet
    /// (for a right isosceles triangle of legs 1 m and a 0.1 m margin, the right-angle
    /// corner by (0.1, 0.1), the sharp ones 0.1 / tan 22.5° along the legs), every corner
    /// on its two edges' lines; too large a margin leaves nothing.
    #[test]
    fn a_triangle_shrinks_to_where_its_moved_in_edges_meet() {
        let surface = |margin: f64| {
            let s = ContactSurface { name: "t".into(), kind: SurfaceKind::Wall, polygon: vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0), Point3::new(0.0, 0.0, 1.0)], normal: Vector3::x(), mu: 1.0 };
            Region::from_surface(&s, margin)
        };
        let r = surface(0.1).expect("a region left");
        let sharp = 0.1 / (std::f64::consts::PI / 8.0).tan();
        assert!((r.min - Point3::new(0.0, 0.1, 0.1)).norm() < 1e-12, "{:?}", r.min);
        assert!((r.max - Point3::new(0.0, 1.0 - sharp, 1.0 - sharp)).norm() < 1e-12, "{:?}", r.max);
        assert!(r.contains(&Point3::new(0.0, 0.1, 0.1), 1e-9) && !r.contains(&Point3::new(0.0, 0.09, 0.1), 1e-9));
        // The incircle's radius is 1 - 1/√2 ≈ 0.29 m: a 0.3 m margin leaves nothing.
        assert!(surface(0.3).is_none() && surface(0.28).is_some());
    }
}
