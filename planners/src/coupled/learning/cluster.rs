//! Algorithm 2 (EnvelopeFitting), the clustering approach of section 5.2.2.1, with one
//! cluster (the text's Table 5.2 fits "the number of envelopes to be 1"):
//!
//! 1. the cluster's centre: per leg, the mean of its feasible (p, f) (a Gaussian mixture of
//!    one component is the sample mean and covariance);
//! 2. Boundary_fit: the largest box about the centres that holds no infeasible problem,
//!    grown face by face (each leg's 12 faces in turn, a step a face, a face stopping where
//!    a step would take in an infeasible problem or where the feasible data ends). A
//!    problem of S̄ is inside when each of its feet's (p, f) is inside its leg's box: the
//!    boxes exclude it when any foot is out (the theorem's condition 2 is on the product);
//! 3. the feasible points inside, less those the Gaussian holds unlikely (the probability
//!    of a point farther out, by its Mahalanobis distance, below `p_th`);
//! 4. their exterior boundary (per leg, the bounding box): the envelope.

use super::{Dataset, Label};
use crate::coupled::LimbEnvelope;
use nalgebra::{SMatrix, SVector};

type V6 = SVector<f64, 6>;

/// Settings of the fit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClusterSettings {
    /// The threshold probability p_th.
    pub p_th: f64,
    /// Steps a face takes over its leg's feasible data's range.
    pub steps: usize,
}

impl Default for ClusterSettings {
    fn default() -> Self {
        ClusterSettings { p_th: 0.01, steps: 50 }
    }
}

/// The probability that a point of a 6-dimensional Gaussian is farther out than
/// Mahalanobis distance `d` (the χ² tail of 6 degrees of freedom, in closed form).
pub fn tail_6(d: f64) -> f64 {
    let x = 0.5 * d * d;
    (-x).exp() * (1.0 + x + 0.5 * x * x)
}

