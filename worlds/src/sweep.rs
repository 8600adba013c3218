//! A parameter sweep: a base scenario and the parameters to vary, on a grid or at
//! seeded random points (`chimney batch`).

use crate::WorldError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How each point is judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepMode {
    /// Run the planners only: feasible, infeasible-force or infeasible-kinematics (Fig 5.7).
    Plan,
    /// Run the whole scenario: success or failure, with the reason.
    Simulate,
}

/// A range of one parameter: `steps` evenly spaced values from `from` to `to` on a grid,
/// or uniform in `[from, to]` for random sampling.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParamRange {
    pub from: f64,
    pub to: f64,
    #[serde(default = "one")]
    pub steps: usize,
}

fn one() -> usize {
    1
}

/// The parameters a sweep may vary; any other name is an error.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepParams {
    /// Horizontal angle between the walls, degrees (needs a `[chimney]` world).
    pub alpha_deg: Option<ParamRange>,
    /// Distance between the walls across the middle, m (needs a `[chimney]` world).
    pub wall_distance: Option<ParamRange>,
    /// Friction coefficient of every wall.
    pub mu: Option<ParamRange>,
    pub mu_left: Option<ParamRange>,
    pub mu_right: Option<ParamRange>,
    /// Payload added to the body, kg.
    pub payload: Option<ParamRange>,
    /// Position P Gain register of every servo.
    pub p_gain: Option<ParamRange>,
    /// Torque limit of every joint, N·m.
    pub torque_limit: Option<ParamRange>,
    /// `[faults]`: probability of a corrupted packet, and of a lost status packet.
    pub packet_corruption: Option<ParamRange>,
    pub lost_status: Option<ParamRange>,
    /// `[faults]`: IMU noise and drift, encoder noise (rad, rad/√s), host jitter (s).
    pub imu_noise: Option<ParamRange>,
    pub imu_drift: Option<ParamRange>,
    pub encoder_noise: Option<ParamRange>,
    pub bus_jitter: Option<ParamRange>,
    /// The scenario's seed (whole numbers): replicates of every other point, drawn as a
    /// success rate per cell on the map.
    pub seed: Option<ParamRange>,
}

impl SweepParams {
    /// The parameters that are set, by name, in a fixed order.
    pub fn list(&self) -> Vec<(&'static str, ParamRange)> {
        [
            ("alpha_deg", self.alpha_deg),
            ("wall_distance", self.wall_distance),
            ("mu", self.mu),
            ("mu_left", self.mu_left),
            ("mu_right", self.mu_right),
            ("payload", self.payload),
            ("p_gain", self.p_gain),
            ("torque_limit", self.torque_limit),
            ("packet_corruption", self.packet_corruption),
            ("lost_status", self.lost_status),
            ("imu_noise", self.imu_noise),
            ("imu_drift", self.imu_drift),
            ("encoder_noise", self.encoder_noise),
            ("bus_jitter", self.bus_jitter),
            ("seed", self.seed),
        ]
        .into_iter()
        .filter_map(|(n, r)| r.map(|r| (n, r)))
        .collect()
    }
}

/// Random sampling instead of a grid.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSampling {
    pub samples: usize,
    #[serde(default)]
    pub seed: u64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    pub name: String,
    /// The base scenario, relative to this file.
    pub scenario: String,
    pub mode: SweepMode,
    /// The parameters and their ranges.
    pub params: SweepParams,
    /// Sample at random instead of on the grid.
    pub random: Option<RandomSampling>,
    /// Force-planner settings in plan mode.
    #[serde(default = "default_s_mu")]
    pub s_mu: f64,
    #[serde(default = "default_weight")]
    pub weight: f64,
    #[serde(skip)]
    pub path: PathBuf,
}

fn default_s_mu() -> f64 {
    1.8
}
fn default_weight() -> f64 {
    1e-3
}

/// The most points a sweep may have.
pub const MAX_POINTS: usize = 10_000_000;

/// The values a parameter may take, and how to say so.
fn valid_range(name: &str) -> (f64, f64, &'static str) {
    match name {
        "alpha_deg" => (-89.0, 89.0, "-89..=89 degrees"),
        "wall_distance" => (1e-3, 100.0, "0.001..=100 m"),
        "mu" | "mu_left" | "mu_right" => (0.0, 100.0, "0..=100"),
        "payload" => (0.0, 1e4, "0..=10000 kg"),
        "p_gain" => (1.0, 16383.0, "the Position P Gain register's 1..=16383"),
        "torque_limit" => (1e-6, 1e4, "a positive torque up to 10000 N·m"),
        "packet_corruption" | "lost_status" => (0.0, 1.0, "a probability in [0, 1]"),
        "imu_noise" | "imu_drift" | "encoder_noise" => (0.0, 1.0, "0..=1 rad (or rad/√s)"),
        "bus_jitter" => (0.0, 1.0, "0..=1 s"),
        "seed" => (0.0, 9.0e15, "0..=9e15 (each value rounded to a whole number)"),
        _ => (f64::NEG_INFINITY, f64::INFINITY, "any value"),
    }
}

