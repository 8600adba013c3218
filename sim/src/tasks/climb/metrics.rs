//! What a climb measured: the forces at each critical instant against their plan, and
//! the climb's summary in the run's result.

use serde::Serialize;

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
    /// Per foot, how far it stands from its planned foothold along its surface, m: the
    /// foot centre's offset from the planned contact point less its part along the
    /// normal (the foot's radius and how far it presses in).
    pub placement: Vec<f64>,
    /// Planned and simulated friction safety factor `min μ f_n / |f_t|` over its feet (a
    /// grasp's margin is its utilization instead: its feet are left out of the simulated one).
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
    /// The body's horizontal travel from the start to the end of the run along the
    /// goal's horizontal direction, m, and what the plan travels (a walk's progress).
    pub advance: f64,
    pub planned_advance: f64,
    pub rounds_planned: usize,
    pub rounds_done: usize,
    /// Largest slide of any foot on its wall while it held, m.
    pub max_slip: f64,
    /// Largest distance of any foot from its planned foothold along its surface at any
    /// measured instant, m ([`InstantRecord::placement`]): where feet land and slide to,
    /// against the margin the posture planner keeps from each region's edges.
    pub max_placement_error: f64,
    /// Largest |demand| / τ_max of any joint.
    pub peak_torque_ratio: f64,
    /// Lowest planned safety factors over every critical instant, and the simulated ones:
    /// friction at the measured instants, torque `1 / peak_torque_ratio`.
    pub planned_s_tau: f64,
    pub planned_s_mu: f64,
    pub simulated_s_tau: f64,
    pub simulated_s_mu: f64,
    /// The highest share of its capacity a grasp was planned to use over every critical
    /// instant: its shear over its cautious adhesion plus friction on what it presses,
    /// or its pull over its `pull_off`, whichever is more (0 without grippers). The
    /// simulated counterpart is each gripper's `peak_utilization` in the run's grasps.
    pub planned_grasp_utilization: f64,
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
    /// Programs the posture plan was made in (1, or its segments: [`planners::horizon`]).
    pub posture_segments: usize,
    pub force_plans: usize,
    /// Wall time of the force plans, s (not serialized: results are deterministic).
    #[serde(skip)]
    pub force_plan_time: f64,
    pub rounds: Vec<planners::posture::PlannedRound>,
    pub instants: Vec<InstantRecord>,
    /// The transition from the ground that came first, if the climb had one.
    pub transition: Option<TransitionReport>,
    /// What the coupled planner did, if it made the postures (`[task.coupled]`).
    pub coupled: Option<super::coupled::CoupledReport>,
}

/// What the transition planner chose (section 5.3): its contact sequence, rounds and proof.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TransitionReport {
    /// Legs lifted per round as counts (`3-1-2-2`) and by name (`LF LR RM | LM | ...`).
    pub sequence: String,
    pub groups: String,
    /// Whether the sequence was given by hand (`[task.transition] sequence`).
    pub given: bool,
    pub rounds: Vec<planners::transition::TransitionRound>,
    pub region_names: Vec<String>,
    pub solution: planners::mip::MipSolution,
    pub iterations: usize,
    pub moment_residual: f64,
    pub variables: usize,
    pub binaries: usize,
    pub constraints: usize,
}

impl TransitionReport {
    pub fn of(plan: &planners::transition::TransitionPlan, given: bool) -> Self {
        TransitionReport {
            sequence: plan.sequence(),
            groups: plan.groups(),
            given,
            rounds: plan.rounds.clone(),
            region_names: plan.region_names.clone(),
            solution: plan.solution.clone(),
            iterations: plan.iterations,
            moment_residual: plan.moment_residual,
            variables: plan.variables,
            binaries: plan.binaries,
            constraints: plan.constraints,
        }
    }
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
