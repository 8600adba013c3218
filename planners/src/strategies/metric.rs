//! A distance in θ for the nearest strategies, learned from the dataset. Section 7.2.2.2
//! proposes the strategies of the problems nearest in θ, and section 8.1.3.4 names where
//! a plain Euclidean distance fails: where θ's components bear on the strategy unequally,
//! the near problems by distance are not the near problems by strategy. Each component
//! of θ is scaled by its spread over the dataset (as [`super::Knn::new`] does) times a
//! weight, the weights chosen by leave-one-out on the dataset itself: each solved
//! problem in turn asks the others for its K nearest distinct strategies, and the weights
//! are those under which most problems find their own optimal strategy among them (ties:
//! the smaller mean log rank). No problem is solved to fit it: a strategy's match is
//! judged by name, a proxy for the planner's "within 1 % of the optimum" that the
//! strategies bench measures on problems kept out of the dataset.

use super::{Dataset, Sample};
use std::collections::HashMap;

/// How the weights are searched: coordinate by coordinate over `grid` (each a factor on
/// the component's spread-scaled distance; 0 leaves the component out), `sweeps` times
/// at most, a change kept only where it finds more problems their strategy.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricSettings {
    /// The K of the match: a problem's strategy found among its K nearest distinct ones.
    pub neighbours: usize,
    pub grid: Vec<f64>,
    pub sweeps: usize,
}

impl Default for MetricSettings {
    fn default() -> Self {
        MetricSettings { neighbours: 10, grid: vec![0.0, 0.25, 0.5, 1.0, 2.0, 4.0], sweeps: 4 }
    }
}

/// A fitted metric: each component's scale (1/spread times its weight), and how many of
/// the dataset's problems (those whose strategy another problem shares) find their own
/// strategy among their K nearest under it, and under the spread alone.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    pub scale: Vec<f64>,
    pub weights: Vec<f64>,
    pub matched: usize,
    pub matched_unweighted: usize,
    pub judged: usize,
}

/// Each component's 1/spread over the solved problems (0 where it does not vary).
pub fn spread_scale(data: &Dataset) -> Vec<f64> {
    let solved: Vec<&Sample> = data.samples.iter().filter(|s| s.strategy.is_some()).collect();
    (0..data.header.theta.len())
        .map(|k| {
            let m = solved.iter().map(|s| s.theta[k]).sum::<f64>() / solved.len().max(1) as f64;
            let var = solved.iter().map(|s| (s.theta[k] - m).powi(2)).sum::<f64>() / solved.len().max(1) as f64;
            if var > 0.0 { 1.0 / var.sqrt() } else { 0.0 }
        })
        .collect()
}

/// [`fit`]'s metric, fitted once a process for each dataset and settings (a sweep's
/// points share it; see [`super::kept`]).
pub fn fitted(data: &Dataset, settings: &MetricSettings) -> std::sync::Arc<Metric> {
    static KEPT: super::kept::Kept<MetricSettings, Metric> = super::kept::Kept::new();
    KEPT.get(data, settings, || Ok::<_, std::convert::Infallible>(fit(data, settings))).unwrap_or_else(|e| match e {})
}