/// One point of a sweep: its index and parameter values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    pub index: usize,
    pub values: Vec<(String, f64)>,
}

impl Sweep {
    pub fn load(path: impl AsRef<Path>) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let mut s: Sweep = crate::read_toml(path)?;
        s.path = path.to_path_buf();
        let bad = |field: String, msg: &str| Err(WorldError::invalid(path, field, msg));
        let params = s.params.list();
        if params.is_empty() {
            return bad("params".into(), "name at least one parameter to vary");
        }
        for (name, r) in &params {
            if !(r.from.is_finite() && r.to.is_finite()) || r.steps == 0 {
                return bad(format!("params.{name}"), "needs finite `from` and `to` and `steps` >= 1");
            }
            let (lo, hi, what) = valid_range(name);
            for (end, v) in [("from", r.from), ("to", r.to)] {
                if !(lo..=hi).contains(&v) {
                    return bad(format!("params.{name}.{end}"), &format!("{v} is outside {what}"));
                }
            }
        }
        match &s.random {
            Some(r) if r.samples == 0 => return bad("random.samples".into(), "must be at least 1"),
            Some(r) if r.samples > MAX_POINTS => return bad("random.samples".into(), &format!("at most {MAX_POINTS} points")),
            Some(_) => {}
            None => {
                let total = params.iter().try_fold(1usize, |n, (_, r)| n.checked_mul(r.steps).filter(|&n| n <= MAX_POINTS));
                if total.is_none() {
                    return bad("params".into(), &format!("the grid has more than {MAX_POINTS} points (the product of the `steps`)"));
                }
            }
        }
        Ok(s)
    }

    /// The base scenario's path.
    pub fn scenario_path(&self) -> PathBuf {
        self.path.parent().unwrap_or(Path::new(".")).join(&self.scenario)
    }

    /// Every point, in a fixed order: the grid with the first parameter varying slowest,
    /// or the seeded random samples.
    pub fn points(&self) -> Vec<SweepPoint> {
        let params = self.params.list();
        if let Some(r) = &self.random {
            let mut rng = crate::SplitMix64(r.seed.wrapping_add(0x9E37_79B9_7F4A_7C15));
            let mut next = move || rng.unit();
            return (0..r.samples)
                .map(|index| SweepPoint { index, values: params.iter().map(|(n, p)| (n.to_string(), p.from + (p.to - p.from) * next())).collect() })
                .collect();
        }
        let value = |p: &ParamRange, k: usize| if p.steps == 1 { p.from } else { p.from + (p.to - p.from) * k as f64 / (p.steps - 1) as f64 };
        let total: usize = params.iter().map(|(_, p)| p.steps).product();
        (0..total)
            .map(|index| {
                let mut rest = index;
                let mut values = vec![(String::new(), 0.0); params.len()];
                for (i, (n, p)) in params.iter().enumerate().rev() {
                    values[i] = (n.to_string(), value(p, rest % p.steps));
                    rest /= p.steps;
                }
                SweepPoint { index, values }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_vary_the_last_parameter_fastest() {
        let s: Sweep = toml::from_str("name='t'\nscenario='x.toml'\nmode='plan'\n[params]\nalpha_deg={from=0,to=20,steps=3}\nmu={from=0.5,to=1.0,steps=2}\n").unwrap();
        let p = s.points();
        assert_eq!(p.len(), 6);
        assert_eq!(p[1].values, vec![("alpha_deg".to_string(), 0.0), ("mu".to_string(), 1.0)]);
        assert_eq!(p[5].values, vec![("alpha_deg".to_string(), 20.0), ("mu".to_string(), 1.0)]);
    }

    #[test]
    fn an_unknown_parameter_is_named() {
        let e = toml::from_str::<Sweep>("name='t'\nscenario='x.toml'\nmode='plan'\n[params]\nalpah={from=0,to=1}\n").unwrap_err().to_string();
        assert!(e.contains("alpah") && e.contains("alpha_deg"), "{e}");
    }
}
