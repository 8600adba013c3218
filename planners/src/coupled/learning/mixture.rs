//! Algorithm 2 with `n` clusters (section 5.2.2.1; "by giving n = 2 in Algorithm 2, two
//! mutually exclusive envelopes representing the ground and the wall are identified",
//! section 5.2.3): the feasible problems split by a Gaussian mixture, then each
//! cluster's envelope fit as [`super::cluster::fit`] fits one (its centre, Boundary_fit
//! against the whole infeasible set, the p_th filter, the bounding box).
//!
//! The mixture is over problems, not points: a problem is the concatenation of its legs'
//! (p, f), standardized, each component a Gaussian of diagonal covariance, so that a
//! problem's lifted leg is simply left out of its likelihood (a missing coordinate of a
//! diagonal Gaussian marginalizes to nothing). It is fit by expectation-maximization from
//! a deterministic start (the farthest-point spread of `n` problems), so the same data
//! give the same clusters. (linfa-clustering's GMM was weighed: it has no missing
//! coordinates, and would bring ndarray and its linear algebra for these few lines.)
//!
//! Each cluster is named by the terrains its problems stand on: `ground` when their
//! normals are on average within 45° of vertical, else `wall`; the modes are in the order
//! of their names (`ground` first: its binary is the text's z = 0).

use super::cluster::{fit, ClusterSettings};
use super::{Dataset, Label, Sample};
use crate::coupled::EnvelopeMode;

/// EM iterations at most, and the change of mean log-likelihood a problem that ends them.
const ITERATIONS: usize = 200;
const TOLERANCE: f64 = 1e-9;
/// Least variance of a standardized coordinate in a component.
const MIN_VARIANCE: f64 = 1e-4;

/// A problem's coordinates: per leg of the header, its 6 values and whether it is down.
fn coordinates(legs: usize, s: &Sample) -> (Vec<f64>, Vec<bool>) {
    let mut x = vec![0.0; 6 * legs];
    let mut seen = vec![false; 6 * legs];
    for (&l, p) in s.down.iter().zip(&s.points) {
        for k in 0..6 {
            x[6 * l + k] = p[k];
            seen[6 * l + k] = true;
        }
    }
    (x, seen)
}

