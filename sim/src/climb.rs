//! A climbing task: the scenario's stance, then the posture plan (section 5.1.3), the
//! force plan of every critical instant (section 5.1.4), and the gait controller that
//! executes them through the bus; and what a climb measures.

use crate::run::Setup;
use crate::stance::StancePlan;
use crate::SimError;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use planners::control::gait::{self, GaitSettings, Schedule};
use planners::posture::{wall_regions, PosturePlan, PostureProblem, PostureSettings};
use serde::Serialize;
use worlds::ClimbTask;

/// How long the climber holds still before its first move, s after the stance settles.
pub const HOLD_BEFORE: f64 = 0.5;
/// And after its last, s.
pub const HOLD_AFTER: f64 = 1.0;

/// Everything planned for a climb before it starts.
#[derive(Debug, Clone)]
pub struct ClimbPlan {
    pub task: ClimbTask,
    pub posture_settings: PostureSettings,
    pub gait: GaitSettings,
    pub order: Vec<usize>,
    pub plan: PosturePlan,
    pub schedule: Schedule,
}

fn settings<T: serde::de::DeserializeOwned>(setup: &Setup, field: &str, table: &toml::Table) -> Result<T, SimError> {
    toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| SimError::Stance { path: setup.scenario.path.clone(), field: field.into(), message: e.message().to_string() })
}

/// The posture planner's problem and settings for `task` from the stance.
pub fn posture_problem(setup: &Setup, task: &ClimbTask, stance: &StancePlan) -> Result<(PostureProblem, PostureSettings, GaitSettings, Vec<usize>), SimError> {
    let sc = &setup.scenario;
    let err = |field: &str, message: String| SimError::Stance { path: sc.path.clone(), field: field.into(), message };
    let posture_settings: PostureSettings = settings(setup, "task.posture", &task.posture)?;
    let gait: GaitSettings = settings(setup, "task.gait", &task.gait)?;
    if posture_settings.rounds == 0 {
        return Err(err("task.posture.rounds", "must be at least 1".into()));
    }
    let legs: Vec<&str> = setup.robot.legs.iter().map(|l| l.name.as_str()).collect();
    let mut order = Vec::new();
    for name in &task.order {
        let i = legs.iter().position(|l| l == name).ok_or_else(|| err("task.order", format!("{} has no leg `{name}`; its legs are {legs:?}", setup.robot.name)))?;
        if order.contains(&i) {
            return Err(err("task.order", format!("leg `{name}` is listed twice")));
        }
        order.push(i);
    }
    let start = stance.posture(&setup.world);
    if start.contacts.len() != order.len() || start.contacts.iter().any(|c| !order.contains(&c.leg)) {
        return Err(err("task.order", "must list exactly the legs with a foothold in [stance.feet]".into()));
    }
    let nominal = start.contacts.iter().map(|c| start.body.inverse() * c.point).collect();
    let goal_body = start.body
        * Isometry3::from_parts(Translation3::new(task.goal_x, 0.0, task.height), UnitQuaternion::from_euler_angles(0.0, 0.0, task.goal_yaw_deg.to_radians()));
    let regions = wall_regions(&setup.world, posture_settings.margin);
    Ok((PostureProblem { start, goal_body, nominal, regions }, posture_settings, gait, order))
}

/// Plans the climb of `task` from the stance: postures, then the force plan of every
/// critical instant and the gait's schedule.
pub fn plan_climb(setup: &Setup, task: &ClimbTask, stance: &StancePlan) -> Result<ClimbPlan, SimError> {
    let sc = &setup.scenario;
    let err = |field: &str, message: String| SimError::Stance { path: sc.path.clone(), field: field.into(), message };
    let (problem, posture_settings, gait, order) = posture_problem(setup, task, stance)?;
    let plan = problem.solve(&posture_settings).map_err(|e| err("task", e.to_string()))?;
    let force = crate::stance::force_settings(sc.stance.force_plan.as_ref(), sc.physics.gravity);
    let schedule = gait::schedule(&setup.robot, &plan, &order, &force, &gait).map_err(|e| err("task", format!("force plan: {e}")))?;
    Ok(ClimbPlan { task: task.clone(), posture_settings, gait, order, plan, schedule })
}

