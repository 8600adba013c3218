//! A small mixed-integer convex program and its solver: a branch-and-bound over Clarabel
//! relaxations (pure Rust), and an MPS writer so that any MIP solver can check a model.
//!
//! The program: minimize `½ xᵀQx + cᵀx + c₀` over bounded variables, some binary,
//! subject to linear rows (`=`, `≤`, `≥`) and second-order cones `‖x_S‖ ≤ r` with
//! constant radius. Branching follows `shared/reference/solver-notes.md`: the binary with
//! the largest fractional value, its "1" child first, and a rounding heuristic that picks
//! the largest binary of each one-hot group for an early incumbent; nodes are explored
//! best bound first, so the reported gap is a proof ([`branch`]). Each node's relaxation
//! is one Clarabel solve, by a solver kept across the search or one set up for the node
//! ([`NodeSolver`], [`relax`]). Many convex programs of one structure (the strategies of
//! a posture problem) are solved by one [`Resolver`], which holds only the lazy rows
//! ([`Row::lazy`]) their solutions need.

mod branch;
mod mps;
mod pseudo;
mod relax;
mod resolve;

pub use branch::{relaxation, solve, solve_from};
pub use mps::to_mps;
pub use resolve::{near_lazy_rows, Resolver};

use std::collections::BTreeMap;

/// `=`, `≤` or `≥`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    Eq,
    Le,
    Ge,
}

/// `Σ aₖ x_k (sense) rhs`.
#[derive(Debug, Clone)]
pub struct Row {
    pub name: String,
    pub terms: Vec<(usize, f64)>,
    pub sense: Sense,
    pub rhs: f64,
    /// One of many rows few solutions touch (the posture planner's reachable boxes and
    /// step bounds), which a [`Resolver`] leaves out until a solution violates it
    /// (constraint generation). A row like any other to the branch-and-bound and in MPS.
    pub lazy: bool,
}

/// `‖(a₁ᵀx + c₁, …, a_kᵀx + c_k)‖₂ ≤ radius`.
#[derive(Debug, Clone)]
pub struct Cone {
    pub name: String,
    /// Each component: its terms and constant.
    pub components: Vec<(Vec<(usize, f64)>, f64)>,
    pub radius: f64,
}

/// `Σ (a_kᵀx + c_k)² ≤ t·y` with `t, y ≥ 0` (a rotated cone; `‖Δ‖²/y ≤ t` is the
/// perspective of a squared step).
#[derive(Debug, Clone)]
pub struct RotatedCone {
    pub name: String,
    pub t: usize,
    pub y: usize,
    pub components: Vec<(Vec<(usize, f64)>, f64)>,
}

/// A mixed-integer second-order cone program.
#[derive(Debug, Clone, Default)]
pub struct Program {
    pub names: Vec<String>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub binary: Vec<bool>,
    pub rows: Vec<Row>,
    pub cones: Vec<Cone>,
    pub rotated: Vec<RotatedCone>,
    /// Upper-triangle entries `(i ≤ j, Q_ij)` of `Q` (summed when repeated).
    pub quadratic: BTreeMap<(usize, usize), f64>,
    pub linear: Vec<f64>,
    pub constant: f64,
    /// Sets of binaries of which exactly one is 1 (for the rounding heuristic).
    pub one_hot: Vec<Vec<usize>>,
    /// Binaries branched on before all others while any is fractional (empty: none
    /// first). The transition planner branches on its contact sequence first.
    pub branch_first: Vec<usize>,
}

impl Program {
    /// Adds a variable; returns its index.
    pub fn var(&mut self, name: impl Into<String>, lower: f64, upper: f64) -> usize {
        self.names.push(name.into());
        self.lower.push(lower);
        self.upper.push(upper);
        self.binary.push(false);
        self.linear.push(0.0);
        self.names.len() - 1
    }

    pub fn binary_var(&mut self, name: impl Into<String>) -> usize {
        let v = self.var(name, 0.0, 1.0);
        self.binary[v] = true;
        v
    }

    pub fn row(&mut self, name: impl Into<String>, terms: Vec<(usize, f64)>, sense: Sense, rhs: f64) {
        let terms = terms.into_iter().filter(|t| t.1 != 0.0).collect();
        self.rows.push(Row { name: name.into(), terms, sense, rhs, lazy: false });
    }

    /// A [`Row::lazy`] row.
    pub fn lazy_row(&mut self, name: impl Into<String>, terms: Vec<(usize, f64)>, sense: Sense, rhs: f64) {
        self.row(name, terms, sense, rhs);
        self.rows.last_mut().expect("just pushed").lazy = true;
    }