/// The mixture's clustering of `data`'s feasible problems into `n`: per feasible problem
/// (in order), its component.
pub fn assign(data: &Dataset, n: usize) -> Result<Vec<usize>, String> {
    let legs = data.header.legs.len();
    let dim = 6 * legs;
    let rows: Vec<(Vec<f64>, Vec<bool>)> = data.samples.iter().filter(|s| s.label == Label::Feasible && !s.points.is_empty()).map(|s| coordinates(legs, s)).collect();
    if rows.len() < 2 * n {
        return Err(format!("{} feasible problems for {n} clusters", rows.len()));
    }
    // Standardize each coordinate over the problems that have it.
    let mut mean = vec![0.0; dim];
    let mut scale = vec![1.0; dim];
    for d in 0..dim {
        let v: Vec<f64> = rows.iter().filter(|r| r.1[d]).map(|r| r.0[d]).collect();
        if v.len() < 2 {
            continue;
        }
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64;
        mean[d] = m;
        scale[d] = var.sqrt().max(1e-9);
    }
    let z: Vec<Vec<f64>> = rows.iter().map(|r| (0..dim).map(|d| (r.0[d] - mean[d]) / scale[d]).collect()).collect();
    let seen: Vec<&Vec<bool>> = rows.iter().map(|r| &r.1).collect();
    let distance = |a: usize, b: usize| (0..dim).filter(|&d| seen[a][d] && seen[b][d]).map(|d| (z[a][d] - z[b][d]).powi(2)).sum::<f64>();
    // Start: the first problem, then each next the farthest from those chosen.
    let mut starts = vec![0];
    while starts.len() < n {
        let far = (0..z.len()).max_by(|&a, &b| {
            let da = starts.iter().map(|&s| distance(a, s)).fold(f64::INFINITY, f64::min);
            let db = starts.iter().map(|&s| distance(b, s)).fold(f64::INFINITY, f64::min);
            da.total_cmp(&db)
        });
        starts.push(far.expect("rows"));
    }
    let mut mu: Vec<Vec<f64>> = starts.iter().map(|&s| z[s].clone()).collect();
    let mut var: Vec<Vec<f64>> = vec![vec![1.0; dim]; n];
    let mut weight = vec![1.0 / n as f64; n];
    let mut resp = vec![vec![0.0; n]; z.len()];
    let mut last = f64::NEG_INFINITY;
    for _ in 0..ITERATIONS {
        // E: responsibilities, by each component's log-density over the coordinates seen.
        let mut total = 0.0;
        for (i, x) in z.iter().enumerate() {
            let logs: Vec<f64> = (0..n)
                .map(|k| {
                    weight[k].ln() - 0.5 * (0..dim).filter(|&d| seen[i][d]).map(|d| (x[d] - mu[k][d]).powi(2) / var[k][d] + (2.0 * std::f64::consts::PI * var[k][d]).ln()).sum::<f64>()
                })
                .collect();
            let top = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let sum: f64 = logs.iter().map(|l| (l - top).exp()).sum();
            for k in 0..n {
                resp[i][k] = (logs[k] - top).exp() / sum;
            }
            total += top + sum.ln();
        }
        // M: weights, means and variances, each coordinate over the problems that have it.
        for k in 0..n {
            let nk: f64 = resp.iter().map(|r| r[k]).sum();
            weight[k] = (nk / z.len() as f64).max(1e-12);
            for d in 0..dim {
                let (mut w, mut s, mut s2) = (0.0, 0.0, 0.0);
                for (i, x) in z.iter().enumerate().filter(|(i, _)| seen[*i][d]) {
                    w += resp[i][k];
                    s += resp[i][k] * x[d];
                    s2 += resp[i][k] * x[d] * x[d];
                }
                if w > 1e-12 {
                    mu[k][d] = s / w;
                    var[k][d] = (s2 / w - mu[k][d] * mu[k][d]).max(MIN_VARIANCE);
                }
            }
        }
        let mean_ll = total / z.len() as f64;
        if (mean_ll - last).abs() < TOLERANCE {
            break;
        }
        last = mean_ll;
    }
    Ok(resp.iter().map(|r| (0..n).max_by(|&a, &b| r[a].total_cmp(&r[b])).expect("n >= 1")).collect())
}

