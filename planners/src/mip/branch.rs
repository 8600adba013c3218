//! The branch-and-bound over the relaxations: best bound first once an incumbent exists,
//! a dive for one until then, both children of a node on two threads.

use super::relax::{relax, KeptSolver, Relaxation};
use super::pseudo::PseudoCosts;
use super::{BranchSettings, Branching, MipSolution, NodeSolver, Program};
use crate::PlannerError;
use std::collections::BinaryHeap;
use std::time::Instant;

/// The node solvers of one search: none (each node sets its own up) or one a thread,
/// made when first needed.
struct Relaxer<'p> {
    p: &'p Program,
    kept: Option<[Slot; 2]>,
    /// Interior-point iterations of the solves not made by a kept solver, per thread.
    iterations: [u64; 2],
}

/// A thread's kept solver: not made yet, made, or not possible for this program.
enum Slot {
    Unset,
    Ready(Box<KeptSolver>),
    Failed,
}

impl<'p> Relaxer<'p> {
    fn new(p: &'p Program, how: NodeSolver) -> Self {
        Relaxer { p, kept: (how == NodeSolver::Kept).then(|| [Slot::Unset, Slot::Unset]), iterations: [0; 2] }
    }

    /// The relaxation with bounds `lower`, `upper`, by solver `slot` (the iterations
    /// of a solve it leaves to `relax` added to `iterations`).
    fn solve(p: &Program, slot: Option<&mut Slot>, lower: &[f64], upper: &[f64], iterations: &mut u64) -> Result<Option<Relaxation>, PlannerError> {
        let Some(slot) = slot else { return relax(p, lower, upper, iterations) };
        if let Slot::Unset = slot {
            // (A program the solver cannot be set up for is left to `relax`, which says
            // why; it is not tried again.)
            *slot = match KeptSolver::new(p) {
                Ok(k) => Slot::Ready(Box::new(k)),
                Err(_) => Slot::Failed,
            };
        }
        match slot {
            Slot::Ready(s) => s.solve(p, lower, upper),
            _ => relax(p, lower, upper, iterations),
        }
    }

    fn one(&mut self, lower: &[f64], upper: &[f64]) -> Result<Option<Relaxation>, PlannerError> {
        Self::solve(self.p, self.kept.as_mut().map(|k| &mut k[0]), lower, upper, &mut self.iterations[0])
    }

    /// Interior-point iterations of every relaxation solved so far.
    fn iterations(&self) -> u64 {
        let kept: u64 = self.kept.iter().flatten().map(|s| if let Slot::Ready(k) = s { k.iterations } else { 0 }).sum();
        kept + self.iterations.iter().sum::<u64>()
    }

    /// Two relaxations at once, on two threads.
    fn two(&mut self, nodes: &[(f64, Vec<f64>, Vec<f64>); 2]) -> Vec<Result<Option<Relaxation>, PlannerError>> {
        let p = self.p;
        let slots: [Option<&mut Slot>; 2] = match self.kept.as_mut() {
            Some([a, b]) => [Some(a), Some(b)],
            None => [None, None],
        };
        let counts: Vec<&mut u64> = self.iterations.iter_mut().collect();
        std::thread::scope(|scope| {
            let handles: Vec<_> = slots.into_iter().zip(counts).zip(nodes).map(|((slot, count), (_, lo, hi))| scope.spawn(move || Self::solve(p, slot, lo, hi, count))).collect();
            handles.into_iter().map(|h| h.join().expect("a relaxation thread panicked")).collect()
        })
    }
}

struct Node {
    bound: f64,
    depth: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    x: Vec<f64>,
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    /// Max-heap order: the lowest bound first, then the deepest.
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.bound.total_cmp(&self.bound).then(self.depth.cmp(&o.depth))
    }
}

/// `p`'s continuous relaxation (binaries in [0, 1]): its value, a lower bound, and its
/// solution.
pub fn relaxation(p: &Program) -> Result<(f64, Vec<f64>), PlannerError> {
    relax(p, &p.lower, &p.upper, &mut 0)?.map(|r| (r.value, r.x)).ok_or(PlannerError::ProgramInfeasible)
}

/// Solves `p` to proven optimality (within `settings.gap`) by branch-and-bound.
pub fn solve(p: &Program, settings: &BranchSettings) -> Result<MipSolution, PlannerError> {
    solve_from(p, settings, None)
}