/// One critical instant as executed: planned and simulated forces on its feet.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct InstantRecord {
    pub round: usize,
    pub label: String,
    /// Simulated time it was measured at, s.
    pub time: f64,
    pub legs: Vec<String>,
    pub planned: Vec<[f64; 3]>,
    pub simulated: Vec<[f64; 3]>,
    /// Per foot `|f_sim − f_plan| / |f_plan|`.
    pub errors: Vec<f64>,
    /// Planned and simulated friction safety factor `min μ f_n / |f_t|` over its feet.
    pub planned_s_mu: f64,
    pub simulated_s_mu: f64,
    pub planned_s_tau: f64,
}

/// What a climb did.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ClimbMetrics {
    /// Body height gained from the start to the end of the run, m, and what the plan gains.
    pub height_climbed: f64,
    pub planned_climb: f64,
    pub rounds_planned: usize,
    pub rounds_done: usize,
    /// Largest slide of any foot on its wall while it held, m.
    pub max_slip: f64,
    /// Largest |demand| / τ_max of any joint.
    pub peak_torque_ratio: f64,
    /// Lowest planned safety factors over every critical instant, and the simulated ones:
    /// friction at the measured instants, torque `1 / peak_torque_ratio`.
    pub planned_s_tau: f64,
    pub planned_s_mu: f64,
    pub simulated_s_tau: f64,
    pub simulated_s_mu: f64,
    /// Planned against simulated foot forces over all measured instants: median and 90th
    /// percentile of the relative error.
    pub force_error_median: f64,
    pub force_error_p90: f64,
    /// Control cycles in which a leg's target was out of its reach, per leg (it kept its
    /// last goal); 0 when the plan is followed.
    pub unreachable_cycles: Vec<u64>,
    /// Largest body yaw reached, deg (the obstacle scenario turns).
    pub max_yaw_deg: f64,
    /// Region names each foot used, per leg.
    pub regions_used: Vec<Vec<String>>,
    /// Execution speed: planned climb over the schedule's length, m/min.
    pub speed: f64,
    /// Size and proof of the posture plan, and the force planning effort.
    pub posture_variables: usize,
    pub posture_binaries: usize,
    pub posture_constraints: usize,
    pub posture_solution: planners::mip::MipSolution,
    pub force_plans: usize,
    pub force_plan_time: f64,
    pub rounds: Vec<planners::posture::PlannedRound>,
    pub instants: Vec<InstantRecord>,
}

/// Median and 90th percentile.
pub fn percentiles(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.9))
}

impl ClimbPlan {
    /// Regions each leg uses over the plan (in order, without repeats), per robot leg.
    pub fn regions_used(&self, nlegs: usize, leg_of: &[usize]) -> Vec<Vec<String>> {
        let mut out = vec![Vec::new(); nlegs];
        for r in &self.plan.rounds {
            for (c, &reg) in r.regions.iter().enumerate() {
                let name = &self.plan.region_names[reg];
                let used: &mut Vec<String> = &mut out[leg_of[c]];
                if used.last() != Some(name) {
                    used.push(name.clone());
                }
            }
        }
        out
    }
}

/// Simulated friction safety factor of a set of feet forces, `min μ f_n / |f_t|`.
pub fn friction_safety(forces: &[Vector3<f64>], normals: &[Vector3<f64>], mu: &[f64]) -> f64 {
    forces
        .iter()
        .zip(normals)
        .zip(mu)
        .map(|((f, n), m)| {
            let fn_ = f.dot(n);
            m * fn_ / (f - n * fn_).norm().max(1e-12)
        })
        .fold(f64::INFINITY, f64::min)
}