/// The envelopes of `n` clusters of `data` (`n` ≥ 2), each a mode named by its terrains,
/// in the order of their names.
pub fn fit_modes(data: &Dataset, n: usize, s: &ClusterSettings) -> Result<Vec<EnvelopeMode>, String> {
    if n < 2 {
        return Err(format!("{n} clusters: a multi-mode envelope has two or more (one: the clustering approach's fit)"));
    }
    let of = assign(data, n)?;
    let feasible: Vec<&Sample> = data.samples.iter().filter(|s| s.label == Label::Feasible && !s.points.is_empty()).collect();
    let mut modes = Vec::new();
    let mut names: Vec<String> = Vec::new();
    for k in 0..n {
        let members: Vec<&Sample> = feasible.iter().zip(&of).filter(|(_, &c)| c == k).map(|(s, _)| *s).collect();
        if members.is_empty() {
            return Err(format!("cluster {k} of {n} holds no problem: fewer clusters"));
        }
        // Its problems and the whole infeasible set: Boundary_fit keeps every infeasible
        // problem out of each mode's boxes.
        let mut sub = data.clone();
        sub.samples = members.iter().map(|s| (*s).clone()).chain(data.samples.iter().filter(|s| s.label == Label::Infeasible).cloned()).collect();
        let limbs = fit(&sub, s).map_err(|e| format!("cluster {k} ({} problems): {e}", members.len()))?;
        let up = members.iter().flat_map(|s| s.terrains.iter().map(|t| t.normal[2].abs())).sum::<f64>() / members.iter().map(|s| s.terrains.len()).sum::<usize>() as f64;
        let mut name = if up > std::f64::consts::FRAC_1_SQRT_2 { "ground".to_string() } else { "wall".to_string() };
        if names.contains(&name) {
            name = format!("{name} {k}");
        }
        names.push(name.clone());
        modes.push(EnvelopeMode { name, limbs });
    }
    modes.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(modes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupled::learning::{family::FamilySettings, Header, FORMAT};
    use crate::coupled::stance::Terrain;

    /// Problems of two kinds, feet pressing down on the ground and feet pressing sideways
    /// on walls (three legs, one lifted in turn): the mixture tells them apart, and each
    /// mode's boxes hold its own problems and no infeasible one.
    #[test]
    fn two_clusters_are_the_ground_and_the_walls() {
        let mut rng = worlds::SplitMix64(3);
        let ground = Terrain { point: [0.0; 3], normal: [0.0, 0.0, 1.0], mu: 1.0 };
        let wall = Terrain { point: [0.0; 3], normal: [0.0, -1.0, 0.0], mu: 1.0 };
        let mut samples = Vec::new();
        let mut kinds = Vec::new();
        for k in 0..120 {
            let on_wall = k % 3 == 0;
            let lifted = (k / 3) % 3;
            let down: Vec<usize> = (0..3).filter(|&l| l != lifted).collect();
            let mut r = |s: f64| s * rng.symmetric();
            let points: Vec<[f64; 6]> = down
                .iter()
                .map(|&l| {
                    let x = 0.3 * l as f64 - 0.3;
                    if on_wall {
                        [x + r(0.03), 0.6 + r(0.02), -0.12 + r(0.02), r(10.0), -40.0 + r(10.0), 25.0 + r(8.0)]
                    } else {
                        [x + r(0.03), 0.4 + r(0.02), -0.21 + r(0.02), r(8.0), r(8.0), 50.0 + r(10.0)]
                    }
                })
                .collect();
            let t = if on_wall { wall.clone() } else { ground.clone() };
            samples.push(Sample { index: k, down: down.clone(), terrains: vec![t.clone(); 2], label: Label::Feasible, points, nodes: 0 });
            kinds.push(on_wall);
        }
        // Infeasible: sideways forces too large for any foot.
        for k in 0..30 {
            let down = vec![0, 1];
            let points = vec![[-0.3, 0.5, -0.15, 0.0, -150.0, 30.0 + 10.0 * rng.symmetric()]; 2];
            samples.push(Sample { index: 200 + k, down, terrains: vec![wall.clone(); 2], label: Label::Infeasible, points, nodes: 0 });
        }
        let header = Header { format: FORMAT.into(), robot: "r".into(), scenario: "s".into(), legs: vec!["a".into(), "b".into(), "c".into()], down: 2, cells: 2, family: FamilySettings::default(), seed: 0 };
        let data = Dataset { path: "test".into(), header, samples: samples.clone() };
        let of = assign(&data, 2).unwrap();
        let wall_cluster = of[0];
        assert!(of.iter().zip(&kinds).all(|(&c, &w)| (c == wall_cluster) == w), "the clusters are the kinds");
        let modes = fit_modes(&data, 2, &ClusterSettings { p_th: 0.0, steps: 50 }).unwrap();
        assert_eq!(modes.iter().map(|m| m.name.as_str()).collect::<Vec<_>>(), ["ground", "wall"]);
        let inside = |m: &EnvelopeMode, s: &Sample| s.down.iter().zip(&s.points).all(|(&l, p)| {
            let e = &m.limbs[l];
            (0..3).all(|k| p[k] >= e.position[0][k] && p[k] <= e.position[1][k] && p[k + 3] >= e.force[0][k] && p[k + 3] <= e.force[1][k])
        });
        for (s, &w) in samples.iter().zip(&kinds) {
            assert!(inside(&modes[w as usize], s), "problem {} in its mode", s.index);
            assert!(!inside(&modes[1 - w as usize], s), "problem {} not in the other mode", s.index);
        }
        assert!(samples[120..].iter().all(|s| !inside(&modes[0], s) && !inside(&modes[1], s)), "no infeasible problem in a mode");
        // Ground feet press down in their boxes, wall feet sideways.
        assert!(modes[0].limbs.iter().all(|l| l.force[0][2] > 30.0) && modes[1].limbs.iter().all(|l| l.force[1][1] < -20.0), "{modes:?}");
    }
}
