//! The terrain distribution G(θ) of section 5.2.3 and Algorithm 1 (DataGeneration) for
//! one θ: each foot down on a plane of its own, its normal the start's tilted by up to
//! `tilt_max` about a random axis, moved along it by up to `offset`, its μ uniform in
//! `mu` (the text's wall data: within 30° of the nominal normal, μ in [0.1, 1.2]); which
//! feet are down drawn too when fewer than all are (5 of 6: the coupled planner's
//! instants each lift one).

use super::{Label, Sample};
use crate::coupled::stance::{StanceLimb, StanceProblem, Terrain, Verdict};
use crate::coupled::CoupledSettings;
use crate::PlannerError;
use nalgebra::{Rotation3, Unit, Vector3};
use worlds::SplitMix64;

/// The ranges of θ.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FamilySettings {
    /// Largest tilt of a foot's plane from its start normal, degrees.
    pub tilt_max: f64,
    /// Largest move of a foot's plane along its normal, m.
    pub offset: f64,
    /// μ's range.
    pub mu: [f64; 2],
}

impl Default for FamilySettings {
    fn default() -> Self {
        FamilySettings { tilt_max: 30.0, offset: 0.02, mu: [0.1, 1.2] }
    }
}

impl FamilySettings {
    /// Why these ranges cannot be sampled, naming the field.
    pub fn check(&self) -> Result<(), String> {
        if !(self.tilt_max >= 0.0 && self.tilt_max < 90.0) {
            return Err(format!("tilt_max: {} degrees, not in [0, 90)", self.tilt_max));
        }
        if !(self.offset >= 0.0 && self.offset.is_finite()) {
            return Err(format!("offset: {} m, not a distance", self.offset));
        }
        if !(self.mu[0] >= 0.0 && self.mu[0] <= self.mu[1] && self.mu[1].is_finite()) {
            return Err(format!("mu: {:?}, not [lower, upper] with 0 ≤ lower ≤ upper", self.mu));
        }
        Ok(())
    }
}

/// A family of single-posture problems about a start stance.
#[derive(Debug, Clone)]
pub struct Family {
    /// Every contact limb at its start terrain.
    pub base: StanceProblem,
    pub settings: FamilySettings,
    /// Feet down in each problem.
    pub down: usize,
    /// Cells per arm axis of the accurate formulation.
    pub cells: usize,
    /// The statics' settings (S_μ, the normal forces' bounds).
    pub coupled: CoupledSettings,
}

impl Family {
    /// θ of problem `index` of seed `seed`: the feet down (in leg order) and their terrains.
    pub fn theta(&self, seed: u64, index: usize) -> (Vec<usize>, Vec<Terrain>) {
        let mut rng = SplitMix64(seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x454E_5645_4C4F_5045);
        let n = self.base.limbs.len();
        let mut legs: Vec<usize> = (0..n).collect();
        // A uniform subset: a partial Fisher-Yates shuffle, then in leg order.
        for k in 0..self.down.min(n) {
            let j = k + (rng.next_u64() % (n - k) as u64) as usize;
            legs.swap(k, j);
        }
        let mut down: Vec<usize> = legs[..self.down.min(n)].to_vec();
        down.sort_unstable();
        let terrains = down
            .iter()
            .map(|&i| {
                let t = &self.base.limbs[i].terrain;
                let n0 = Vector3::from(t.normal);
                let (t1, t2) = crate::friction::tangents(&n0);
                let around = std::f64::consts::TAU * rng.unit();
                let axis = Unit::new_normalize(t1 * around.cos() + t2 * around.sin());
                // Uniform over the cap's area: cos of the tilt uniform in [cos max, 1].
                let cos_max = self.settings.tilt_max.to_radians().cos();
                let tilt = (1.0 - rng.unit() * (1.0 - cos_max)).acos();
                let normal = Rotation3::from_axis_angle(&axis, tilt) * n0;
                let point = Vector3::from(t.point) + n0 * (self.settings.offset * rng.symmetric());
                let mu = self.settings.mu[0] + (self.settings.mu[1] - self.settings.mu[0]) * rng.unit();
                Terrain { point: point.into(), normal: normal.normalize().into(), mu }
            })
            .collect();
        (down, terrains)
    }

    /// The problem of these feet on these terrains.
    pub fn problem(&self, down: &[usize], terrains: &[Terrain]) -> StanceProblem {
        let limbs = down.iter().zip(terrains).map(|(&i, t)| StanceLimb { terrain: t.clone(), ..self.base.limbs[i].clone() }).collect();
        StanceProblem { limbs, ..self.base.clone() }
    }

    /// Algorithm 1 for problem `index`: P(θ) decided by the accurate formulation, and its
    /// (p, f) for the feasible or the infeasible set.
    pub fn solve(&self, seed: u64, index: usize) -> Result<Sample, PlannerError> {
        let (down, terrains) = self.theta(seed, index);
        let problem = self.problem(&down, &terrains);
        let points = |s: &crate::coupled::stance::StanceSolution| s.arms.iter().zip(&s.forces).map(|(p, f)| [p.x, p.y, p.z, f.x, f.y, f.z]).collect();
        let (label, points, nodes) = match problem.decide(&self.coupled, self.cells)? {
            Verdict::Feasible(s) => (Label::Feasible, points(&s), s.nodes),
            Verdict::Infeasible(s) => (Label::Infeasible, s.as_ref().map(points).unwrap_or_default(), 0),
            Verdict::Undecided(_) => (Label::Undecided, Vec::new(), 0),
        };
        Ok(Sample { index, down, terrains, label, points, nodes })
    }
}
