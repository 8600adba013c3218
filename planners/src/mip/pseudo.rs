//! Pseudo-cost branching: which fractional binary a node branches on, from how much the
//! bound rose, per unit of the value fixed, when each binary was branched on before
//! (Bénichou et al. 1971; the product score of Achterberg's thesis, 2007). A binary not
//! yet branched on in a direction counts the mean of those that were.

/// Per binary, the bound's rises per unit seen in each direction.
pub(crate) struct PseudoCosts {
    /// `[down, up]`: summed rises per unit, and how many.
    sum: Vec<[f64; 2]>,
    count: Vec<[u32; 2]>,
}

/// Scores below this count as this (so that a zero rise in one direction does not hide
/// the other's).
const FLOOR: f64 = 1e-6;

impl PseudoCosts {
    pub(crate) fn new(n: usize) -> Self {
        PseudoCosts { sum: vec![[0.0; 2]; n], count: vec![[0; 2]; n] }
    }

    /// Branching on `j` (at `x` in the parent) to `value` (0 or 1) raised the bound from
    /// `parent` to `child`.
    pub(crate) fn record(&mut self, j: usize, x: f64, value: f64, parent: f64, child: f64) {
        let (dir, step) = if value > 0.5 { (1, 1.0 - x) } else { (0, x) };
        if step > 1e-9 && child.is_finite() {
            self.sum[j][dir] += (child - parent).max(0.0) / step;
            self.count[j][dir] += 1;
        }
    }

    /// The mean rise per unit of every binary branched on in direction `dir` (1 if none).
    fn mean(&self, dir: usize) -> f64 {
        let (s, n) = self.sum.iter().zip(&self.count).filter(|(_, c)| c[dir] > 0).fold((0.0, 0u32), |(s, n), (v, c)| (s + v[dir] / c[dir] as f64, n + 1));
        if n > 0 {
            s / n as f64
        } else {
            1.0
        }
    }

    /// The candidate (a binary and its value) with the largest product of its predicted
    /// rises down and up; ties: the first.
    pub(crate) fn choose(&self, candidates: impl Iterator<Item = (usize, f64)>) -> Option<usize> {
        let means = [self.mean(0), self.mean(1)];
        let per_unit = |j: usize, dir: usize| if self.count[j][dir] > 0 { self.sum[j][dir] / self.count[j][dir] as f64 } else { means[dir] };
        let mut best: Option<(usize, f64)> = None;
        for (j, x) in candidates {
            let score = (per_unit(j, 0) * x).max(FLOOR) * (per_unit(j, 1) * (1.0 - x)).max(FLOOR);
            if best.is_none_or(|(_, s)| score > s) {
                best = Some((j, score));
            }
        }
        best.map(|b| b.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With no history every binary predicts the same per unit, so the most fractional
    /// wins; once a binary's branches are seen to raise the bound, it is preferred.
    #[test]
    fn the_most_fractional_first_then_the_one_whose_branches_raised_the_bound() {
        let mut pc = PseudoCosts::new(3);
        assert_eq!(pc.choose([(0, 0.9), (1, 0.45), (2, 0.2)].into_iter()), Some(1));
        // Binary 2's branches raised the bound by 1 per unit each way; binary 1's by nothing.
        pc.record(2, 0.5, 0.0, 1.0, 1.5);
        pc.record(2, 0.5, 1.0, 1.0, 1.5);
        pc.record(1, 0.5, 0.0, 1.0, 1.0);
        pc.record(1, 0.5, 1.0, 1.0, 1.0);
        assert_eq!(pc.choose([(1, 0.45), (2, 0.2)].into_iter()), Some(2));
        assert_eq!(pc.choose(std::iter::empty()), None);
    }
}