/// The envelope of `data` (its header's legs, in order) by Algorithm 2.
pub fn fit(data: &Dataset, s: &ClusterSettings) -> Result<Vec<LimbEnvelope>, String> {
    let legs = &data.header.legs;
    let feasible = data.points(Label::Feasible);
    // S̄ as problems: their feet (legs) and points.
    let infeasible: Vec<Vec<(usize, V6)>> = data
        .samples
        .iter()
        .filter(|x| x.label == Label::Infeasible && !x.points.is_empty())
        .map(|x| x.down.iter().zip(&x.points).map(|(&l, p)| (l, V6::from(*p))).collect())
        .collect();
    let mut centre = Vec::new();
    let mut covariance = Vec::new();
    let mut extent = Vec::new();
    for (leg, pts) in legs.iter().zip(&feasible) {
        if pts.len() < 7 {
            return Err(format!("leg {leg}: {} feasible points, a fit needs at least 7 (6 dimensions)", pts.len()));
        }
        let v: Vec<V6> = pts.iter().map(|p| V6::from(*p)).collect();
        let mean = v.iter().sum::<V6>() / v.len() as f64;
        let cov = v.iter().map(|p| (p - mean) * (p - mean).transpose()).sum::<SMatrix<f64, 6, 6>>() / (v.len() - 1) as f64;
        let lo = v.iter().fold(V6::repeat(f64::INFINITY), |a, p| a.inf(p));
        let hi = v.iter().fold(V6::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
        centre.push(mean);
        covariance.push(cov);
        extent.push((lo, hi));
    }
    // Boundary_fit.
    let mut lo: Vec<V6> = centre.clone();
    let mut hi: Vec<V6> = centre.clone();
    let holds = |lo: &[V6], hi: &[V6], prob: &[(usize, V6)]| prob.iter().all(|(l, p)| (0..6).all(|k| p[k] >= lo[*l][k] && p[k] <= hi[*l][k]));
    let mut open: Vec<(usize, usize, bool)> = (0..legs.len()).flat_map(|l| (0..6).flat_map(move |k| [(l, k, false), (l, k, true)])).collect();
    while !open.is_empty() {
        let mut still = Vec::new();
        for &(l, k, up) in &open {
            let (elo, ehi) = extent[l];
            let step = (ehi[k] - elo[k]).max(1e-9) / s.steps as f64;
            let (mut nlo, mut nhi) = (lo.clone(), hi.clone());
            let at_end = if up {
                nhi[l][k] = (hi[l][k] + step).min(ehi[k]);
                hi[l][k] >= ehi[k]
            } else {
                nlo[l][k] = (lo[l][k] - step).max(elo[k]);
                lo[l][k] <= elo[k]
            };
            if at_end || infeasible.iter().any(|prob| holds(&nlo, &nhi, prob)) {
                continue; // this face is done
            }
            lo = nlo;
            hi = nhi;
            still.push((l, k, up));
        }
        open = still;
    }
    // The feasible points inside, likely under the Gaussian; their bounding box.
    let mut out = Vec::new();
    for (l, leg) in legs.iter().enumerate() {
        let inv = covariance[l].try_inverse().ok_or_else(|| format!("leg {leg}: its feasible points' covariance is singular (a force or arm that never varies)"))?;
        let kept: Vec<V6> = feasible[l]
            .iter()
            .map(|p| V6::from(*p))
            .filter(|p| (0..6).all(|k| p[k] >= lo[l][k] && p[k] <= hi[l][k]))
            .filter(|p| {
                let d = (p - centre[l]).transpose() * inv * (p - centre[l]);
                tail_6(d[0].max(0.0).sqrt()) >= s.p_th
            })
            .collect();
        if kept.len() < 2 {
            return Err(format!("leg {leg}: {} feasible points left inside the boundary; no envelope (lower p_th, or more data)", kept.len()));
        }
        let a = kept.iter().fold(V6::repeat(f64::INFINITY), |a, p| a.inf(p));
        let b = kept.iter().fold(V6::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
        let widen = |k: usize| if b[k] - a[k] > 1e-9 { 0.0 } else { 1e-6 };
        out.push(LimbEnvelope {
            leg: leg.clone(),
            position: [[a[0] - widen(0), a[1] - widen(1), a[2] - widen(2)], [b[0] + widen(0), b[1] + widen(1), b[2] + widen(2)]],
            force: [[a[3] - widen(3), a[4] - widen(4), a[5] - widen(5)], [b[3] + widen(3), b[4] + widen(4), b[5] + widen(5)]],
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupled::learning::{family::FamilySettings, Header, Sample, FORMAT};
    use crate::coupled::stance::Terrain;

    #[test]
    fn the_tail_of_six_degrees_of_freedom() {
        assert!((tail_6(0.0) - 1.0).abs() < 1e-12);
        // χ²₆'s 95th percentile is 12.5916: the tail there is 5 %.
        assert!((tail_6(12.5916_f64.sqrt()) - 0.05).abs() < 1e-4);
    }

    /// Two legs; feasible points about the origin, infeasible ones where leg 0's force is
    /// large: the box grows to them on that face only, and holds none.
    #[test]
    fn the_boundary_stops_at_the_infeasible_set_and_keeps_the_feasible_one() {
        let mut rng = worlds::SplitMix64(7);
        let t = Terrain { point: [0.0; 3], normal: [0.0, 0.0, 1.0], mu: 1.0 };
        let mut samples = Vec::new();
        for k in 0..200 {
            let mut p = |s: f64| std::array::from_fn::<f64, 6, _>(|_| s * rng.symmetric());
            let (a, b) = (p(1.0), p(1.0));
            samples.push(Sample { index: k, down: vec![0, 1], terrains: vec![t.clone(), t.clone()], label: Label::Feasible, points: vec![a, b], nodes: 0 });
        }
        for k in 0..50 {
            let mut a = std::array::from_fn::<f64, 6, _>(|_| 0.5 * rng.symmetric());
            a[3] = 1.5 + rng.unit(); // leg 0's fx beyond the feasible data's 1
            let b = std::array::from_fn::<f64, 6, _>(|_| 0.5 * rng.symmetric());
            samples.push(Sample { index: 200 + k, down: vec![0, 1], terrains: vec![t.clone(), t.clone()], label: Label::Infeasible, points: vec![a, b], nodes: 0 });
        }
        // And some that only a box over the whole of the feasible data would hold.
        for k in 0..20 {
            let mut a = std::array::from_fn::<f64, 6, _>(|_| 0.2 * rng.symmetric());
            a[0] = 0.9 + 0.09 * rng.unit(); // leg 0's px near the top of the feasible data
            let b = std::array::from_fn::<f64, 6, _>(|_| 0.2 * rng.symmetric());
            samples.push(Sample { index: 250 + k, down: vec![0, 1], terrains: vec![t.clone(), t.clone()], label: Label::Infeasible, points: vec![a, b], nodes: 0 });
        }
        let header = Header { format: FORMAT.into(), robot: "r".into(), scenario: "s".into(), legs: vec!["a".into(), "b".into()], down: 2, cells: 2, family: FamilySettings::default(), seed: 0 };
        let data = Dataset { path: "test".into(), header, samples: samples.clone() };
        let env = fit(&data, &ClusterSettings { p_th: 0.0, steps: 50 }).unwrap();
        let inside = |s: &Sample| s.down.iter().zip(&s.points).all(|(&l, p)| {
            let e = &env[l];
            (0..3).all(|k| p[k] >= e.position[0][k] && p[k] <= e.position[1][k] && p[k + 3] >= e.force[0][k] && p[k + 3] <= e.force[1][k])
        });
        assert!(samples.iter().filter(|s| s.label == Label::Infeasible).all(|s| !inside(s)), "no infeasible problem inside: {env:?}");
        let held = samples.iter().filter(|s| s.label == Label::Feasible && inside(s)).count();
        assert!(held >= 100, "most feasible problems inside: {held} of 200; {env:?}");
        // Leg 0's px stops short of the infeasible points at 0.9; leg 1's spans its data.
        assert!(env[0].position[1][0] < 0.9, "{:?}", env[0]);
        assert!(env[1].position[1][0] > 0.95 && env[1].force[1][0] > 0.95, "{:?}", env[1]);
    }
}
