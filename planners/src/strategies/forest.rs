//! The forest of ReDUCE's classifier θ → cluster (section 8.1.3: 150 trees): each tree
//! a CART classifier (smartcore's `DecisionTreeClassifier`, every component of θ a split
//! candidate) fitted on a bootstrap sample of the dataset, the forest's answer each
//! cluster's votes: bagged trees. smartcore's own random forest (a random subset of the
//! components at each split) returns only its majority, its trees private; ReDUCE ranks
//! the clusters by their votes to try more than one. Measured on the step climb's 20
//! test problems (`cargo bench -p sim --bench strategies`): the most voted cluster holds
//! a plan within 1 % of the optimum for 14 (smartcore's forest's majority: 16), the two
//! most voted for 17, three for 18. Trees on a random half of θ (the random subspace
//! method) did worse: 13 and 15.

use crate::PlannerError;
use smartcore::linalg::basic::matrix::DenseMatrix;
use smartcore::tree::decision_tree_classifier::{DecisionTreeClassifier, DecisionTreeClassifierParameters};
use worlds::SplitMix64;

type Tree = DecisionTreeClassifier<f64, u32, DenseMatrix<f64>, Vec<u32>>;

/// A fitted forest.
pub struct Forest {
    trees: Vec<Tree>,
    classes: usize,
    /// θ's components.
    components: usize,
}

fn failed(e: impl std::fmt::Display) -> PlannerError {
    PlannerError::Strategy(format!("ReDUCE: the random forest: {e}"))
}

impl Forest {
    /// Fits `trees` trees to `x` (one θ a row) → `class` (0..classes), seeded by `seed`
    /// (the same data and seed, the same forest).
    pub fn fit(x: &[Vec<f64>], class: &[u32], trees: usize, seed: u64) -> Result<Forest, PlannerError> {
        let (n, p) = (x.len(), x.first().map_or(0, |r| r.len()));
        if n == 0 || p == 0 || class.len() != n {
            return Err(failed(format!("{n} samples of {p} values for {} classes", class.len())));
        }
        let mut rng = SplitMix64(seed);
        let mut out = Vec::with_capacity(trees);
        for t in 0..trees.max(1) {
            let rows: Vec<usize> = (0..n).map(|_| (rng.next_u64() % n as u64) as usize).collect();
            let xs: Vec<Vec<f64>> = rows.iter().map(|&r| x[r].clone()).collect();
            let ys: Vec<u32> = rows.iter().map(|&r| class[r]).collect();
            let m = DenseMatrix::from_2d_vec(&xs).map_err(failed)?;
            let params = DecisionTreeClassifierParameters { seed: Some(seed ^ t as u64), ..Default::default() };
            out.push(Tree::fit(&m, &ys, params).map_err(failed)?);
        }
        Ok(Forest { trees: out, classes: class.iter().max().map_or(0, |c| *c as usize + 1), components: p })
    }

    /// Each class's votes for `theta` (one a tree).
    pub fn votes(&self, theta: &[f64]) -> Result<Vec<usize>, PlannerError> {
        let mut votes = vec![0usize; self.classes];
        if theta.len() != self.components {
            return Err(failed(format!("θ of {} values for a forest of {}", theta.len(), self.components)));
        }
        let m = DenseMatrix::from_2d_vec(&vec![theta.to_vec()]).map_err(failed)?;
        for tree in &self.trees {
            let c = tree.predict(&m).map_err(failed)?[0] as usize;
            if let Some(v) = votes.get_mut(c) {
                *v += 1;
            }
        }
        Ok(votes)
    }

    /// The classes by their votes for `theta`, most first (ties: the lower class first),
    /// those with none left out.
    pub fn ranked(&self, theta: &[f64]) -> Result<Vec<usize>, PlannerError> {
        let votes = self.votes(theta)?;
        let mut order: Vec<usize> = (0..votes.len()).filter(|&c| votes[c] > 0).collect();
        order.sort_by_key(|&c| (std::cmp::Reverse(votes[c]), c));
        Ok(order)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three classes by θ's first component (thirds of [0, 1)), its second noise: the
    /// most votes go to θ's third, every tree votes, the same seed gives the same forest,
    /// and bad input is an error.
    #[test]
    fn the_forest_votes_for_the_class_theta_lies_in() {
        let x: Vec<Vec<f64>> = (0..90).map(|k| vec![k as f64 / 90.0, (k % 7) as f64]).collect();
        let class: Vec<u32> = (0..90).map(|k| (k / 30) as u32).collect();
        let f = Forest::fit(&x, &class, 40, 3).unwrap();
        for (at, want) in [(0.1, 0), (0.5, 1), (0.9, 2)] {
            let ranked = f.ranked(&[at, 3.0]).unwrap();
            assert_eq!(ranked[0], want, "θ₀ = {at}: {ranked:?} ({:?} votes)", f.votes(&[at, 3.0]).unwrap());
        }
        assert_eq!(f.votes(&[0.5, 1.0]).unwrap().iter().sum::<usize>(), 40);
        let g = Forest::fit(&x, &class, 40, 3).unwrap();
        assert_eq!(f.votes(&[0.34, 2.0]).unwrap(), g.votes(&[0.34, 2.0]).unwrap());
        assert!(Forest::fit(&[], &[], 10, 0).is_err());
        assert!(f.votes(&[0.5]).is_err());
    }
}