    pub fn cone(&mut self, name: impl Into<String>, components: Vec<(Vec<(usize, f64)>, f64)>, radius: f64) {
        self.cones.push(Cone { name: name.into(), components, radius });
    }

    pub fn rotated_cone(&mut self, name: impl Into<String>, t: usize, y: usize, components: Vec<(Vec<(usize, f64)>, f64)>) {
        self.rotated.push(RotatedCone { name: name.into(), t, y, components });
    }

    /// Adds `weight · (Σ aₖ x_k + c)²` to the objective.
    pub fn add_square(&mut self, terms: &[(usize, f64)], c: f64, weight: f64) {
        // ½ xᵀQx holds w·aₖ·aₗ·xₖxₗ once for k = l and twice (kl and lk) otherwise: Q_kl = 2w·aₖ·aₗ.
        for (p, &(k, a)) in terms.iter().enumerate() {
            for &(l, b) in &terms[p..] {
                *self.quadratic.entry((k.min(l), k.max(l))).or_default() += 2.0 * weight * a * b;
            }
            self.linear[k] += 2.0 * weight * a * c;
        }
        self.constant += weight * c * c;
    }

    /// The objective at `x`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let quad: f64 = self.quadratic.iter().map(|(&(i, j), q)| if i == j { 0.5 * q * x[i] * x[i] } else { q * x[i] * x[j] }).sum();
        quad + self.linear.iter().zip(x).map(|(c, x)| c * x).sum::<f64>() + self.constant
    }

    pub fn binaries(&self) -> usize {
        self.binary.iter().filter(|b| **b).count()
    }
}

/// Branch-and-bound settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchSettings {
    /// Stop when `(incumbent − bound) ≤ gap · |incumbent|`.
    pub gap: f64,
    pub max_nodes: usize,
    /// A binary within this of 0 or 1 counts as integral.
    pub integrality: f64,
    /// How each node's relaxation is solved.
    pub node_solver: NodeSolver,
    /// Which fractional binary a node branches on.
    pub branching: Branching,
}

/// Which fractional binary a node branches on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Branching {
    /// The fractional binary nearest 1: its "1" child often keeps the parent's bound and
    /// dives toward an incumbent, its "0" child is often pruned.
    #[default]
    NearestOne,
    /// The best product of the predicted bound rises down and up, from what branching
    /// on each binary did before (pseudo-costs). Measured on the obstacle climb's
    /// posture plan: 150 nodes where the nearest one takes 97 (`cargo bench -p sim
    /// --bench climb -- plan`), so not the default.
    PseudoCost,
}

impl Default for BranchSettings {
    fn default() -> Self {
        BranchSettings { gap: 1e-6, max_nodes: 20_000, integrality: 1e-6, node_solver: NodeSolver::default(), branching: Branching::default() }
    }
}

/// How a search solves its nodes' relaxations (see [`relax`]'s module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NodeSolver {
    /// One Clarabel solver a thread, set up at the root and kept: each node rewrites its
    /// data (the binaries it fixes substituted), keeping the equilibration and the KKT
    /// ordering and symbolic factorization.
    #[default]
    Kept,
    /// A solver set up for each node (its fixed binaries as equality rows): the search
    /// as it was first written, kept as the benchmark's baseline.
    Rebuilt,
}

/// The best solution found and what proves it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MipSolution {
    #[serde(skip)]
    pub x: Vec<f64>,
    pub objective: f64,
    /// The best lower bound: `objective` is optimal within `gap` of it.
    pub bound: f64,
    /// Relative optimality gap `(objective − bound) / |objective|`.
    pub gap: f64,
    /// Branch-and-bound nodes (relaxations) solved, heuristic solves included.
    pub nodes: usize,
    /// Whether the search finished (gap within the setting) rather than hit a limit.
    pub proven: bool,
    /// Nodes whose relaxation the solver could not finish (even on a retry): set aside,
    /// their parents' bounds kept in `bound`.
    pub lost: usize,
    /// Interior-point iterations of all its relaxations (a measure of its work that,
    /// unlike the time, does not depend on the machine).
    pub iterations: u64,
    /// Wall time, s (not serialized: results are deterministic).
    #[serde(skip)]
    pub time: f64,
}

impl MipSolution {
    /// This solution judged against a lower bound of a larger program it is part of
    /// (its relaxation's value): the bound, the gap to it, and proven if within `gap`.
    pub fn against_bound(&mut self, bound: f64, gap: f64) {
        self.bound = bound.min(self.objective);
        self.gap = (self.objective - self.bound).max(0.0) / self.objective.abs().max(1e-9);
        self.proven = self.gap <= gap;
    }
}