/// [`solve`] starting from an incumbent: a feasible point of `p` (integral) and its
/// objective, which prunes every node whose bound it beats from the start.
pub fn solve_from(p: &Program, settings: &BranchSettings, incumbent: Option<(f64, Vec<f64>)>) -> Result<MipSolution, PlannerError> {
    let started = Instant::now();
    let tol = settings.integrality;
    let mut nodes = 0usize;
    let mut best: Option<(f64, Vec<f64>)> = incumbent;
    let mut costs = PseudoCosts::new(p.names.len());
    // The binary a node at `x` branches on (`None`: `x` is integral): among
    // `branch_first`'s fractional ones if any, else among all. (Most-fractional,
    // first-index and pseudo-cost branching were no better than the nearest one.)
    let choose = |x: &[f64], costs: &PseudoCosts| -> Option<usize> {
        let open = |j: &usize| p.binary[*j] && x[*j] > tol && x[*j] < 1.0 - tol;
        let pick = |set: &mut dyn Iterator<Item = usize>| match settings.branching {
            Branching::NearestOne => set.max_by(|&a, &b| x[a].total_cmp(&x[b])),
            Branching::PseudoCost => costs.choose(set.map(|j| (j, x[j]))),
        };
        pick(&mut p.branch_first.iter().copied().filter(open)).or_else(|| pick(&mut (0..x.len()).filter(open)))
    };
    let fractional = |x: &[f64]| -> Option<usize> { (0..x.len()).find(|&j| p.binary[j] && x[j] > tol && x[j] < 1.0 - tol) };
    let close = |best: &Option<(f64, Vec<f64>)>, bound: f64| best.as_ref().is_some_and(|(v, _)| v - bound <= settings.gap * v.abs().max(1e-9));

    let mut relaxer = Relaxer::new(p, settings.node_solver);
    let root = relaxer.one(&p.lower, &p.upper)?;
    nodes += 1;
    let Some(root) = root else { return Err(PlannerError::ProgramInfeasible) };
    let mut heap = BinaryHeap::new();
    let round = |relaxer: &mut Relaxer, x: &[f64], lower: &[f64], upper: &[f64], nodes: &mut usize, best: &mut Option<(f64, Vec<f64>)>| -> Result<(), PlannerError> {
        // Rounding heuristic: the largest binary of each one-hot group to 1, the rest to 0.
        let (mut lo, mut hi) = (lower.to_vec(), upper.to_vec());
        for g in &p.one_hot {
            let pick = *g.iter().filter(|&&j| upper[j] > 0.5).max_by(|&&a, &&b| x[a].total_cmp(&x[b])).unwrap_or(&g[0]);
            for &j in g {
                let v = if j == pick { 1.0 } else { 0.0 };
                lo[j] = v;
                hi[j] = v;
            }
        }
        for j in 0..x.len() {
            if p.binary[j] && lo[j] != hi[j] {
                let v = x[j].round();
                lo[j] = v;
                hi[j] = v;
            }
        }
        *nodes += 1;
        // (A heuristic: a solve the solver cannot finish is no incumbent, not a failure.)
        if let Ok(Some(r)) = relaxer.one(&lo, &hi) {
            if best.as_ref().is_none_or(|(v, _)| r.value < *v) {
                *best = Some((r.value, r.x));
            }
        }
        Ok(())
    };
    if fractional(&root.x).is_none() {
        best = Some((root.value, root.x.clone()));
    } else if best.is_some() {
        heap.push(Node { bound: root.value, depth: 0, lower: p.lower.clone(), upper: p.upper.clone(), x: root.x });
    } else {
        round(&mut relaxer, &root.x, &p.lower, &p.upper, &mut nodes, &mut best)?;
        heap.push(Node { bound: root.value, depth: 0, lower: p.lower.clone(), upper: p.upper.clone(), x: root.x });
    }
    let mut bound = root.value;
    // Until an incumbent exists, dive: the deepest node first ("1" children on top);
    // then best bound first.
    let mut stack: Vec<Node> = Vec::new();
    let mut since_rounding = 0usize;
    let (mut lost, mut lost_bound) = (0usize, f64::INFINITY);
    let mut pruned_bound = f64::INFINITY;
    let mut closed = false;
    if best.is_none() {
        stack.extend(heap.pop());
    }
    loop {
        let node = if best.is_none() {
            match stack.pop() {
                Some(n) => n,
                None => break,
            }
        } else {
            heap.extend(stack.drain(..));
            match heap.pop() {
                Some(n) => n,
                None => break,
            }
        };
        bound = node.bound;
        if close(&best, node.bound) {
            heap.clear();
            closed = true;
            break;
        }
        if nodes >= settings.max_nodes {
            heap.push(node);
            break;
        }
        let j = choose(&node.x, &costs).expect("only fractional nodes are queued");
        let mut children = Vec::new();
        // Both children's relaxations at once, on two threads.
        let bounds = [1.0, 0.0].map(|value| {
            let (mut lo, mut hi) = (node.lower.clone(), node.upper.clone());
            lo[j] = value;
            hi[j] = value;
            (value, lo, hi)
        });
        let solved = relaxer.two(&bounds);
        nodes += 2;
        for ((value, lo, hi), r) in bounds.into_iter().zip(solved) {
            let r = match r {
                // A child whose relaxation the solver cannot finish is set aside: its
                // subtree's bound is at least its parent's, which the result keeps.
                Err(PlannerError::Relaxation(_)) => {
                    lost += 1;
                    lost_bound = lost_bound.min(node.bound);
                    continue;
                }
                r => r?,
            };
            let Some(r) = r else { continue };
            costs.record(j, node.x[j], value, node.bound, r.value);
            if best.as_ref().is_some_and(|(v, _)| r.value >= *v - settings.gap * v.abs().max(1e-9)) {
                // Pruned within the gap: its subtree is bounded by its relaxation.
                pruned_bound = pruned_bound.min(r.value.max(node.bound));
                continue;
            }
            if fractional(&r.x).is_none() {
                if best.as_ref().is_none_or(|(v, _)| r.value < *v) {
                    best = Some((r.value, r.x));
                }
            } else {
                // The rounding heuristic on every fourth "1" child.
                since_rounding += 1;
                if value == 1.0 && since_rounding >= 4 {
                    since_rounding = 0;
                    round(&mut relaxer, &r.x, &lo, &hi, &mut nodes, &mut best)?;
                }
                children.push(Node { bound: r.value.max(node.bound), depth: node.depth + 1, lower: lo, upper: hi, x: r.x });
            }
        }
        // The "1" child ends on top of the stack.
        children.reverse();
        if best.is_none() {
            stack.extend(children);
        } else {
            heap.extend(children);
        }
    }
    heap.extend(stack);
    let time = started.elapsed().as_secs_f64();
    let Some((objective, x)) = best else {
        return if heap.is_empty() { Err(PlannerError::ProgramInfeasible) } else { Err(PlannerError::NodeLimit { nodes, time }) };
    };
    // With the heap empty every subtree was searched, found infeasible, or pruned within
    // the gap (bounded by its relaxation) — unless the search stopped at a node that
    // closed the gap, whose bound is then the least left.
    let bound = if heap.is_empty() { if closed { bound.min(objective) } else { pruned_bound.min(objective) } } else { heap.iter().map(|n| n.bound).fold(f64::INFINITY, f64::min).min(objective) }.min(lost_bound);
    let gap = (objective - bound).max(0.0) / objective.abs().max(1e-9);
    Ok(MipSolution { x, objective, bound, gap, nodes, lost, proven: (heap.is_empty() && lost == 0) || gap <= settings.gap, iterations: relaxer.iterations(), time })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mip::Sense;

    #[test]
    fn squares_expand_to_the_quadratic_form() {
        let mut p = Program::default();
        let x = p.var("x", -10.0, 10.0);
        let y = p.var("y", -10.0, 10.0);
        p.add_square(&[(x, 1.0), (y, -2.0)], 0.5, 3.0);
        for (a, b) in [(0.3, -1.2), (2.0, 4.0), (-1.0, 0.0)] {
            let want = 3.0 * (a - 2.0 * b + 0.5f64).powi(2);
            assert!((p.objective(&[a, b]) - want).abs() < 1e-12);
        }
    }

    /// A knapsack-like program whose optimum is known by enumeration.
    #[test]
    fn branch_and_bound_matches_enumeration() {
        let mut p = Program::default();
        let w = [0.3, 0.7, 0.45, 0.2, 0.9, 0.55];
        let xs: Vec<usize> = (0..6).map(|i| p.binary_var(format!("b{i}"))).collect();
        let t = p.var("t", -5.0, 5.0);
        // Minimize (Σ wᵢ bᵢ − 1.3)² + 0.1 t² − 0.05 t, with Σ bᵢ ≤ 3 and ‖(t, b0)‖ ≤ 2.
        p.add_square(&xs.iter().zip(w).map(|(&x, w)| (x, w)).collect::<Vec<_>>(), -1.3, 1.0);
        p.add_square(&[(t, 1.0)], 0.0, 0.1);
        p.linear[t] -= 0.05;
        p.row("card", xs.iter().map(|&x| (x, 1.0)).collect(), Sense::Le, 3.0);
        p.cone("ball", vec![(vec![(t, 1.0)], 0.0), (vec![(xs[0], 1.0)], 0.0)], 2.0);
        let mut best = f64::INFINITY;
        for mask in 0..64u32 {
            if mask.count_ones() > 3 {
                continue;
            }
            let s: f64 = (0..6).filter(|i| mask >> i & 1 == 1).map(|i| w[i]).sum();
            let tv: f64 = 0.25; // argmin of 0.1 t² − 0.05 t, inside the ball
            best = best.min((s - 1.3).powi(2) + 0.1 * tv * tv - 0.05 * tv);
        }
        for branching in [Branching::NearestOne, Branching::PseudoCost] {
            let sol = solve(&p, &BranchSettings { branching, ..BranchSettings::default() }).unwrap();
            assert!((sol.objective - best).abs() < 1e-6, "{branching:?}: {} vs {best}", sol.objective);
            assert!(sol.proven && sol.gap <= 1e-6);
            assert!(sol.bound <= sol.objective + 1e-9);
        }
    }

    /// The kept solvers substitute the binaries a node fixes (here in the objective's
    /// square, so `P` and `q` change too): the same optimum as solvers set up per node.
    #[test]
    fn kept_and_rebuilt_node_solvers_agree() {
        let mut p = Program::default();
        let w = [0.31, 0.72, 0.45, 0.23, 0.87, 0.55, 0.12, 0.64];
        let xs: Vec<usize> = (0..8).map(|i| p.binary_var(format!("b{i}"))).collect();
        let t = p.var("t", -5.0, 5.0);
        p.add_square(&xs.iter().zip(w).map(|(&x, w)| (x, w)).chain([(t, 0.3)]).collect::<Vec<_>>(), -1.71, 1.0);
        p.add_square(&[(t, 1.0), (xs[2], 0.5)], -0.2, 0.4);
        p.row("card", xs.iter().map(|&x| (x, 1.0)).collect(), Sense::Le, 4.0);
        p.row("pair", vec![(xs[1], 1.0), (xs[4], 1.0)], Sense::Le, 1.0);
        p.cone("ball", vec![(vec![(t, 1.0)], 0.1), (vec![(xs[0], 1.0), (xs[7], 1.0)], 0.0)], 1.5);
        let kept = solve(&p, &BranchSettings::default()).unwrap();
        let rebuilt = solve(&p, &BranchSettings { node_solver: NodeSolver::Rebuilt, ..BranchSettings::default() }).unwrap();
        assert!(kept.proven && rebuilt.proven);
        assert!((kept.objective - rebuilt.objective).abs() < 1e-6, "{} vs {}", kept.objective, rebuilt.objective);
        // The same binaries, and a point that is the program's.
        for &x in &xs {
            assert_eq!(kept.x[x].round(), rebuilt.x[x].round());
            assert!(kept.x[x] == 0.0 || kept.x[x] == 1.0 || (kept.x[x] - kept.x[x].round()).abs() < 1e-6);
        }
        assert!((p.objective(&kept.x) - kept.objective).abs() < 1e-9);
    }

    #[test]
    fn an_infeasible_program_says_so() {
        let mut p = Program::default();
        let a = p.binary_var("a");
        let b = p.binary_var("b");
        p.row("both", vec![(a, 1.0), (b, 1.0)], Sense::Ge, 1.5);
        p.row("one", vec![(a, 1.0), (b, 1.0)], Sense::Le, 1.2);
        assert!(matches!(solve(&p, &BranchSettings::default()), Err(PlannerError::ProgramInfeasible)));
    }
}