/// The weights by leave-one-out on `data` (see the module's doc).
pub fn fit(data: &Dataset, settings: &MetricSettings) -> Metric {
    let base = spread_scale(data);
    let solved: Vec<&Sample> = data.samples.iter().filter(|s| s.strategy.is_some()).collect();
    let mut ids: HashMap<&super::Strategy, usize> = HashMap::new();
    let id: Vec<usize> = solved
        .iter()
        .map(|s| {
            let n = ids.len();
            *ids.entry(s.strategy.as_ref().expect("solved")).or_insert(n)
        })
        .collect();
    let mut count = vec![0usize; ids.len()];
    for &i in &id {
        count[i] += 1;
    }
    let judged: Vec<usize> = (0..solved.len()).filter(|&i| count[id[i]] >= 2).collect();
    let score = |weights: &[f64]| {
        let scale: Vec<f64> = base.iter().zip(weights).map(|(b, w)| b * w).collect();
        ranks(&solved, &id, ids.len(), &judged, &scale, settings.neighbours)
    };
    let better = |a: (usize, f64), b: (usize, f64)| a.0 > b.0 || (a.0 == b.0 && a.1 < b.1 - 1e-12);
    let mut weights = vec![1.0; base.len()];
    let unweighted = score(&weights);
    let mut best = unweighted;
    for _ in 0..settings.sweeps {
        let mut changed = false;
        for k in 0..weights.len() {
            for &g in &settings.grid {
                if g == weights[k] {
                    continue;
                }
                let mut w = weights.clone();
                w[k] = g;
                let s = score(&w);
                if better(s, best) {
                    best = s;
                    weights = w;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    Metric { scale: base.iter().zip(&weights).map(|(b, w)| b * w).collect(), weights, matched: best.0, matched_unweighted: unweighted.0, judged: judged.len() }
}

/// How many of the `judged` problems find their own strategy among the `k` nearest
/// distinct strategies of the others under `scale`, and the mean log of the rank it is
/// found at (ranks past `k` counted as `k + 1`).
fn ranks(solved: &[&Sample], id: &[usize], strategies: usize, judged: &[usize], scale: &[f64], k: usize) -> (usize, f64) {
    let n = solved.len();
    let order = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(solved[a.1].index.cmp(&solved[b.1].index));
    let mut near: Vec<(f64, usize)> = Vec::with_capacity(n);
    let mut seen = vec![false; strategies];
    let mut touched = Vec::new();
    let (mut matched, mut log_rank) = (0, 0.0);
    for &i in judged {
        let t = &solved[i].theta;
        near.clear();
        near.extend((0..n).filter(|&j| j != i).map(|j| (solved[j].theta.iter().zip(t).zip(scale).map(|((a, b), w)| ((a - b) * w).powi(2)).sum::<f64>(), j)));
        // The nearest few in order (most problems find K distinct strategies or their
        // own among them); all of them in order only when not.
        let few = NEAREST.min(near.len());
        if few < near.len() {
            near.select_nth_unstable_by(few - 1, order);
        }
        near[..few].sort_unstable_by(order);
        let mut walk = |near: &[(f64, usize)]| {
            for s in touched.drain(..) {
                seen[s] = false;
            }
            for &(_, j) in near {
                if !seen[id[j]] {
                    seen[id[j]] = true;
                    touched.push(id[j]);
                    if id[j] == id[i] {
                        return Some(touched.len());
                    }
                    if touched.len() == k {
                        return Some(k + 1);
                    }
                }
            }
            None
        };
        let rank = match walk(&near[..few]) {
            Some(r) => r,
            None => {
                near.sort_unstable_by(order);
                walk(&near).unwrap_or(k + 1)
            }
        };
        if rank <= k {
            matched += 1;
        }
        log_rank += (rank as f64).ln();
    }
    for s in touched {
        seen[s] = false;
    }
    (matched, log_rank / judged.len().max(1) as f64)
}

/// How many of a problem's nearest are put in order first (see [`ranks`]).
const NEAREST: usize = 48;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::posture::Strategy;
    use crate::strategies::{Header, FORMAT};

    /// A dataset the test makes: θ = (a, b, c) spread evenly over the unit cube, the
    /// strategy set by `a` alone (one of 20 bands, a foot's region named by it), `b` and
    /// `c` bearing on nothing.
    fn banded(n: usize) -> Dataset {
        let frac = |x: f64| x - x.floor();
        let samples = (0..n)
            .map(|i| {
                let theta = vec![frac(i as f64 * 0.618_033_988_7), frac(i as f64 * 0.754_877_666_2 + 0.1), frac(i as f64 * 0.569_840_290_9 + 0.3)];
                let band = (theta[0] * 20.0).floor() as usize;
                Sample { index: i, strategy: Some(Strategy { regions: vec![vec![format!("band/{band}")]] }), objective: Some(1.0), nodes: 1, proven: true, theta, active: None }
            })
            .collect();
        let header = Header { format: FORMAT.into(), robot: "test".into(), scenario: "bands".into(), rounds: 1, feet: 1, theta: vec!["a".into(), "b".into(), "c".into()], seed: 0 };
        Dataset { path: "bands.jsonl".into(), header, samples }
    }

    #[test]
    fn the_weights_keep_the_component_that_sets_the_strategy_and_drop_the_others() {
        let data = banded(400);
        let m = fit(&data, &MetricSettings { neighbours: 3, ..MetricSettings::default() });
        println!("weights {:?}: {} of {} find their strategy among their 3 nearest ({} by the spread)", m.weights, m.matched, m.judged, m.matched_unweighted);
        assert_eq!(m.judged, 400);
        assert!(m.weights[0] > 0.0 && m.weights[1] == 0.0 && m.weights[2] == 0.0, "weights {:?}", m.weights);
        assert!(m.matched > m.matched_unweighted, "{} weighted, {} by the spread", m.matched, m.matched_unweighted);
        assert!(m.matched >= 390, "{} of 400", m.matched);
        let base = spread_scale(&data);
        for ((s, b), w) in m.scale.iter().zip(&base).zip(&m.weights) {
            assert_eq!(*s, b * w);
        }
        // The same dataset, the same weights, bit for bit.
        assert_eq!(fit(&data, &MetricSettings { neighbours: 3, ..MetricSettings::default() }), m);
    }

    /// A metric asked for again (a sweep's next point) is the one kept, the same as a
    /// fresh fit; another dataset or other settings are fitted anew.
    #[test]
    fn a_fitted_metric_is_kept_for_its_dataset_and_settings_only() {
        let data = banded(300);
        let settings = MetricSettings { neighbours: 3, ..MetricSettings::default() };
        let a = fitted(&data, &settings);
        let b = fitted(&data, &settings);
        assert!(std::sync::Arc::ptr_eq(&a, &b), "fitted twice");
        assert_eq!(*a, fit(&data, &settings));
        let mut fewer = data.clone();
        fewer.samples.truncate(150);
        let c = fitted(&fewer, &settings);
        assert!(!std::sync::Arc::ptr_eq(&a, &c));
        assert_eq!(*c, fit(&fewer, &settings));
        let d = fitted(&data, &MetricSettings { neighbours: 5, ..MetricSettings::default() });
        assert!(!std::sync::Arc::ptr_eq(&a, &d));
        assert_eq!(*d, fit(&data, &MetricSettings { neighbours: 5, ..MetricSettings::default() }));
    }
}
